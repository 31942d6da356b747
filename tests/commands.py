"""The command line as the tests drive it: in this process where the process itself is not
what is tested (its arguments, output and exit code are the same, without a Python start and
an import of the core for each call), and as a real process where it is (Dask clusters,
signals, the entry point)."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from dockctl.cli.main import invoke


def dockctl(*args, cwd=None) -> subprocess.CompletedProcess:
    """`dockctl ARGS` run in this process: its exit code, stdout and stderr."""
    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
        contextlib.chdir(cwd or os.getcwd()),
    ):
        code = invoke(argv)
    return subprocess.CompletedProcess(["dockctl", *argv], code, out.getvalue(), err.getvalue())


def dockctl_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """`python -m dockctl ARGS` as a process of its own."""
    return subprocess.run(
        [sys.executable, "-m", "dockctl", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


QUICK = """\
name: quick
seed: 3
batch_size: 2
base:
  steps: docking
  time_limit_s: 1.0
  camera: {pixel_noise_px: 0.5}
sweep:
  start.x: [-0.3, 0.3]
monte_carlo:
  cases: 3
  params:
    start.y: {dist: uniform, low: -0.4, high: 0.4}
"""

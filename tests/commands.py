"""The command line as the tests drive it: in this process where the process itself is not
what is tested (its arguments, output and exit code are the same, without a Python start and
an import of the core for each call), and as a real process where it is (Dask clusters,
signals, the entry point)."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from dockctl.cli.main import invoke
from dockctl.report.table import rows_of
from dockctl.rundir import TABLE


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


def refused(f: Path) -> str:
    """What `dockctl validate f` says of a campaign it refuses: exit 2, nothing on stdout."""
    r = dockctl("validate", f)
    assert r.returncode == 2 and r.stdout == "", r.stdout + r.stderr
    return r.stderr.strip()


def write(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def finished_run(tmp: Path, text: str, *args) -> tuple[Path, Path]:
    """The campaign text written to tmp and run into tmp/run with args (one worker): its file
    and its run directory, for tests that read a finished run or attack a copy of it."""
    f = write(tmp, text)
    r = dockctl("run", f, "-o", tmp / "run", "-j", "1", *args)
    assert r.returncode == 0, r.stderr
    return f, tmp / "run"


def cases(run_dir: Path) -> list[dict]:
    """Every row of a run's cases table (cases.parquet), in index order."""
    return rows_of(run_dir)


def kept_rows(run_dir: Path, keep) -> None:
    """A run's cases table cut to the rows whose index keep(index) accepts, as a run stopped
    before the others had finished leaves it."""
    path = run_dir / TABLE
    t = pq.read_table(path)
    mask = [bool(keep(i)) for i in t.column("index").to_pylist()]
    pq.write_table(t.filter(pa.array(mask)), path, compression="zstd")


def edited_table(run_dir: Path, k: int, **columns) -> None:
    """Row k of a run's cases table with some columns set (by name), written in place."""
    path = run_dir / TABLE
    t = pq.read_table(path)
    for name, value in columns.items():
        j = t.schema.get_field_index(name)
        col = t.column(j).to_pylist()
        col[k] = value
        t = t.set_column(j, t.schema.field(j), pa.array(col, t.schema.field(j).type))
    pq.write_table(t, path, compression="zstd")


def copied_run(run_dir: Path, to: Path) -> Path:
    """A copy of a finished run directory (without its lock), to attack or change."""
    shutil.copytree(run_dir, to)
    (to / ".dockctl-lock").unlink(missing_ok=True)
    return to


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


def one_chunk_log(path: Path, compression: str, packed: bytes, declared: int) -> Path:
    """An MCAP file of one chunk of packed records (compressed by compression) that declares
    it inflates to declared bytes, and nothing else: a crafted log. Its CRCs are zero, which
    MCAP allows (not checked)."""
    import struct

    from dockctl.logs import mcap

    head = struct.pack("<QQQI", 0, 0, declared, 0) + mcap._str(compression)
    out = bytearray(mcap.MAGIC)
    out += mcap._record("header", mcap._str("") + mcap._str(""))
    out += mcap._record("chunk", head + struct.pack("<Q", len(packed)) + packed)
    out += mcap._record("data_end", struct.pack("<I", 0))
    out += struct.pack("<BQQQI", 2, 20, 0, 0, 0) + mcap.MAGIC
    path.write_bytes(out)
    return path

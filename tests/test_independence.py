"""A case's result depends only on its scenario and its seed: alone or among 200, at -j 1 or
-j 2, with every log mode, and extracted from its own log, the same numbers and log bytes."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from commands import cases, dockctl, write
from mcap.reader import make_reader

pytestmark = pytest.mark.slow  # campaigns run at several job counts and log modes

CAMPAIGN = """\
name: two_hundred
seed: 11
base:
  steps: docking
  time_limit_s: 20
  camera: {pixel_noise_px: 0.5}
  noise: {velocity_mps: 0.001}
monte_carlo:
  cases: 200
  sampler: random
  params:
    start.x: {dist: uniform, low: -0.5, high: 0.5}
    start.y: {dist: uniform, low: -0.5, high: 0.5}
    success.landing_offset_m: {dist: uniform, low: 0.0001, high: 0.003}
"""


def _cases(out) -> list[dict]:
    rows = cases(out)
    return [{k: v for k, v in r.items() if k != "log"} for r in rows]


def _messages(path, topic: str) -> list[tuple[int, bytes]]:
    with open(path, "rb") as f:
        return [(m.log_time, m.data) for _, _, m in make_reader(f).iter_messages(topics=[topic])]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("independence")
    f = write(tmp, CAMPAIGN)
    out = {}
    for name, args in {
        "j1_none": ("-j", 1, "--logs", "none"),
        "j2_none": ("-j", 2, "--logs", "none"),
        "j2_failures": ("-j", 2, "--logs", "failures"),
    }.items():
        out[name] = tmp / name
        r = dockctl("run", f, "-o", out[name], *args, "--no-report")
        assert r.returncode in (0, 1), r.stderr
    return tmp, out


def test_every_case_is_the_same_at_any_jobs_and_log_mode(runs):
    _, out = runs
    j1, j2, failures = (_cases(out[k]) for k in ("j1_none", "j2_none", "j2_failures"))
    assert json.dumps(j1) == json.dumps(j2) == json.dumps(failures)
    failed = [r for r in failures if not r["success"]]
    assert 0 < len(failed) < 100  # both kinds are there to compare
    logs = sorted(p.name for p in (out["j2_failures"] / "logs").iterdir())
    assert logs == sorted(f"{r['id']}.mcap" for r in failed)


def test_a_case_extracted_from_its_log_runs_alone_to_the_same_numbers_and_bytes(runs):
    tmp, out = runs
    row = next(r for r in _cases(out["j2_failures"]) if not r["success"])
    log = out["j2_failures"] / "logs" / f"{row['id']}.mcap"
    one = tmp / "one.yaml"
    r = dockctl("inspect", log, "--extract-scenario", one)
    assert r.returncode == 0, r.stderr
    r = dockctl("run", one, "-o", tmp / "alone", "--no-report")  # one case: --logs all
    assert r.returncode == 0, r.stderr
    [alone] = _cases(tmp / "alone")
    skip = ("id", "params")
    assert {k: v for k, v in alone.items() if k not in skip} == {
        k: v for k, v in row.items() if k not in skip
    }
    [alone_log] = (tmp / "alone" / "logs").iterdir()
    for topic in ("/vehicle/state", "/control/forces", "/docking", "/estimates"):
        assert _messages(alone_log, topic) == _messages(log, topic), topic


def test_a_second_process_loads_the_core_from_the_cache():
    """make install compiles the core into numba's cache (and this test session has used
    it): another process finds every entry point there and compiles nothing."""
    code = (
        "from dockctl.sim import mission\n"
        "from dockctl.sim.core import loop\n"
        "mission.warm()\n"
        "fs = loop.ENTRY_POINTS\n"
        "print(sum(sum(f.stats.cache_hits.values()) for f in fs),"
        " sum(sum(f.stats.cache_misses.values()) for f in fs))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    hits, misses = map(int, r.stdout.split())
    assert (hits, misses) == (3, 0), r.stderr


HOOK = """
from numba import cfunc
from dockctl.controller import LAW, views


@cfunc(LAW, cache=True)
def law(obs, params, nominal, state, tau):
    o, p, n, x, t = views(obs, params, nominal, state, tau)
    t[0] = 1.0
    return 0


print(law.cache_hits)
"""


def test_a_plugin_s_cached_hooks_compile_again_with_a_new_core(tmp_path):
    """A plugin's cached cfuncs inline the core's views and name its modules: loaded under
    another core (here a copy of the package with an edited core module) they compile
    again, where numba alone would load them, stamped by the plugin's source only."""
    (tmp_path / "plugin_hook.py").write_text(HOOK)
    package = Path(__file__).resolve().parent.parent / "dockctl"
    shutil.copytree(
        package, tmp_path / "new" / "dockctl", ignore=shutil.ignore_patterns("__pycache__")
    )
    with (tmp_path / "new" / "dockctl" / "sim" / "core" / "robust.py").open("a") as f:
        f.write("# a new core\n")

    def hits(*path) -> int:
        env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")} if path else None
        code = "import sys; sys.path[:0] = sys.argv[1:]; import plugin_hook"
        args = [sys.executable, "-c", code, str(tmp_path), *map(str, path)]
        r = subprocess.run(args, capture_output=True, text=True, timeout=600, env=env)
        assert r.returncode == 0, r.stderr
        return int(r.stdout)

    assert (hits(), hits()) == (0, 1)  # compiled, then loaded from its cache
    assert hits(tmp_path / "new") == 0
    # and the new core's own functions went where the core is kept by its stamp (sim.core.jit)
    assert len(list((tmp_path / "cache").glob("dockctl-core-*"))) == 1

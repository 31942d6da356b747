"""report.html, the failure drivers, the failed cases named, and dockctl plot: checked on
the files and, in headless Chromium, as a person would look at the report."""

from __future__ import annotations

import io
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from browser import chromium, visit
from commands import cases, dockctl, write

pytestmark = pytest.mark.slow  # its fixtures run campaigns and draw their reports

ROOT = Path(__file__).resolve().parent.parent

# docking from up to 2.5 m off in 18.5 s: the far starts time out, start.x drives that
DRAWN = """\
name: drawn
seed: 11
base:
  steps: docking
  time_limit_s: 18.5
monte_carlo:
  cases: 40
  sampler: lhs
  params:
    start.x: {dist: uniform, low: -0.5, high: 2.6}
    start.heading_deg: {dist: uniform, low: -1, high: 1}
    camera.pixel_noise_px: {dist: choice, values: [0, 0.2]}
"""


@pytest.fixture(scope="module")
def sweep_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "run"
    r = dockctl("run", ROOT / "scenarios/current_sweep.yaml", "-o", out)
    assert r.returncode == 0, r.stderr
    return out, r


@pytest.fixture(scope="module")
def drawn_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("drawn")
    out = tmp / "run"
    r = dockctl("run", write(tmp, DRAWN), "-o", out, "--logs", "failures")
    assert r.returncode == 0, r.stderr
    return out, r


def _images(html: str) -> list[str]:
    return [part.split('"', 1)[0] for part in html.split('<img alt="')[1:]]


def test_the_sweep_report_shows_both_axes_and_every_trajectory(sweep_run):
    out, r = sweep_run
    assert r.stdout.splitlines()[-1] == f"report: {out / 'report.html'}"
    html = (out / "report.html").read_text()
    assert _images(html) == [
        "Outcome counts",
        "Sweep heat maps",
        "Success rate and time to dock per axis",
        "Time to dock, landing offset, least margin, saturation",
        "Plan view",
    ]
    assert "http" not in html.replace("http-equiv", "") and "<script" not in html
    tracks = [json.loads(x) for x in (out / "tracks.jsonl").open()]
    assert len(tracks) == 18 and min(len(t["x"]) for t in tracks) > 100  # 2 Hz, > 55 s
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["aggregate"]["by_axis"]) == ["current.speed", "current.direction_deg"]
    assert summary["aggregate"]["drivers"] == []  # a sweep draws nothing


def test_failure_drivers_rank_the_parameter_that_causes_the_failures(drawn_run):
    out, _ = drawn_run
    summary = json.loads((out / "summary.json").read_text())
    drivers = summary["aggregate"]["drivers"]
    assert [d["param"] for d in drivers][0] == "start.x"
    top = drivers[0]
    assert top["measure"] == "ks" and top["distance"] > top["chance95"]
    assert top["p_adjusted"] <= 0.05 and {d["chance95"] for d in drivers} == {top["chance95"]}
    assert top["ci95"][0] <= top["distance"] <= top["ci95"][1]
    assert {d["measure"] for d in drivers} == {"ks", "tv"}  # pixel noise is a choice
    first, last = top["bins"][0], top["bins"][-1]
    assert first["failure_rate"] == 0 and last["failure_rate"] == 1  # near starts dock
    assert sum(b["cases"] for b in top["bins"]) == 40
    html = (out / "report.html").read_text()
    assert "Failure drivers" in html and "Kolmogorov-Smirnov" in html
    assert "Top two drivers" in _images(html)


def test_failed_cases_are_named_with_their_reason_log_and_rerun(drawn_run):
    out, r = drawn_run
    failed = [c for c in cases(out) if not c["success"]]
    assert failed and r.stdout.count("    rerun: dockctl run") == min(20, len(failed))
    first = failed[0]
    lines = r.stdout.splitlines()
    at = lines.index(f"  {first['id']} timeout: time limit reached at 18.50 s")
    assert lines[at + 1].startswith("    values: start.x=")
    assert lines[at + 2] == f"    log: {out / first['log']}"
    rerun = lines[at + 3].removeprefix("    rerun: ")
    assert rerun == shlex.join(
        ["dockctl", "run", str(out / "campaign.yaml"), "--only", first["id"][:5]]
    )
    args = shlex.split(rerun)[1:] + ["-o", str(out.parent / "again"), "--logs", "none"]
    assert dockctl(*args).returncode == 0
    again = cases(out.parent / "again")
    assert again == [{**first, "log": None}]
    md = (out / "summary.md").read_text()
    assert f"## Failed cases ({len(failed)})" in md and rerun in md


def test_report_command_writes_elsewhere_and_leaves_the_run_alone(drawn_run, tmp_path):
    out, _ = drawn_run
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    r = dockctl("report", out, "-o", tmp_path / "r.html")
    assert r.returncode == 0 and r.stdout.splitlines()[-1] == f"report: {tmp_path / 'r.html'}"
    assert (tmp_path / "r.html").read_text() == (out / "report.html").read_text()
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_plot_draws_the_paper_s_step_2_figures_from_a_log(tmp_path):
    from matplotlib.image import imread

    out = tmp_path / "run"
    assert dockctl("run", ROOT / "scenarios/paper_docking.yaml", "-o", out).returncode == 0
    [log] = (out / "logs").iterdir()
    r = dockctl("plot", log, "-o", tmp_path / "fig")
    assert r.returncode == 0, r.stderr
    names = [Path(x).name for x in r.stdout.split()]
    assert names == [
        "fig10_visual_errors.png",
        "fig11_velocities.png",
        "fig12_forces.png",
        "step2_roll_and_height.png",
        "step2_estimates.png",
    ]
    for n in names:
        img = imread(io.BytesIO((tmp_path / "fig" / n).read_bytes()), format="png")
        assert img.shape[0] > 300 and img.std() > 0.05  # drawn, not blank
    r = dockctl("plot", log, "-o", tmp_path / "svg", "--format", "svg")
    assert r.returncode == 0 and (tmp_path / "svg/fig12_forces.svg").read_text().startswith("<?xml")
    html = (out / "report.html").read_text()  # a one-case campaign details its case
    assert "Case c0000" in html and f"{log.stem}: fig10_visual_errors" in html
    # one case's outcome and distributions are its row: its figures are its own
    assert _images(html) == ["Plan view"] + [f"{log.stem}: {Path(n).stem}" for n in names]
    bad = write(tmp_path, "not a log\n", "x.mcap")
    r = dockctl("plot", bad)
    assert r.returncode == 2
    assert r.stderr.strip() == f"{bad}: not an MCAP file (it does not begin with MCAP's magic)"


def test_paper_predock_covers_figures_5_to_9():
    r = dockctl("cases", ROOT / "scenarios/paper_predock.yaml", "--json")
    cases = json.loads(r.stdout)["cases"]
    currents = {(c["values"]["current.speed"], c["values"]["current.direction_deg"]) for c in cases}
    assert currents == {(v, d) for v in (0.2, 0.4) for d in (30, -30, 150, -150)}
    assert cases[6]["values"] == {"current.speed": 0.4, "current.direction_deg": 150}


@pytest.mark.browser
@pytest.mark.skipif(chromium() is None, reason="no chromium (.ci/run installs it)")
@pytest.mark.parametrize("which", ["sweep_run", "drawn_run"])
def test_the_report_looks_right_in_a_browser(which, request):
    from matplotlib.image import imread

    out, _ = request.getfixturevalue(which)
    v = visit(out / "report.html")
    assert v.errors == []
    assert v.images and all(complete and width > 0 for complete, width in v.images)
    assert [u for u in v.requests if not u.startswith(("file:", "data:"))] == []
    shot = imread(io.BytesIO(v.screenshot), format="png")
    assert shot.shape[:2] == (1600, 1200) and shot.std() > 0.05  # not blank


@pytest.mark.browser
def test_browser_helper_runs_as_a_script(tmp_path, sweep_run):
    if chromium() is None:
        pytest.skip("no chromium (.ci/run installs it)")
    out, _ = sweep_run
    cmd = [sys.executable, str(ROOT / "tests/browser.py"), str(out / "report.html")]
    r = subprocess.run([*cmd, str(tmp_path / "s.png")], capture_output=True, text=True)
    assert r.returncode == 0 and json.loads(r.stdout)["errors"] == []


SCATTER = """
import hashlib, sys
from dockctl.report.figures import driver_scatter
rows = [{"outcome": o, "params": {"a": 1.0, "b": 2.0}}
        for o in ("docked", "timeout", "hard_landing", "tumbled", "lost_target")]
print(hashlib.sha256(driver_scatter(rows, [{"param": "a"}, {"param": "b"}])).hexdigest())
"""


def test_a_figure_is_the_same_bytes_whatever_the_hash_seed():
    # the outcomes overlap at one point, so the order they are drawn in shows in the pixels;
    # a set's order of strings changes with PYTHONHASHSEED from one process to the next
    digests = {
        subprocess.run(
            [sys.executable, "-c", SCATTER],
            env={**os.environ, "PYTHONHASHSEED": str(seed)},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for seed in (1, 2, 3, 4)
    }
    assert len(digests) == 1

"""Campaigns that stop when the answer is known (monte_carlo.until, issue 47 item 3): the
confidence sequence against its definition and Ville's bound, and a run that stops at the
same case on any -j and after a resume, with the cases past it discarded."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from commands import cases, dockctl, refused, write
from scipy.integrate import quad

from dockctl import campaign
from dockctl import runner as runs
from dockctl.report import sequential
from dockctl.runner.local import Local


def _until(above=None, halfwidth=None, confidence=0.95):
    return SimpleNamespace(success_rate_above=above, ci_halfwidth=halfwidth, confidence=confidence)


@pytest.mark.parametrize("s, f, m", [(10, 0, 0.5), (98, 2, 0.95), (683, 2, 0.99), (5, 5, 0.1)])
def test_the_evidence_is_the_mean_of_its_two_mixtures_by_quadrature(s, f, m):
    def mixture(w: float) -> float:
        ratio = quad(lambda q: (q / m) ** s * ((1 - q) / (1 - m)) ** f, m, m + w, limit=200)[0]
        return ratio / w

    expected = np.log((mixture(min(m, 1 - m)) + mixture(1 - m)) / 2)
    assert float(sequential.log_evidence(s, f, m)) == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("s, f", [(10, 0), (100, 1), (683, 2), (5, 5), (0, 10), (3, 0), (10**5, 3)])
def test_a_bound_is_where_the_evidence_crosses_its_level(s, f):
    """Every rate below the lower bound is rejected, and none between it and the observed
    rate (the bound is the inversion of the test, not a grid's approximation)."""
    low = float(sequential.lower_bound(s, f, 0.05))
    grid = np.linspace(1e-6, s / (s + f), 20001)
    rejected = sequential.log_evidence(s, f, grid) >= np.log(20)
    assert rejected[grid < low - 1e-6].all()
    assert not rejected[grid > low + 1e-6].any()
    assert float(sequential.upper_bound(f, s, 0.05)) == pytest.approx(1 - low, abs=1e-12)


def test_a_rate_of_exactly_the_threshold_is_claimed_above_in_at_most_5_percent():
    """Ville's inequality: the evidence against the true rate ever reaches 20 in at most 5%
    of campaigns, looked at after every one of 2000 cases; 3000 campaigns give 3.1%."""
    rng = np.random.default_rng(2026)
    outcomes = rng.random((3000, 2000)) < 0.99
    s = np.cumsum(outcomes, axis=1)
    f = np.arange(1, 2001) - s
    reached = (sequential.log_evidence(s, f, 0.99) >= np.log(20)).any(axis=1)
    assert reached.mean() <= 0.05


def test_a_rate_well_above_is_answered_and_one_below_is_not_claimed_above():
    above, below = _until(above=0.99), []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        n = sequential.answered(rng.random(20000) < 0.998, above)
        assert n is not None and n < 3000
        low = rng.random(20000) < 0.985
        below.append(sequential.verdict(low[: sequential.answered(low, above)], above, 20000))
    below = [v["answer"] for v in below]
    assert "above" not in below and below.count("not above") >= 18


def test_a_half_width_rule_stops_where_the_interval_is_that_narrow():
    outcomes = np.random.default_rng(4).random(5000) < 0.9
    rule = _until(halfwidth=0.05)
    n = sequential.answered(outcomes, rule)
    k, before = int(outcomes[:n].sum()), int(outcomes[: n - 1].sum())
    lo, hi = sequential.interval(k, n - k, 0.95)
    lo_before, hi_before = sequential.interval(before, n - 1 - before, 0.95)
    assert (hi - lo) / 2 <= 0.05 < (hi_before - lo_before) / 2
    assert lo <= k / n <= hi


# --- a campaign that stops -------------------------------------------------------------------

# docked in 18 s, or a time limit that no docking meets: a known success rate of 0.98
UNTIL = """\
name: until
seed: 11
batch_size: 5
base:
  steps: docking
  start: {heading_deg: 0}
monte_carlo:
  cases: 400
  params:
    start.x: {dist: uniform, low: -0.4, high: 0.4}
    time_limit_s: {dist: choice, values: [30, 0.05], weights: [0.98, 0.02]}
  until: {success_rate_above: 0.9}
expect:
  min_success_rate: 0.9
"""


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("until")
    f = write(tmp, UNTIL)
    r = dockctl("run", f, "-o", tmp / "j1", "-j", 1, "--logs", "all", "--no-report")
    assert r.returncode == 0, r.stderr
    return f, tmp, r


def test_a_run_stops_at_its_answer_and_says_so(stopped):
    f, tmp, r = stopped
    summary = json.loads((tmp / "j1" / "summary.json").read_text())
    until, agg = summary["aggregate"]["until"], summary["aggregate"]
    n = until["cases"]
    assert until["answer"] == "above" and until["answered"] and n < 400
    assert n % 5  # so that the cases after it in its batch ran, and were discarded
    assert summary["campaign"]["case_count"] == agg["cases"] == n
    assert summary["campaign"]["complete"] is True
    assert until["lower_bound"] >= 0.9 and agg["success_rate_ci95_kind"].startswith("always")
    assert (
        f"until success rate above 0.9 (95% confidence): yes, after {n} cases: at least "
        f"{until['lower_bound']:.5f}" in r.stdout.splitlines()
    )
    [e] = summary["expectations"]
    assert e["name"] == "success_rate_lower_bound" and e["ok"]
    rows = cases(tmp / "j1")
    assert [row["id"] for row in rows] == [f"c{i:04d}" for i in range(n)]
    assert sequential.answered(np.array([row["success"] for row in rows]), _until(0.9)) == n
    logs = sorted(p.name for p in (tmp / "j1" / "logs").glob("*.mcap"))
    assert logs == sorted(f"{row['id']}.mcap" for row in rows)
    tracks = [json.loads(line)["index"] for line in (tmp / "j1" / "tracks.jsonl").open()]
    assert tracks == list(range(n))


def test_it_stops_at_the_same_case_on_two_workers_and_after_a_resume(stopped, tmp_path):
    f, tmp, _ = stopped
    r = dockctl("run", f, "-o", tmp_path / "j2", "-j", 2, "--logs", "all", "--no-report")
    assert r.returncode == 0, r.stderr
    c = campaign.load(f).campaign
    run = runs.Run.create(c, f, tmp_path / "cut", runs.Options(logs="all", executor=Local(2)))
    assert not run.execute(stop_requests=lambda: run.finished >= 20)
    run.finish(report=False)
    assert dockctl("run", f, "-o", tmp_path / "cut", "--resume", "--no-report").returncode == 0
    for other in ("j2", "cut"):
        for name in ("cases.parquet", "tracks.jsonl"):
            assert (tmp_path / other / name).read_bytes() == (tmp / "j1" / name).read_bytes()
        assert sorted((tmp_path / other / "logs").iterdir()) != []
        assert {p.name for p in (tmp_path / other / "logs").iterdir()} == {
            p.name for p in (tmp / "j1" / "logs").iterdir()
        }


def test_a_question_not_answered_within_the_cases_fails_the_expectation(tmp_path):
    f = write(tmp_path, UNTIL.replace("cases: 400", "cases: 12"))
    r = dockctl("run", f, "-o", tmp_path / "r", "--logs", "none", "--no-report")
    assert r.returncode == 1, r.stderr
    until = json.loads((tmp_path / "r" / "summary.json").read_text())["aggregate"]["until"]
    assert until["answer"] == "not answered" and until["cases"] == 12
    assert any(
        line.startswith(
            "until success rate above 0.9 (95% confidence): not answered within 12 "
            "of at most 12 cases"
        )
        for line in r.stdout.splitlines()
    )


@pytest.mark.parametrize(
    "change, problem",
    [
        (
            ("  until:", "  sampler: lhs\n  until:"),
            "monte_carlo.until: needs sampler: random (the first cases of a lhs design are "
            "not a sample)",
        ),
        (
            ("monte_carlo:", "sweep: {start.y: [0.0, 0.1]}\nmonte_carlo:"),
            "monte_carlo.until: a campaign with a sweep cannot stop early: draw the swept "
            "field instead",
        ),
        (
            ("{success_rate_above: 0.9}", "{success_rate_above: 0.9, ci_halfwidth: 0.01}"),
            "monte_carlo.until: Value error, until asks one question: success_rate_above or "
            "ci_halfwidth",
        ),
    ],
)
def test_a_campaign_that_cannot_stop_early_is_refused_where_it_says_so(tmp_path, change, problem):
    f = write(tmp_path, UNTIL.replace(*change))
    [line] = refused(f).splitlines()
    assert line.endswith(problem) and line.startswith(f"{f}:")


def test_a_selection_of_its_cases_is_refused(stopped, tmp_path):
    f, _, _ = stopped
    r = dockctl("run", f, "-o", tmp_path / "r", "--only", "c0003")
    assert r.returncode == 2 and not (tmp_path / "r").exists()
    assert "a campaign with monte_carlo.until stops at the case its results decide" in r.stderr


def test_its_progress_counts_against_the_most_it_runs_and_promises_no_time(tmp_path):
    f = write(tmp_path, UNTIL)
    r = dockctl("run", f, "-o", tmp_path / "r", "-j", 1, "--logs", "none", "--no-report", "-v")
    assert r.returncode == 0, r.stderr
    progress = [line for line in r.stderr.splitlines() if line.startswith("[")]
    assert progress[0].startswith("[5/at most 400] 5 succeeded, ")
    assert all(line.endswith(" s elapsed, until its answer") for line in progress)

"""dockctl compare: its statistics against known values and their error rates, the pairing of
runs and of an axis's values (and its refusal), the terminal, JSON and HTML, the exit codes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from commands import dockctl, write

from dockctl.report import compare as c
from dockctl.report import paired

pytestmark = pytest.mark.slow  # each module fixture runs campaigns to compare

CAMPAIGN = """
name: pair
seed: 7
common_random_numbers: true
base: {steps: docking, start: {x: 0.5, y: 0.5}, current: {speed: 0.0}, time_limit_s: 30}
sweep: {control.variant: [paper, robust]}
monte_carlo:
  cases: 30
  params:
    start.x: {dist: uniform, low: -1.0, high: 1.0}
    camera.pixel_noise_px: {dist: uniform, low: 0.0, high: 2.0}
    success.landing_offset_m: {dist: uniform, low: 0.0001, high: 0.02}
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The campaign run twice (the same draws) and once with another seed."""
    tmp = tmp_path_factory.mktemp("compare")
    f = write(tmp, CAMPAIGN)
    for name, extra in (("a", ()), ("again", ()), ("other", ("--seed", "8"))):
        r = dockctl("run", f, "-o", tmp / name, "-q", "--no-report", "-j", "1", *extra)
        assert r.returncode == 0, r.stderr
    return tmp


# --- the statistics ------------------------------------------------------------------------


def test_the_exact_mcnemar_test_is_the_binomial_test_of_the_discordant_pairs():
    assert paired.mcnemar_exact(0, 0) == 1.0
    assert paired.mcnemar_exact(1, 9) == pytest.approx(2 * 11 / 1024, rel=1e-12)
    assert paired.mcnemar_exact(9, 1) == paired.mcnemar_exact(1, 9)
    assert paired.mcnemar_exact(5, 5) == 1.0


def test_newcombes_interval_for_two_samples_is_his_published_example():
    # Newcombe (1998), Statistics in Medicine 17: 873-890, Table II, example (a): 56/70
    # against 48/80, method 10: 0.0524 to 0.3339
    d, (lo, hi) = paired.rate_difference(48, 80, 56, 70)
    assert d == pytest.approx(0.2)
    assert (round(lo, 4), round(hi, 4)) == (0.0524, 0.3339)


def test_pairs_narrow_the_interval_when_their_outcomes_agree():
    # 40 pairs: 30 both, 6 only under B, 1 only under A, 3 neither
    both, only_a, only_b, neither = 30, 1, 6, 3
    r = paired.phi(both, only_a, only_b, neither)
    assert 0 < r < 1
    d, (lo, hi) = paired.rate_difference(31, 40, 36, 40, r)
    d0, (lo0, hi0) = paired.rate_difference(31, 40, 36, 40, 0.0)
    assert d == d0 == pytest.approx(5 / 40)
    assert lo0 < lo < d < hi < hi0
    assert paired.phi(40, 0, 0, 0) == 0.0  # a side all alike: Newcombe's phi of 0


def test_a_paired_difference_has_a_bootstrap_interval_around_its_mean():
    rng = np.random.default_rng(1)
    a = rng.normal(10, 1, 400)
    b = a + 0.5 + rng.normal(0, 0.1, 400)
    m = paired.paired_difference(a, b)
    assert m["pairs"] == 400 and m["mean"] == pytest.approx(np.mean(b - a))
    lo, hi = m["ci95"]
    half = 1.96 * np.std(b - a, ddof=1) / math.sqrt(400)
    assert lo == pytest.approx(m["mean"] - half, abs=0.3 * half)
    assert hi == pytest.approx(m["mean"] + half, abs=0.3 * half)
    assert paired.paired_difference(a, b) == m  # seeded: the same interval every time
    big = rng.normal(0, 1, paired.NORMAL_FROM)
    lo, hi = paired.mean_interval(big)
    assert hi - lo == pytest.approx(2 * 1.96 / math.sqrt(len(big)), rel=0.02)


def _side(label: str, success: np.ndarray, seed: np.ndarray) -> c.Side:
    n = len(success)
    outcome = np.where(success, "docked", "timeout").astype(object)
    metrics = {k: np.full(n, np.nan) for k, _, _ in c.METRICS}  # success alone is tested
    return c.Side(label, np.arange(n), np.array([f"c{i:04d}" for i in range(n)], object),
                  seed, {}, outcome, success, metrics)  # fmt: skip


@pytest.mark.parametrize("is_paired", [True, False])
def test_two_sides_alike_are_called_different_at_about_the_tests_level(is_paired):
    """B against A when both succeed with the same probability, 2000 times: the verdict
    'better' or 'worse' comes about as often as the level (the exact tests keep below it)."""
    rng = np.random.default_rng(2026)
    n, p, wrong = 200, 0.8, 0
    for _ in range(2000):
        common = rng.random(n)  # pairs share part of their chance (the same draw and noise)
        a = (0.6 * common + 0.4 * rng.random(n)) < p + 0.0 if is_paired else rng.random(n) < p
        b = (0.6 * common + 0.4 * rng.random(n)) < p + 0.0 if is_paired else rng.random(n) < p
        seeds = np.arange(n, dtype=np.uint64)
        sa, sb = _side("a", a, seeds), _side("b", b, seeds if is_paired else seeds + n)
        pairing = c.pair_runs(sa, sb)
        assert pairing.holds == is_paired
        wrong += c.compare(sa, sb, pairing)["verdict"] != "no significant difference"
    assert 0.02 < wrong / 2000 <= 0.055


# --- pairing and the command ---------------------------------------------------------------


def test_a_run_against_itself_differs_in_nothing(runs):
    r = dockctl("compare", runs / "a", runs / "a", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["paired"] and doc["left_out"] == [0, 0]
    s = doc["success"]
    assert (s["difference"], s["p_value"], s["only_a"], s["only_b"]) == (0.0, 1.0, 0, 0)
    assert doc["verdict"] == "no significant difference"
    for m in doc["metrics"].values():
        assert (m["mean"], m["ci95"], m["median"]) == (0.0, [0.0, 0.0], 0.0)
    assert set(doc["transitions"]) == set(doc["a"]["outcomes"])
    for o, row in doc["transitions"].items():
        assert row == {o: doc["a"]["outcomes"][o]}  # every case keeps its outcome


def test_two_runs_of_the_same_draws_pair_up_and_other_seeds_do_not(runs):
    same = json.loads(dockctl("compare", runs / "a", runs / "again", "--json").stdout)
    assert same["paired"] and same["success"]["p_value"] == 1.0
    r = dockctl("compare", runs / "a", runs / "other")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[1].startswith("not paired: case c0000_variantpaper: its seed differs (")
    assert lines[1].endswith("so the draws are not the same; compared as two samples")
    assert lines[3].startswith("Fisher's exact test: p = ")
    r = dockctl("compare", runs / "a", runs / "other", "--paired")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("--paired: the cases do not pair up: case c0000_variantpaper: ")


def test_an_axis_pairs_its_values_by_draw(runs):
    r = dockctl("compare", runs / "a", "--axis", "control.variant", "--json")
    doc = json.loads(r.stdout)
    assert doc["paired"] and doc["a"]["cases"] == doc["b"]["cases"] == 30
    assert (doc["a"]["label"], doc["b"]["label"]) == (
        "control.variant=paper",
        "control.variant=robust",
    )
    back = json.loads(dockctl("compare", runs / "a", "--axis", "control.variant=robust,paper",
                              "--json").stdout)  # fmt: skip
    assert back["success"]["difference"] == -doc["success"]["difference"]
    assert back["success"]["p_value"] == doc["success"]["p_value"]
    s = doc["success"]
    assert s["only_a"] + s["only_b"] == sum(
        k for oa, row in doc["transitions"].items() for ob, k in row.items()
        if (oa == "docked") != (ob == "docked")
    )  # fmt: skip


def test_the_terminal_says_what_was_compared_and_the_verdict(runs):
    r = dockctl("compare", runs / "a", "--axis", "control.variant", "--fail-if-worse")
    doc = json.loads(dockctl("compare", runs / "a", "--axis", "control.variant", "--json").stdout)
    s = doc["success"]
    lines = r.stdout.splitlines()
    assert lines[0] == "A: control.variant=paper (30 cases); B: control.variant=robust (30 cases)"
    assert (
        lines[1]
        == "paired by case: 30 cases with the same seeds and values (common random numbers)"
    )
    assert lines[3] == (
        f"exact McNemar test: {s['only_b']} succeeded under B only, {s['only_a']} under A "
        f"only: p = {s['p_value']:.3g}"
    )
    worse = doc["verdict"] == "worse"
    assert r.returncode == (1 if worse else 0)
    assert lines[4] == ("B is worse than A (p < 0.05)" if worse else
                        "no significant difference in success at the 0.05 level")  # fmt: skip
    assert lines[6].split() == ["outcome", "A", "\\", "B", *doc["transitions"]["docked"]]
    head = lines.index("") + 1 + len(doc["transitions"]) + 1
    assert lines[head + 1].split()[:2] == ["B", "-"]


def test_an_html_page_shows_the_comparison(runs, tmp_path):
    page = tmp_path / "cmp.html"
    r = dockctl("compare", runs / "a", runs / "other", "--html", page)
    assert r.returncode == 0 and r.stdout.endswith(f"html: {page}\n")
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html>") and text.count("<table>") == 2
    assert "Fisher&#x27;s exact test: p = " in text and 'alt="Least margin, A against B"' in text


@pytest.mark.parametrize(
    "args, message",
    [
        (["{a}"], "compare: give DIR_A and DIR_B, or one DIR with --axis PATH"),
        (["{a}", "{a}", "--axis", "control.variant"], "compare: give DIR_A and DIR_B, or one DIR with --axis PATH"),
        (["{a}", "{a}", "--paired", "--unpaired"], "--paired and --unpaired: choose one"),
        (["{a}", "--axis", "current.speed"], "{a}: current.speed is not a parameter of this run (it has: control.variant, start.x, camera.pixel_noise_px, success.landing_offset_m)"),
        (["{a}", "--axis", "control.variant=paper,fast"], "{a}: control.variant has no value fast (it has: paper, robust)"),
        (["{a}", "--axis", "control.variant=paper"], "--axis control.variant=A,B: name two values of it"),
        (["{a}", "--axis", "start.x"], "{a}: start.x has 30 values"),
        (["{a}", "{tmp}"], "{tmp}: no cases table (cases.parquet): not a run directory"),
        (["{a}", "{a}", "--html", "{a}/summary.json"], "{a}/summary.json: "),
    ],
)  # fmt: skip
def test_what_cannot_be_compared_is_said_in_one_line(runs, tmp_path, args, message):
    fill = {"a": runs / "a", "tmp": tmp_path}
    r = dockctl("compare", *(a.format(**fill) for a in args))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith(message.format(**fill)) and r.stderr.count("\n") == 1


def test_an_axis_without_common_random_numbers_is_compared_as_two_samples(tmp_path):
    f = write(
        tmp_path, CAMPAIGN.replace("common_random_numbers: true", "common_random_numbers: false")
    )
    assert dockctl("run", f, "-o", tmp_path / "r", "-q", "--no-report", "-j", "1").returncode == 0
    doc = json.loads(
        dockctl("compare", tmp_path / "r", "--axis", "control.variant", "--json").stdout
    )
    assert not doc["paired"] and doc["success"]["test"] == "Fisher exact"
    assert doc["why_unpaired"].startswith("no case of one value has the seed and values")

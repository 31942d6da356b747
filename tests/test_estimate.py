"""dockctl estimate: subset simulation and importance sampling on limit states of known failure
probability (test models in place of the simulation), and the command on a small campaign."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from commands import dockctl, write
from scipy.stats import norm
from scipy.stats import t as t_dist

from dockctl.search import rare
from dockctl.search.rare import (
    brute_force_runs,
    importance_sampling,
    monte_carlo,
    pooled,
    subset_simulation,
)


def plane(beta: float):
    """g = beta - (z1 + z2) / sqrt 2 in three dimensions: P(g < 0) = Phi(-beta)."""
    return lambda z, seeds: beta - (z[:, 0] + z[:, 1]) / math.sqrt(2)


def noisy_plane(beta: float, share: float = 0.5):
    """g = beta - (sqrt(1 - share) z1 + sqrt(share) n), n a standard normal number of the
    noise seed alone: P(g < 0) = Phi(-beta), that share of g's variance made by the noise."""

    def g(z: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        return beta - (math.sqrt(1 - share) * z[:, 0] + math.sqrt(share) * noise(seeds))

    return g


def noise(seeds: np.ndarray) -> np.ndarray:
    """A standard normal number of each seed alone (splitmix64's finaliser, then Phi^-1)."""
    x = seeds.astype(np.uint64) + np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return norm.ppf(((x >> np.uint64(11)).astype(np.float64) + 0.5) / 2.0**53)


def no_seeds(n: int) -> np.ndarray:
    return np.zeros(n, np.uint64)


def fresh_seeds(start: int):
    """Noise seeds start, start + 1, ... (each search its own)."""
    issued = [start]

    def seeds(n: int) -> np.ndarray:
        issued[0] += n
        return np.arange(issued[0] - n, issued[0], dtype=np.uint64)

    return seeds


def searches(method, g, n: int = 40) -> tuple[int, np.ndarray, list[dict]]:
    """n searches of P(g < 0) < truth, each with its own noise: how many intervals held the
    truth, the estimates, and the results."""
    truth = norm.sf(g.beta)
    results = [method(g, 3, fresh_seeds(k << 20), np.random.default_rng(k)) for k in range(n)]
    held = sum(r["ci95"][0] <= truth <= r["ci95"][1] for r in results)
    return held, np.array([r["probability"] for r in results]) / truth, results


def understated(ratio: np.ndarray, results: list[dict], at_most: float) -> None:
    """The estimates spread as the coefficient of variation they state says, or more by at
    most that factor (where noise makes the failure: the searches' chains, or the weights of
    the failures short of the shift, mix less than they can tell)."""
    cv = np.median([r["cv"] for r in results])
    assert cv / 1.3 < ratio.std() < at_most * cv


def known(beta: float, share: float | None = None):
    g = plane(beta) if share is None else noisy_plane(beta, share)
    g.beta = beta
    return g


@pytest.mark.parametrize(
    "beta, share, held_at_least",
    [(2.326, None, 36), (3.719, None, 36), (3.719, 0.5, 36)],
)  # 1e-2 and 1e-4; they held 40, 40 and 39 (noise half of it) of 40; spread/cv 0.99, 0.85, 1.83
def test_subset_simulation_finds_a_known_probability_within_its_interval(
    beta, share, held_at_least
):
    held, ratio, results = searches(subset_simulation, known(beta, share))
    assert held >= held_at_least
    assert ratio.mean() == pytest.approx(1, rel=0.15)
    understated(ratio, results, 1.3 if share is None else 2.5)


@pytest.mark.parametrize("share, held_at_least", [(None, 36), (0.1, 34)])  # 39, 36; 0.97, 1.42
def test_importance_sampling_finds_a_known_probability_within_its_interval(share, held_at_least):
    held, ratio, results = searches(importance_sampling, known(3.719, share))
    assert held >= held_at_least
    assert ratio.mean() == pytest.approx(1, rel=0.1)
    understated(ratio, results, 1.3 if share is None else 1.6)
    r = results[0]
    assert r["runs"] == r["subset"]["runs"] + 1000 and r["runs"] <= r["brute_force_runs"] / 20
    assert r["failure_region"][0] == pytest.approx(3.8 if share else 2.8, abs=0.3)


def test_importance_sampling_says_when_its_failures_are_too_few_to_trust():
    """Kish's effective number of failures: 30 or more on a noise-free plane at 1e-4, fewer
    where the noise makes half the margin (its interval then held the truth in 80 of 100
    searches, against 93 of 100), and the command says so."""
    from dockctl.cli.estimate import lines

    free, noisy = ([importance_sampling(known(3.719, share), 3, fresh_seeds(k << 20),
                                        np.random.default_rng(k)) for k in range(10)]
                   for share in (None, 0.5))  # fmt: skip
    assert min(r["failures_effective"] for r in free) >= rare.EFFECTIVE_FAILURES
    assert max(r["failures_effective"] for r in noisy) < rare.EFFECTIVE_FAILURES
    doc = {**noisy[0], "file": "f.yaml", "samples": 1000, "event": "failed"}
    doc["failure_region"] = {"p": {"value": 1.0, "z": 3.0}}
    warning = [line for line in lines(doc, 0.1) if line.startswith("only ")]
    assert warning == [
        f"only {noisy[0]['failures_effective']:.1f} of those failures count (their weights "
        "spread, as where noise makes the failures): the interval may be too narrow; the "
        "subset simulation's, or --repeats, holds better"
    ]
    free_doc = {
        **free[0],
        "file": "f.yaml",
        "samples": 1000,
        "failure_region": doc["failure_region"],
    }
    assert not [line for line in lines(free_doc, 0.1) if line.startswith("only ")]


def test_pooled_searches_take_their_interval_from_their_spread():
    g, truth = known(3.719, 0.5), norm.sf(3.719)
    held = 0
    for k in range(20):  # the same 80 searches as above, in fours
        docs = [subset_simulation(g, 3, fresh_seeds(j << 20), np.random.default_rng(j)) for j in range(4 * k, 4 * k + 4)]  # fmt: skip
        d = pooled(docs)
        p = np.array([x["probability"] for x in docs])
        assert d["probability"] == pytest.approx(p.mean()) and d["runs"] == sum(
            x["runs"] for x in docs
        )
        half = t_dist.ppf(0.975, 3) * p.std(ddof=1) / 2
        assert d["ci95"] == pytest.approx([max(0, p.mean() - half), p.mean() + half])
        held += d["ci95"][0] <= truth <= d["ci95"][1]
    assert held >= 17  # 18 of 20, where each search's own interval held it in 63 of 80


def test_a_rate_of_1e_4_takes_a_tenth_of_the_runs_of_plain_monte_carlo():
    r = subset_simulation(plane(3.719), 3, no_seeds, np.random.default_rng(0))
    assert len(r["levels"]) in (4, 5) and r["runs"] == sum(lv["runs"] for lv in r["levels"])
    assert r["levels"][0]["runs"] == 1000 and all(lv["runs"] <= 900 for lv in r["levels"][1:])
    assert r["brute_force_runs"] == brute_force_runs(r["probability"], r["cv"])
    assert r["runs"] <= r["brute_force_runs"] / 10


def test_plain_monte_carlo_has_the_wilson_interval():
    r = monte_carlo(plane(2.326), 3, no_seeds, np.random.default_rng(1), 20000)
    assert r["runs"] == 20000 and r["ci95"][0] <= norm.sf(2.326) <= r["ci95"][1]
    assert r["probability"] == r["failed"] / 20000


CAMPAIGN = """
name: rare
seed: 3
base: {steps: docking, start: {x: 0.5, y: 0.5}, time_limit_s: 60, control: {variant: robust}}
monte_carlo:
  cases: 100
  params:
    current.speed: {dist: normal, mean: 0.0, std: 0.02}
    current.direction_deg: {dist: uniform, low: -180, high: 180}
"""


TUMBLING = """
name: tumbling
seed: 5
base: {time_limit_s: 60, control: {variant: paper}}
monte_carlo:
  cases: 100
  params:
    current.speed: {dist: uniform, low: 0.0, high: 0.5}
    start.x: {dist: uniform, low: -15, high: -5}
"""


@pytest.mark.slow
def test_the_tumble_is_an_event_of_its_own(tmp_path):
    """--event tumbled counts the cases past the safety envelope (the paper's laws pitch over
    beyond the Munk speed), a subset of the failures of the same draws; the robust variant's
    R1 keeps every one inside it."""
    f = write(tmp_path, TUMBLING)
    args = ("--method", "monte-carlo", "--samples", "40", "-j", "2", "--json")
    doc = {e: json.loads(dockctl("estimate", f, *args, "--event", e).stdout) for e in EVENTS}
    assert [doc[e]["event"] for e in EVENTS] == list(EVENTS)
    tumbled, failed = doc["tumbled"]["failed"], doc["failure"]["failed"]
    assert 0 < tumbled < failed <= 40
    assert doc["tumbled"]["probability"] == tumbled / 40
    robust = ("--set", "base.control.variant=robust")
    r = dockctl("estimate", f, *args, "--event", "tumbled", *robust)
    assert json.loads(r.stdout)["failed"] == 0
    text = dockctl("estimate", f, *args[:-1], "--event", "tumbled").stdout.splitlines()
    assert text[0].startswith(
        f"tumble probability of {f} (plain Monte-Carlo, 40 runs, {tumbled} tumbled): "
    )
    r = dockctl(
        "estimate", f, *args, "--event", "tumbled", "--set", "base.success.max_attitude_rad=null"
    )
    assert r.returncode == 2 and r.stderr.strip().endswith(
        "--event tumbled needs a safety envelope (success.max_attitude_rad)"
    )


EVENTS = ("failure", "tumbled")


@pytest.mark.slow
def test_the_command_estimates_a_campaigns_failure_rate(tmp_path):
    f = write(tmp_path, CAMPAIGN)
    r = dockctl("estimate", f, "--samples", "100", "--method", "subset", "-j", "1", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["method"] == "subset" and doc["samples"] == 100
    lo, hi = doc["ci95"]
    assert 0 < lo <= doc["probability"] <= hi < 1
    assert doc["runs"] <= 100 + 90 * (len(doc["levels"]) - 1)
    assert set(doc["failure_region"]) == {"current.speed", "current.direction_deg"}
    r = dockctl("estimate", f, "--samples", "100", "-j", "2", "--json")  # importance, by default
    imp = json.loads(r.stdout)
    assert imp["method"] == "importance" and imp["subset"]["probability"] == doc["probability"]
    assert imp["runs"] == doc["runs"] + 100  # the same search on any number of workers, then 100
    assert imp["failure_region"]["current.speed"]["z"] > 1  # where it fails: in a current
    lo, hi = imp["ci95"]
    text = dockctl("estimate", f, "--samples", "100", "-j", "1").stdout.splitlines()
    assert text[0] == (
        f"failure probability of {f} (subset simulation then importance sampling, 100 samples "
        f"a level, p0 0.1): {imp['probability']:.3g} (95% CI {lo:.3g} - {hi:.3g}), coefficient "
        f"of variation {imp['cv']:.2f}"
    )
    (p, (slo, shi)), k = (doc["probability"], doc["ci95"]), imp["failed"]
    assert text[2] == (
        f"importance sampling around them: {k} of 100 failed (the subset simulation alone: "
        f"{p:.3g}, {slo:.3g} - {shi:.3g})"
    )
    # 100 samples make about 10 failures that count: too few for the interval to be trusted
    assert imp["failures_effective"] < 30
    assert text[3].startswith(f"only {imp['failures_effective']:.1f} of those failures count")
    assert text[4].startswith("failures concentrate at current.speed ")
    assert text[5].startswith(f"{imp['runs']:,} runs; plain Monte-Carlo needs about ")
    args = ("--samples", "100", "--method", "subset", "--repeats", "2", "-j", "2")
    both = json.loads(dockctl("estimate", f, *args, "--json").stdout)
    first = {k: v for k, v in doc.items() if k not in ("file", "samples", "event")}
    assert both["repeats"][0] == first and both["runs"] == doc["runs"] + both["repeats"][1]["runs"]
    assert both["probability"] == pytest.approx(
        (doc["probability"] + both["repeats"][1]["probability"]) / 2
    )
    text = dockctl("estimate", f, *args).stdout.splitlines()
    lo, hi = both["ci95"]
    assert text[0] == (
        f"failure probability of {f} (2 searches of subset simulation, 100 samples a level, "
        f"p0 0.1): {both['probability']:.3g} (95% CI {lo:.3g} - {hi:.3g}, from their spread), "
        f"coefficient of variation {both['cv']:.2f}"
    )
    each = [f"{d['probability']:.3g}" for d in both["repeats"]]
    assert text[1] == f"the searches: {', '.join(each)}"


@pytest.mark.parametrize(
    "change, args, message",
    [
        ("sweep: {dt: [0.01, 0.02]}\n", [], "estimate is of one point: a campaign without a sweep"),
        ("", ["--samples", "105"], "--samples 105 --p0 0.1: 105 samples a level with p0 0.1: p0 N must divide N"),
    ],
)  # fmt: skip
def test_what_cannot_be_estimated_is_said_in_one_line(tmp_path, change, args, message):
    f = write(tmp_path, CAMPAIGN + change)
    r = dockctl("estimate", f, "-j", "1", *args)
    assert r.returncode == 2 and r.stdout == ""
    assert message in r.stderr and r.stderr.count("\n") == 1
    plain = write(tmp_path, "name: one\n", "one.yaml")
    r = dockctl("estimate", plain)
    assert r.stderr == f"{plain}: no drawn parameters (monte_carlo.params) to estimate over\n"


def test_a_campaign_that_does_not_fail_is_said_to_have_shown_no_failure(tmp_path):
    f = write(tmp_path, NEVER)
    r = dockctl("estimate", f, "--samples", "20", "--method", "subset", "-j", "1", "--json")
    doc = json.loads(r.stdout)
    assert r.returncode == 0 and doc["probability"] == 0 and doc["ci95"] == [0.0, None]
    assert doc["cv"] is None and doc["brute_force_runs"] is None
    b = doc["stopped_at"]
    assert b > 0 and doc["levels"][-1]["threshold"] == pytest.approx(b, rel=1e-6)  # a plateau
    text = dockctl("estimate", f, "--samples", "20", "-j", "1").stdout.splitlines()
    assert text[0].endswith("0 (95% CI no failure seen)")
    assert text[3].startswith("the lowest margins lie at start.x ")
    assert (
        text[-1]
        == f"the search stopped with its margins at {b:.3g}, short of 0: it found no failure"
    )


NEVER = """
name: never
seed: 3
base: {steps: docking, start: {x: 0.2, y: 0.2}, time_limit_s: 60, control: {variant: robust}}
monte_carlo:
  cases: 10
  params:
    start.x: {dist: uniform, low: 0.1, high: 0.2}
"""


def test_a_failure_region_at_a_choice_is_said_as_the_choice():
    """A drawn choice (faults.active) among the parameters the failures concentrate at is
    text: the line says it as it is (formatting it as a number was an internal error)."""
    from dockctl.cli.estimate import lines

    doc = {
        "file": "f.yaml",
        "event": "tumbled",
        "method": "subset",
        "samples": 100,
        "probability": 1e-3,
        "ci95": [1e-4, 1e-2],
        "cv": 0.5,
        "runs": 300,
        "brute_force_runs": 4000,
        "levels": [{"conditional": 0.1, "threshold": 0.5}, {"conditional": 0.1, "threshold": 0.0}],
        "stopped_at": None,
        "failure_region": {
            "faults.active": {"z": 2.0, "value": "thruster"},
            "current.speed": {"z": 1.0, "value": 0.48},
        },
    }
    text = lines(doc, 0.1)
    assert (
        text[2]
        == "tumbles concentrate at faults.active thruster (z +2.00), current.speed 0.48 (z +1.00)"
    )

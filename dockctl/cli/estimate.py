"""dockctl estimate: a campaign's failure probability, by subset simulation (rates too small to
sample), then importance sampling, or plain Monte-Carlo, with its interval, where the failures
concentrate, and the runs it took (search.rare)."""

from __future__ import annotations

import enum
import json
from typing import Annotated, Any

import numpy as np
import typer

from dockctl.campaign import Campaign, Case, Cases, case_seed, load
from dockctl.cli import options as o
from dockctl.cli.console import fail, out
from dockctl.runner.batch import default_jobs
from dockctl.search import rare
from dockctl.search.runs import Runs

Method = o.EstimateMethod
SEARCHES = {"subset": rare.subset_simulation, "importance": rare.importance_sampling}
_Z_KEY = (2 << 32,)  # spawn key of the search's normal numbers, apart from the cases' (i,)
Event = enum.Enum("Event", {e: e for e in ("failure", "tumbled")}, type=str)
MARGIN = {"failure": None, "tumbled": "envelope"}  # the margin whose sign is the event's
EventOption = Annotated[
    Event,
    typer.Option(
        help="failure: any (the least margin below 0); tumbled: the roll or pitch past the "
        "safety envelope (its margin; a diverged case counts)."
    ),
]


def estimate(
    file: o.CampaignFile,
    method: o.MethodOption = Method.importance,
    samples: o.Samples = rare.SAMPLES,
    p0: o.P0 = rare.P0,
    repeats: o.Pooled = None,
    jobs: o.Jobs = None,
    seed: o.Seed = None,
    set_: o.Sets = None,
    event: EventOption = Event.failure,
    as_json: o.JsonOption = False,
) -> None:
    """Estimate the probability that a case of the campaign fails (its least margin below
    0), or tumbles, over its drawn parameters and noise: the estimate, its 95% interval and
    coefficient of variation, the runs it took, and the plain Monte-Carlo runs the same
    precision takes."""
    c = load(file, set_ or []).campaign
    if seed is not None:
        c = c.model_copy(update={"seed": seed})
    if c.sweep:
        raise fail(f"{file}: estimate is of one point: a campaign without a sweep")
    if not (c.monte_carlo and c.monte_carlo.params):
        raise fail(f"{file}: no drawn parameters (monte_carlo.params) to estimate over")
    if event is Event.tumbled and c.base.success.max_attitude_rad is None:
        raise fail(f"{file}: --event tumbled needs a safety envelope (success.max_attitude_rad)")
    with Runs(jobs or default_jobs()) as runs:
        g = Margins(c, runs, MARGIN[event.value])
        docs = [search(method, g, samples, p0, k) for k in range(repeats or 1)]
    doc = {"file": str(file), "event": event.value, **(rare.pooled(docs) if repeats else docs[0])}
    doc["samples"] = samples
    if as_json:
        typer.echo(json.dumps(doc, indent=1, allow_nan=False))
    else:
        for line in lines(doc, p0):
            out.print(line, markup=False)


def search(method: Method, g: Margins, samples: int, p0: float, k: int = 0) -> dict[str, Any]:
    """The k-th independent search of the campaign's failure probability."""
    key = _Z_KEY + ((k,) if k else ())  # the first is the search of one
    rng = np.random.default_rng(np.random.SeedSequence(g.c.seed, spawn_key=key))
    dims = len(g.c.monte_carlo.params)
    if method.value not in SEARCHES:
        return rare.monte_carlo(g, dims, g.seeds, rng, samples)
    try:
        doc = SEARCHES[method.value](g, dims, g.seeds, rng, samples, p0)
    except ValueError as exc:
        raise fail(f"--samples {samples} --p0 {p0:g}: {exc}") from None
    return {**doc, "failure_region": g.at(np.array(doc["failure_region"]))}


class Margins:
    """The least margin of each (z, seed): the campaign's drawn values at Phi(z), simulated."""

    def __init__(self, c: Campaign, runs: Runs, margin: str | None = None):
        from scipy import stats

        self.c, self.cases, self.runs, self.stats = c, Cases(c), runs, stats
        self.margin, self.issued = margin, 0

    def seeds(self, n: int) -> np.ndarray:
        """n noise seeds not given before (the campaign's case seeds in turn)."""
        out = [case_seed(self.c.seed, self.issued + i) for i in range(n)]
        self.issued += n
        return np.array(out, dtype=np.uint64)

    def drawn(self, z: np.ndarray) -> dict[str, Any]:
        """Each drawn parameter's values at the rows of z."""
        from dockctl.campaign.draws import drawn_values

        u = self.stats.norm.cdf(z)
        params = self.c.monte_carlo.params.items()
        return {p: drawn_values(p, d, u[:, k]) for k, (p, d) in enumerate(params)}

    def at(self, z: np.ndarray) -> dict[str, dict[str, Any]]:
        """Each drawn parameter's normal score and value at one point z."""
        from dockctl.campaign.draws import scalar

        values = self.drawn(z[None, :])
        return {
            p: {"z": float(zk), "value": scalar(values[p][0])}
            for p, zk in zip(values, z, strict=True)
        }

    def __call__(self, z: np.ndarray, seeds: np.ndarray) -> np.ndarray:
        from dockctl.campaign.draws import scalar

        drawn = self.drawn(z)
        work = []
        for i, s in enumerate(seeds.tolist()):
            values = {p: scalar(v[i]) for p, v in drawn.items()}
            work.append((self.cases.scenario(Case(i, f"c{i:04d}", s, values)), s))
        return np.array([m for _, m in self.runs(work, self.margin)])


def _value(v: Any) -> str:
    """A drawn value as the text says it: a number to 4 digits, a choice as it is."""
    return f"{v:.4g}" if isinstance(v, int | float) and not isinstance(v, bool) else str(v)


def _plain(doc: dict[str, Any]) -> str:
    bf = doc["brute_force_runs"]
    return f"; plain Monte-Carlo needs about {bf:,} for the same precision" if bf else ""


def _ci(ci95: list[float | None]) -> str:
    lo, hi = ci95
    return f"{lo:.3g} - {hi:.3g}" if hi is not None else "no failure seen"


def lines(doc: dict[str, Any], p0: float) -> list[str]:
    p = doc["probability"]
    what = "tumble" if doc.get("event") == "tumbled" else "failure"
    verb = "tumbled" if what == "tumble" else "failed"
    how = {
        "subset": f"subset simulation, {doc['samples']} samples a level, p0 {p0:g}",
        "importance": f"subset simulation then importance sampling, {doc['samples']} samples a "
        f"level, p0 {p0:g}",
        "monte-carlo": f"plain Monte-Carlo, {doc['samples']} runs"
        + (f", {doc['failed']} {verb}" if "failed" in doc else ""),
    }[doc["method"]]
    ci = _ci(doc["ci95"])
    cv = "" if doc["cv"] is None else f", coefficient of variation {doc['cv']:.2f}"
    if "repeats" in doc:
        each = ", ".join(f"{d['probability']:.3g}" for d in doc["repeats"])
        return [
            f"{what} probability of {doc['file']} ({len(doc['repeats'])} searches of "
            f"{how}): {p:.3g} (95% CI {ci}, from their spread){cv}",
            f"the searches: {each}",
            f"{doc['runs']:,} runs" + _plain(doc),
        ]
    out = [f"{what} probability of {doc['file']} ({how}): {p:.3g} (95% CI {ci}){cv}"]
    if doc["method"] != "monte-carlo":
        search = doc.get("subset", doc)
        steps = ", ".join(
            f"{lv['conditional']:.3g} below {lv['threshold']:.3g}"
            if k
            else f"{lv['conditional']:.3g}"
            for k, lv in enumerate(search["levels"])
        )
        out.append(f"levels: {steps}" + ("" if search["stopped_at"] else " (the last below 0)"))
        if doc["method"] == "importance":
            alone = f"{search['probability']:.3g}, {_ci(search['ci95'])}"
            out.append(
                f"importance sampling around them: {doc['failed']} of {doc['samples']} {verb} "
                f"(the subset simulation alone: {alone})"
            )
            if doc["failed"] and doc["failures_effective"] < rare.EFFECTIVE_FAILURES:
                out.append(
                    f"only {doc['failures_effective']:.1f} of those failures count (their "
                    "weights spread, as where noise makes the failures): the interval may be "
                    "too narrow; the subset simulation's, or --repeats, holds better"
                )
        top = sorted(doc["failure_region"].items(), key=lambda kv: -abs(kv[1]["z"]))[:3]
        at = ", ".join(f"{p} {_value(v['value'])} (z {v['z']:+.2f})" for p, v in top)
        where = f"{what}s concentrate" if doc["probability"] > 0 else "the lowest margins lie"
        out.append(f"{where} at {at}")
        out.append(f"{doc['runs']:,} runs" + _plain(doc))
    stopped = doc.get("subset", doc).get("stopped_at")
    if stopped is not None:
        out.append(
            f"the search stopped with its margins at {stopped:.3g}, short of 0: it found "
            f"{'no failure' if doc['probability'] == 0 else 'too few failures to trust'}"
        )
    return out

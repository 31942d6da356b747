"""dockctl boundary: where along one axis a campaign's success probability crosses its levels,
for each point of the other axes, found by a sequential search (search.boundary)."""

from __future__ import annotations

import html
import itertools
import json
from pathlib import Path
from typing import Any

import typer
import yaml
from pydantic import ValidationError

from dockctl.campaign import Campaign, load
from dockctl.campaign.paths import SCENARIO_LEAVES, with_overrides
from dockctl.cli import options as o
from dockctl.cli.console import fail, out, write_output
from dockctl.runner.batch import default_jobs
from dockctl.search import boundary as b
from dockctl.search.runs import Runs
from dockctl.sim.row import validation_problem

BOUNDARY = "boundary.json"


def boundary(
    file: o.CampaignFile,
    axis: o.SearchAxis,
    over: o.Over = None,
    range_: o.SearchRange = None,
    resolution: o.Resolution = None,
    levels: o.Levels = "0.5,0.9",
    repeats: o.Repeats = b.REPEATS,
    max_runs: o.MaxRuns = b.MAX_RUNS,
    jobs: o.Jobs = None,
    seed: o.Seed = None,
    set_: o.Sets = None,
    output: o.BoundaryDir = None,
    as_json: o.JsonOption = False,
) -> None:
    """Find where the success probability along --axis crosses each level, at each point of
    the other axes, by runs that gather near the crossings (each a fresh draw of the
    campaign's Monte-Carlo parameters); each crossing with its 95% interval."""
    c = load(file, set_ or []).campaign
    if seed is not None:
        c = c.model_copy(update={"seed": seed})
    plan = _plan(c, axis, over or [], range_, resolution, max_runs)
    chosen = _levels(levels)
    searches = [
        b.Search(plan.lo, plan.hi, plan.resolution, chosen, repeats, max_runs) for _ in plan.points
    ]
    with Runs(jobs or default_jobs()) as runs:
        b.search_all(searches, b.Runner(plan, runs))
    per_value = c.monte_carlo.cases if c.monte_carlo else repeats
    doc = {
        "file": str(file),
        "axis": axis,
        "range": [plan.lo, plan.hi],
        "resolution": plan.resolution,
        "levels": list(chosen),
        "points": [{"at": p, **s.result()} for p, s in zip(plan.points, searches, strict=True)],
        "runs": sum(s.total for s in searches),
        "grid_runs": len(plan.points) * b.grid_runs(plan.lo, plan.hi, plan.resolution, per_value),
        "grid_runs_a_value": per_value,
    }
    if output is not None:
        _write(output, doc)
    if as_json:
        typer.echo(json.dumps(doc, indent=1, allow_nan=False))
    else:
        for line in lines(doc):
            out.print(line, markup=False)


def _plan(
    c: Campaign, axis: str, over: list[str], range_: str | None, res: float | None, runs: int
) -> b.Plan:
    leaf = SCENARIO_LEAVES.get(axis)
    if leaf is None or not leaf.numeric:
        raise fail(f"--axis {axis}: not a numeric scenario field")
    if not leaf.continuous:
        raise fail(f"--axis {axis}: a whole number, not a continuous field; sweep its values")
    swept = [float(v) for v in c.sweep.get(axis, [])]
    if range_ is not None:
        try:
            lo, hi = (float(x) for x in range_.split(","))
        except ValueError:
            raise fail(f"--range {range_}: two numbers, LO,HI") from None
    elif len(swept) >= 2:
        lo, hi = min(swept), max(swept)
    else:
        raise fail(f"--range LO,HI: {axis} is not swept by {c.name}: give its range")
    if not lo < hi:
        raise fail(f"--range {lo:g},{hi:g}: LO must be below HI")
    steps = sorted({round(y - x, 12) for x, y in itertools.pairwise(sorted(set(swept)))})
    res = res or (steps[0] if steps else (hi - lo) / 20)
    if not 0 < res <= hi - lo:
        raise fail(f"--resolution {res:g}: above 0 and at most the range ({hi - lo:g})")
    points = _points(c, axis, over)
    for p in points:
        for v in (lo, hi):
            try:
                with_overrides(c.base, {**p, axis: v})
            except ValidationError as exc:
                raise fail(
                    f"{axis}={v:g} at {p or 'the base'}: {validation_problem(exc)}"
                ) from None
    return b.Plan(axis, lo, hi, res, points, b.pool_of(c, runs))


def _points(c: Campaign, axis: str, over: list[str]) -> list[dict[str, Any]]:
    """The grid of the other axes: --over's, else the campaign's sweep without the axis."""
    axes: dict[str, list[Any]] = {}
    for item in over:
        path, sep, values = item.partition("=")
        if not sep or path not in SCENARIO_LEAVES or path == axis:
            raise fail(f"--over {item}: PATH=V1,V2,... of another scenario field")
        try:
            axes[path] = [yaml.safe_load(v) for v in values.split(",")]
        except yaml.YAMLError:
            raise fail(f"--over {item}: each value is YAML (V1,V2,... without brackets)") from None
    if not over:
        axes = {p: v for p, v in c.sweep.items() if p != axis}
    return [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]


def _levels(text: str) -> tuple[float, ...]:
    try:
        levels = tuple(float(x) for x in text.split(","))
    except ValueError:
        levels = ()
    if not levels or not all(0 < L < 1 for L in levels):
        raise fail(f"--levels {text}: probabilities between 0 and 1, such as 0.5,0.9")
    return levels


def _write(directory: Path, doc: dict[str, Any]) -> None:
    """boundary.json and boundary.html (the terminal's table and the crossings' figure)."""
    from dockctl.report.figures import boundary as figure
    from dockctl.report.html import img, page

    text = lines(doc)
    body = f"<h1>{html.escape(text[0])}</h1><pre>{html.escape(chr(10).join(text[1:]))}</pre>"
    body += img(figure(doc), "Crossings of the success levels")
    directory.mkdir(parents=True, exist_ok=True)
    write_output(directory / BOUNDARY, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    write_output(directory / "boundary.html", page("dockctl boundary", body))


def lines(doc: dict[str, Any]) -> list[str]:
    """The crossings of each point of the other axes, and the runs against a grid's."""
    lo, hi = doc["range"]
    head = [f"success of {doc['file']} along {doc['axis']}, {lo:g} to {hi:g}, resolution "
            f"{doc['resolution']:g}"]  # fmt: skip
    names = list(doc["points"][0]["at"]) if doc["points"] else []
    cols = [" ".join(names) or "point", *(f"p {L:g} at (95% CI)" for L in doc["levels"]), "runs"]
    rows = [
        [" ".join(f"{v}" for v in p["at"].values()) or "base",
         *(crossing_text(x, doc["range"]) for x in p["crossings"]), str(p["runs"])]
        for p in doc["points"]
    ]  # fmt: skip
    widths = [max(len(r[j]) for r in [cols, *rows]) for j in range(len(cols))]
    table = [
        "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
        for r in [cols, *rows]
    ]
    tail = (f"{doc['runs']} runs; a grid of the same resolution, with {doc['grid_runs_a_value']} "
            f"runs a value (the campaign's draws): {doc['grid_runs']}")  # fmt: skip
    return [*head, *table, tail]


def crossing_text(x: dict[str, Any], span: list[float]) -> str:
    if x["beyond"] == "above":
        return f"above {span[1]:g}"
    if x["beyond"] == "below":
        return f"below {span[0]:g}"
    lo, hi = x["ci95"]
    return f"{x['value']:.4g} ({lo:.4g} - {hi:.4g})"

"""dockctl compare: two runs, or two values of a run's swept axis, compared case by case."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from dockctl.cli import options as o
from dockctl.cli.console import EXIT_OK, fail, out, write_output
from dockctl.errors import DockctlError
from dockctl.report import compare as c
from dockctl.report.table import Table
from dockctl.runner.directory import refuse_overwriting
from dockctl.runner.state import read_table

EXIT_WORSE = o.EXIT_WORSE


def compare(
    run_a: o.RunA,
    run_b: o.RunB = None,
    axis: o.CompareAxis = None,
    paired: o.Paired = False,
    unpaired: o.Unpaired = False,
    alpha: o.Alpha = c.ALPHA,
    html: o.HtmlPage = None,
    fail_if_worse: o.FailIfWorse = False,
    as_json: o.JsonOption = False,
) -> None:
    """Compare B against A: success (exact McNemar test on pairs, Fisher's on two samples),
    outcome transitions, and time to dock, landing offset, energy and least margin. Cases
    pair up when both sides flew the same draws with the same seeds."""
    if paired and unpaired:
        raise fail("--paired and --unpaired: choose one")
    if (axis is None) == (run_b is None):
        raise fail("compare: give DIR_A and DIR_B, or one DIR with --axis PATH")
    if html is not None:
        _refused(html, [d for d in (run_a, run_b) if d is not None])
    try:
        a, b, pairing = _sides(run_a, run_b, axis)
        if paired and not pairing.holds:
            raise fail(f"--paired: the cases do not pair up: {pairing.why_not}")
        if unpaired:
            pairing = c.Pairing(pairing.a[:0], pairing.b[:0], "--unpaired")
        doc = c.compare(a, b, pairing, alpha)
    except DockctlError as exc:
        raise fail(str(exc)) from None
    if as_json:
        typer.echo(json.dumps(doc, indent=1, allow_nan=False))
    else:
        for line in c.text_lines(doc):
            out.print(line, markup=False)
    if html is not None:
        from dockctl.report.html import compare_page

        write_output(html, compare_page(doc, c.margins(a, b, pairing)))
        if not as_json:
            out.print(f"html: {html}", markup=False)
    raise typer.Exit(EXIT_WORSE if fail_if_worse and doc["verdict"] == "worse" else EXIT_OK)


def _sides(run_a: Path, run_b: Path | None, axis: str | None) -> tuple[c.Side, c.Side, c.Pairing]:
    """The two sides and how they pair: two runs by case index, an axis's values by draw."""
    if axis is not None:
        path, _, values = axis.partition("=")
        a, b = c.axis_sides(_table(run_a), str(run_a), path, [v for v in values.split(",") if v])
        return a, b, c.pair_draws(a, b)
    a, b = c.Side.of(_table(run_a), str(run_a)), c.Side.of(_table(run_b), str(run_b))
    return a, b, c.pair_runs(a, b)


def _table(run_dir: Path) -> Table:
    try:
        return read_table(run_dir)
    except FileNotFoundError:
        raise fail(f"{run_dir}: no cases table (cases.parquet): not a run directory") from None


def _refused(path: Path, run_dirs: list[Path]) -> None:
    try:
        refuse_overwriting(path, [], run_dirs)
    except DockctlError as exc:
        raise fail(str(exc)) from None

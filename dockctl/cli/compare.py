"""dockctl compare: two runs, or two values of a run's swept axis, compared case by case."""

from __future__ import annotations

import json

import typer

from dockctl import api
from dockctl.cli import options as o
from dockctl.cli.console import EXIT_OK, fail, out
from dockctl.errors import DockctlError
from dockctl.report import compare as c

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
    try:
        doc = api.compare(
            run_a,
            run_b,
            axis=axis,
            paired=True if paired else (False if unpaired else None),
            alpha=alpha,
            html=html,
        )
    except DockctlError as exc:
        raise fail(str(exc)) from None
    if as_json:
        typer.echo(json.dumps(doc, indent=1, allow_nan=False))
    else:
        for line in c.text_lines(doc):
            out.print(line, markup=False)
        if html is not None:
            out.print(f"html: {html}", markup=False)
    raise typer.Exit(EXIT_WORSE if fail_if_worse and doc["verdict"] == "worse" else EXIT_OK)

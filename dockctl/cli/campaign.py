"""dockctl validate, schema, cases and examples: campaign files checked, described, expanded
and the shipped ones listed or written out."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from dockctl import campaign as campaign_mod
from dockctl.cli.console import EXIT_INPUT, err, fail, out, write_output
from dockctl.cli.options import JsonOption
from dockctl.errors import ScenarioError, printable


def _load(file: Path) -> campaign_mod.Loaded:
    try:
        return campaign_mod.load(file)
    except ScenarioError as exc:
        raise fail(exc.problems) from None


def validate(
    files: Annotated[list[Path], typer.Argument(metavar="FILE", help="Campaign YAML files.")],
    as_json: JsonOption = False,
) -> None:
    """Check campaign files; print every problem with its file, line and field."""
    report_ = []
    for f in files:
        try:
            loaded = campaign_mod.load(f)
        except ScenarioError as exc:
            report_.append({"file": str(f), "ok": False, "cases": None, "problems": exc.problems})
            if not as_json:
                for line in exc.problems:
                    err.print(line, markup=False)
            continue
        n = campaign_mod.case_count(loaded.campaign)
        report_.append({"file": str(f), "ok": True, "cases": n, "problems": []})
        if not as_json:
            out.print(f"{f}: ok, {n} case{'s' if n != 1 else ''}", markup=False)
    if as_json:
        typer.echo(json.dumps({"files": report_}, indent=1))
    if not all(r["ok"] for r in report_):
        raise typer.Exit(EXIT_INPUT)


def schema(
    output: Annotated[
        Path | None,
        typer.Option(
            "-o", "--output", metavar="FILE", help="Write it to FILE instead.", show_default=False
        ),
    ] = None,
) -> None:
    """Print the JSON Schema of campaign files, for editors: every field with its units,
    range and default, and the dotted paths sweep and monte_carlo.params take."""
    from dockctl.campaign.schema import schema_text

    text = schema_text()
    if output is None:
        typer.echo(text, nl=False)
        return
    write_output(output, text)


def cases(
    file: Annotated[Path, typer.Argument(metavar="FILE", help="Campaign YAML file.")],
    as_json: JsonOption = False,
) -> None:
    """List the expanded cases, tab-separated: id, seed and the swept and drawn values."""
    loaded = _load(file)
    table = campaign_mod.Cases(loaded.campaign)
    paths = list(loaded.campaign.sweep) + list(table.draws)
    if as_json:
        rows = [
            {"id": c.id, "seed": c.seed, "values": {p: c.overrides[p] for p in paths}}
            for c in table
        ]
        typer.echo(json.dumps({"paths": paths, "cases": rows}, indent=1))
        return
    typer.echo("\t".join(["id", "seed", *paths]))
    for c in table:
        values = (_short(c.overrides[p]) for p in paths)
        typer.echo("\t".join(printable(v) for v in [c.id, str(c.seed), *values]))


def _short(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def examples(
    name: Annotated[
        str | None,
        typer.Argument(
            metavar="NAME",
            help="A shipped campaign: print it (or write it with -o). Without NAME: list them.",
            show_default=False,
        ),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o", "--output", metavar="FILE", help="Write it to FILE.", show_default=False
        ),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace FILE if it exists.")] = False,
    as_json: JsonOption = False,
) -> None:
    """The campaigns shipped with dockctl: listed, printed or written to a file to edit.
    `dockctl run example:NAME` runs one as it is."""
    from dockctl.api import examples as shipped
    from dockctl.campaign import examples as files

    if name is None:
        if output is not None:
            raise fail("examples: -o writes one example: name it")
        listed = shipped()
        if as_json:
            typer.echo(json.dumps({"examples": listed}, indent=1))
            return
        width = max(map(len, listed))
        for n, what in listed.items():
            out.print(f"{n:<{width}}  {what}", markup=False)
        return
    try:
        text = files.path(name).read_text("utf-8")
    except ScenarioError as exc:
        raise fail(exc.problems) from None
    if as_json:
        raise fail("examples: --json lists the examples; give no NAME")
    if output is None:
        typer.echo(text, nl=False)
        return
    write_output(output, text, replace=force)
    out.print(f"{output}: written from example:{files.path(name).stem}", markup=False)

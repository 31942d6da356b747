"""dockctl controllers and check-controller: the installed controllers, and a plugin's
conformance (runner.conformance)."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from dockctl.cli.console import EXIT_INPUT, err, out
from dockctl.cli.options import JsonOption


def controllers(as_json: JsonOption = False) -> None:
    """List the controllers a scenario may choose (control.variant): the built-in two and
    those of installed packages (entry-point group dockctl.controllers), with each one's
    package, version and parameters."""
    from dockctl.campaign.controllers import controllers as installed

    rows = []
    for name, c in installed().items():
        params = (
            {}
            if c.params is None or c.problem
            else {k: getattr(c.params(), k) for k in c.params.model_fields}
        )
        rows.append(
            {
                "name": name,
                "package": c.package,
                "version": c.version,
                "description": c.description,
                "hooks": c.hooks or None,
                "params": params,
                "state_size": c.state_size,
                "problem": c.problem or None,
            }
        )
    if as_json:
        typer.echo(json.dumps({"controllers": rows}, indent=1))
        return
    width = max(len(r["name"]) for r in rows)
    pkg = max(len(f"{r['package']} {r['version']}") for r in rows)
    for r in rows:
        head = f"{r['name']:<{width}}  {r['package'] + ' ' + r['version']:<{pkg}}"
        typer.echo(f"{head}  {r['description']}")
        if r["problem"]:
            typer.echo(f"{'':<{width}}  cannot be loaded: {r['problem']}")
        elif r["params"]:
            said = ", ".join(f"{k}={v}" for k, v in r["params"].items())
            typer.echo(f"{'':<{width}}  params: {said}")


def check_controller(
    name: Annotated[str, typer.Argument(metavar="NAME", help="The controller's name.")],
    as_json: JsonOption = False,
) -> None:
    """Check a controller plugin: its declaration and hooks' signatures, that its sources
    read only what they are given, each hook on a probe, determinism and outcomes on the
    smoke cases, and its time per step. Exit code 1 when a check fails, 2 for no such
    controller."""
    from dockctl.campaign.controllers import controllers as installed
    from dockctl.runner.conformance import check

    if name not in installed():
        err.print(f"no controller {name!r}: installed are {', '.join(installed())}", markup=False)
        raise typer.Exit(EXIT_INPUT)
    checks = check(name)
    ok = all(c.ok for c in checks)
    if as_json:
        rows = [{"check": c.name, "ok": c.ok, "said": c.said} for c in checks]
        typer.echo(json.dumps({"controller": name, "ok": ok, "checks": rows}, indent=1))
    else:
        for c in checks:
            out.print(f"{'ok  ' if c.ok else 'FAIL'} {c.name}: {c.said}", markup=False)
        out.print(f"{name}: {'conforms' if ok else 'does not conform'}", markup=False)
    if not ok:
        raise typer.Exit(1)

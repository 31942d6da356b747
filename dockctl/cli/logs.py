"""dockctl inspect and plot: one case's log, read back."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from dockctl.cli.console import fail, out, table, write_output
from dockctl.cli.options import JsonOption, LogFile, PlotFormat
from dockctl.errors import LogError
from dockctl.logs.read import inspect as inspect_log
from dockctl.logs.write import ATTACHMENT
from dockctl.rundir import LOGS
from dockctl.runner.directory import RunError, refuse_overwriting


def inspect(
    file: LogFile,
    extract_scenario: Annotated[
        Path | None,
        typer.Option(
            metavar="OUT",
            help="Write the embedded reproduction file (a one-case campaign) here.",
            show_default=False,
        ),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="With --extract-scenario: replace an existing file.")
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Show a log's channels (message counts, time range) and outcome."""
    try:
        info = inspect_log(file)
    except LogError as exc:
        raise fail(str(exc)) from None
    if as_json:
        doc = {"file": str(file), **info, "attachments": sorted(info["attachments"])}
        typer.echo(json.dumps(doc, indent=1))
    else:
        _print_log(file, info)
    if extract_scenario is not None:
        _extract(file, info, extract_scenario, quiet=as_json, force=force)


def plot(
    file: LogFile,
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="DIR",
            help="Directory for the figures (default: next to the log, <log name>-figures).",
            show_default=False,
        ),
    ] = None,
    fmt: Annotated[PlotFormat, typer.Option("--format", help="Image format.")] = "png",
) -> None:
    """Draw one case's figures from its log, in the style of the paper's figures 7 to 12:
    positions and heading, velocities, eps and gamma, forces with their bounds, estimates
    against the truth, visual errors, roll and height in step 2."""
    from dockctl.report.caseplots import plot_log

    out_dir = output if output is not None else file.with_name(f"{file.stem}-figures")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        written = plot_log(file, out_dir, fmt.value)
    except LogError as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{out_dir}: cannot write there ({exc.strerror})") from None
    for path in written:
        out.print(str(path), markup=False)


def _print_log(file: Path, info: dict[str, Any]) -> None:
    table(
        f"{file} ({info['messages']} messages)",
        ["topic", "schema", "messages", "from [s]", "to [s]"],
        [
            [
                c["topic"],
                c["schema"],
                str(c["messages"]),
                f"{c['start_s']:.2f}",
                f"{c['end_s']:.2f}",
            ]
            for c in info["channels"]
        ],
        right_from=2,
    )
    outcome = {k: json.loads(v) for k, v in info["metadata"].get("outcome", {}).items()}
    case = info["metadata"].get("case", {})
    if outcome:
        ttd = outcome.get("time_to_dock_s")
        out.print(
            f"case {case.get('id', '?')} (seed {case.get('seed', '?')}): {outcome['outcome']}"
            + (f", docked at {ttd:.2f} s" if ttd is not None else "")
            + (
                f", landing offset {outcome['landing_offset_m']:.4f} m"
                if outcome.get("landing_offset_m") is not None
                else ""
            ),
            markup=False,
        )


def _extract(file: Path, info: dict[str, Any], to: Path, quiet: bool, force: bool) -> None:
    data = info["attachments"].get(ATTACHMENT)
    if data is None:
        raise fail(f"{file}: has no {ATTACHMENT} attachment")
    try:
        own_run = [file.parent.parent] if file.parent.name == LOGS else []  # its run's files
        refuse_overwriting(to, [file], own_run)
    except RunError as exc:
        raise fail(str(exc)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise fail(f"{file}: its {ATTACHMENT} attachment is not UTF-8 text") from None
    write_output(to, text, replace=force)
    if not quiet:
        out.print(f"scenario written to {to}", markup=False)

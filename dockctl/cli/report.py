"""dockctl report: a finished run's summary printed again, its report written or re-rendered."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dockctl.cli.console import err, exit_code, fail, out, print_summary
from dockctl.errors import DockctlError
from dockctl.fsutil import RefusedError
from dockctl.rundir import SUMMARY_JSON
from dockctl.runner.directory import refuse_overwriting
from dockctl.runner.finished import export_csv, not_a_summary, rendered, rewritten


def report(
    run_dir: Annotated[
        Path,
        typer.Argument(
            metavar="DIR", help="A finished run's output directory, or its summary.json."
        ),
    ],
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            metavar="FILE",
            help="Write the HTML report here (the run directory is left as it is).",
            show_default=False,
        ),
    ] = None,
    write: Annotated[
        bool,
        typer.Option(
            "--write", help="Re-render summary.json, summary.md and report.html in the run."
        ),
    ] = False,
    csv: Annotated[
        Path | None,
        typer.Option(
            "--csv",
            metavar="FILE",
            help="Export the cases table (cases.parquet) as CSV to FILE: a row per case.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Print a run's summary from its summary.json; write its HTML report with -o, its cases
    as CSV with --csv (the run's files are left as they are unless --write)."""
    directory = run_dir.parent if run_dir.name == SUMMARY_JSON else run_dir
    summary = _rendered(directory, write, output, csv)
    if write:
        files = ", ".join(f.name for f in rewritten(directory))
        out.print(f"rewrote {files} in {directory}", markup=False)
    for label, path in (("report", output), ("csv", csv)):
        if path is not None:
            out.print(f"{label}: {path}", markup=False)
    raise typer.Exit(exit_code(summary))


def _rendered(directory: Path, write: bool, output: Path | None, csv: Path | None) -> dict:
    """The run's summary printed, its files written as asked; a located exit 2 otherwise."""
    try:
        if output is not None and csv is not None and output.resolve() == csv.resolve():
            raise RefusedError(f"{output}: named by both -o and --csv; name two files")
        for path in (p for p in (output, csv) if p is not None):
            refuse_overwriting(path, [], [directory])
        summary, notices = rendered(directory, write, output)
        if csv is not None:
            export_csv(directory, csv)
        for notice in notices:
            err.print(notice, markup=False)
        print_summary(summary, directory)
    except RefusedError as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{exc.filename or directory}: cannot write ({exc.strerror})") from None
    except DockctlError as exc:
        raise fail(str(exc)) from None
    except (KeyError, TypeError, ValueError) as exc:  # an aggregate edited by hand
        raise fail(str(not_a_summary(directory, exc))) from None
    return summary

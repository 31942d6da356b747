"""dockctl report: a finished run's summary printed again, its report written or re-rendered."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dockctl.cli.console import err, exit_code, fail, out, print_summary
from dockctl.errors import DockctlError
from dockctl.fsutil import RefusedError
from dockctl.run.directory import refuse_overwriting
from dockctl.run.finished import not_a_summary, rendered, rewritten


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
            "--write", help="Re-render summary.csv, summary.md and report.html in the run."
        ),
    ] = False,
) -> None:
    """Print a run's summary from its summary.json; write its HTML report with -o (the run's
    files are left as they are unless --write)."""
    directory = run_dir.parent if run_dir.name == "summary.json" else run_dir
    try:
        if output is not None:
            refuse_overwriting(output, [], [directory])
        summary, notices = rendered(directory, write, output)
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
    if write:
        files = ", ".join(f.name for f in rewritten(directory))
        out.print(f"rewrote {files} in {directory}", markup=False)
    if output is not None:
        out.print(f"report: {output}", markup=False)
    raise typer.Exit(exit_code(summary))

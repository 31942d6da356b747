"""The typer application and its commands' help conventions."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from dockctl import __version__
from dockctl.cli.console import out


def _version(value: bool) -> None:
    if value:
        out.print(f"dockctl {__version__}", markup=False)
        raise typer.Exit()


app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    help="Batch scenario runner for the two-step planar docking of the HOME-I AUV.",
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # click's plain help and one-line usage errors, also off a terminal
)


class Command(typer.core.TyperCommand):
    """click's conventions for a command's help: FILE in the usage line (not {FILE}), and no
    type label beside an argument, whose name says what it is."""

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        pieces = super().collect_usage_pieces(ctx)
        return [p.replace("{", "").replace("}", "") for p in pieces]

    def format_options(self, ctx: Any, formatter: Any) -> None:
        args, opts = [], []
        for param in self.get_params(ctx):
            record = param.get_help_record(ctx)
            if record is None:
                continue
            if param.param_type_name == "argument":
                args.append((record[0].split(" <")[0], record[1]))
            else:
                opts.append(record)
        for title, rows in (("Arguments", args), ("Options", opts)):
            if rows:
                with formatter.section(title):
                    formatter.write_dl(rows)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Batch scenario runner for the two-step planar docking of the HOME-I AUV."""

"""What the command line prints: two consoles that escape control characters, one-line
failures, tables, the progress of a run, a run's summary and its failed cases."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dockctl.errors import (  # noqa: F401 - the commands take the exit codes from here
    EXIT_EXPECTATION,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    exit_code,
    printable,
)
from dockctl.fsutil import RefusedError, atomic_write_text, check_output
from dockctl.report import sequential
from dockctl.report.metrics import attempt_lines, logs_lines, spread_lines
from dockctl.report.sobol import terminal_lines
from dockctl.report.summary import FAILED_SHOWN, failed_cases
from dockctl.report.table import Table as CasesTable
from dockctl.rundir import REPORT, RESOLVED, SUMMARY_MD, TABLE
from dockctl.runner.directory import refuse_overwriting

# Exit codes: 0 all expectations met (or none given), 1 an expectation failed, 2 bad input or
# usage, 3 an internal error (or a case ended in error), 130 interrupted.


class _Console(Console):
    """A console that prints text with its control characters escaped (errors.printable):
    messages quote the user's files, and a file's bytes must not drive the terminal."""

    def print(self, *objects: Any, **kwargs: Any) -> None:
        super().print(*(printable(o) if isinstance(o, str) else o for o in objects), **kwargs)


out = _Console(highlight=False, soft_wrap=True)
err = _Console(stderr=True, highlight=False, soft_wrap=True)


def fail(lines: list[str] | str, code: int = EXIT_INPUT) -> typer.Exit:
    for line in [lines] if isinstance(lines, str) else lines:
        err.print(line, markup=False)
    return typer.Exit(code)


class Progress:
    """A live bar on a terminal; plain periodic lines otherwise (CI logs; every batch with -v)."""

    def __init__(
        self, total: int, already: int = 0, succeeded: int = 0, every_s: float = 5.0, at_most=False
    ):
        self.total, self.done, self.ok = total, already, succeeded
        self.at_most = at_most  # monte_carlo.until: total is the most it runs, and no time left
        self.t0, self.last, self.start_done = time.monotonic(), 0.0, already
        self.every_s = every_s
        self.bar = None
        if err.is_terminal:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(
                TextColumn("simulating"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[ok]} succeeded"),
                TimeRemainingColumn(),
                console=err,
                transient=True,
            )
            self.task = self.bar.add_task("run", total=total, ok=succeeded, completed=already)
            self.bar.start()

    def update(self, cases: int, succeeded: int) -> None:
        self.done += cases
        self.ok += succeeded
        if self.bar is not None:
            self.bar.update(self.task, completed=self.done, ok=self.ok)
            return
        now = time.monotonic()
        if now - self.last >= self.every_s or self.done == self.total:
            self.last = now
            el = now - self.t0
            ran = self.done - self.start_done
            eta = el / ran * (self.total - self.done) if ran else 0.0
            left = "until its answer" if self.at_most else f"about {eta:.0f} s to go"
            of = f"at most {self.total}" if self.at_most else self.total
            err.print(
                f"[{self.done}/{of}] {self.ok} succeeded, {el:.0f} s elapsed, {left}",
                markup=False,
            )

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def table(
    title: str,
    headers: list[str],
    rows: list[list[str]],
    right_from: int,
    failed: list[bool] | None = None,
) -> None:
    """A table on stdout: boxed on a terminal (failed rows red); off one (a CI log, a pipe, a
    file) plain, at full width, columns from right_from on right-aligned."""
    if out.is_terminal:
        t = Table(title=escape(printable(title)), title_justify="left")
        for j, h in enumerate(headers):
            t.add_column(escape(h), justify="right" if j >= right_from else "left", no_wrap=True)
        for i, r in enumerate(rows):
            cells = (escape(printable(v)) for v in r)
            t.add_row(*cells, style="red" if failed and failed[i] else None)
        out.print(t)
        return
    widths = [max(len(x) for x in col) for col in zip(headers, *rows, strict=True)]

    def line(cells: list[str]) -> str:
        padded = [
            c.rjust(w) if j >= right_from else c.ljust(w)
            for j, (c, w) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(padded).rstrip()

    out.print(title, markup=False)
    for cells in [headers, *rows]:
        out.print(line(cells), markup=False)


TABLE_UP_TO = 60  # the case table is printed for runs up to this many cases (all with -v)


def print_summary(
    summary: dict[str, Any], out_dir: Path, verbose: bool = False, report: bool = False
) -> None:
    agg = summary["aggregate"]
    if agg["cases"] and (agg["cases"] <= TABLE_UP_TO or verbose):
        rows = [r for _, r in CasesTable(out_dir / TABLE).rows()]
        numbers = (
            ("time_to_dock_s", 2),
            ("switch_time_s", 2),
            ("landing_offset_m", 4),
            ("touchdown_speed_mps", 3),
        )
        table(
            summary["campaign"]["name"],
            ["case", "outcome", "dock [s]", "switch [s]", "offset [m]", "speed [m/s]"],
            [
                [r["id"], r["outcome"]]
                + ["-" if r[k] is None else f"{r[k]:.{d}f}" for k, d in numbers]
                for r in rows
            ],
            right_from=2,
            failed=[not r["success"] for r in rows],
        )
    lo, hi = agg["success_rate_ci95"]
    rate = agg["success_rate"] or 0.0
    valid = " always-valid" if "until" in agg else ""
    out.print(
        f"{agg['succeeded']}/{agg['cases']} succeeded ({100 * rate:.1f}%, "
        f"95%{valid} CI {100 * lo:.1f}-{100 * hi:.1f}%)",
        markup=False,
    )
    for line in sequential.lines(agg["until"]) if "until" in agg else []:
        out.print(line, markup=False)
    sobol = terminal_lines(summary["sobol"]) if "sobol" in summary else []
    for line in spread_lines(agg) + attempt_lines(agg) + logs_lines(summary["campaign"]) + sobol:
        out.print(line, markup=False)
    fails = {k: v for k, v in agg["outcomes"].items() if k not in ("docked", "positioned")}
    if fails:
        out.print("failures: " + ", ".join(f"{k} {v}" for k, v in fails.items()), markup=False)
    sat = ", ".join(
        f"{a} {100 * (s['max_fraction'] or 0):.1f}%" for a, s in agg["saturation"].items()
    )
    out.print(f"max saturated fraction: {sat}", markup=False)
    for e in summary["expectations"]:
        out.print(f"expectation {'ok' if e['ok'] else 'FAILED'}: {e['reason']}", markup=False)
    if not summary["campaign"]["complete"]:
        out.print("INCOMPLETE: the summary covers the cases that finished", markup=False)
    print_failed(summary, out_dir, verbose)
    out.print(f"summary: {out_dir / SUMMARY_MD}", markup=False)
    if report:
        out.print(f"report: {out_dir / REPORT}", markup=False)


def print_failed(summary: dict[str, Any], out_dir: Path, verbose: bool) -> None:
    """The failed cases, each with its values, reason, log and rerun command (the first
    FAILED_SHOWN, all with -v)."""
    failed = failed_cases(summary, out_dir, out_dir / RESOLVED)
    shown = failed if verbose else failed[:FAILED_SHOWN]
    if failed:
        out.print(f"failed cases ({summary['failed_total']}):", markup=False)
    for f in shown:
        out.print(f"  {f['id']} {f['outcome']}: {f['reason']}", markup=False)
        if f["values"]:
            out.print(f"    values: {f['values']}", markup=False)
        if f["log"]:
            out.print(f"    log: {f['log']}", markup=False)
        out.print(f"    rerun: {f['command']}", markup=False)
    if summary["failed_total"] > len(shown):
        more = summary["failed_total"] - len(shown)
        out.print(f"  and {more} more ({out_dir / TABLE} has every case)", markup=False)


def checked_output(path: Path, replace: bool = True) -> None:
    try:
        check_output(path, replace)
    except RefusedError as exc:
        raise fail(str(exc)) from None


def write_output(path: Path, text: str, replace: bool = True) -> None:
    """A file a command was asked to write: a new path, or an existing regular file when
    replace (never a device, a pipe, a directory or a symbolic link), with the usual mode."""
    checked_output(path, replace)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise fail(f"{path}: cannot write ({exc.strerror})") from None


def notify(message: str) -> None:
    err.print(message, markup=False)


def quiet(message: str) -> None:
    pass


def check_junit(junit: Path, files: list[Path], output: Path | None, failed_from: Path | None):
    """--junit's file, which is written after the runs: refused now if it cannot be."""
    inputs = [*files, *([failed_from / RESOLVED] if failed_from else [])]
    refuse_overwriting(junit, inputs, [d for d in (output, failed_from) if d is not None])
    checked_output(junit)
    if not junit.resolve().parent.is_dir():
        raise fail(f"{junit}: its directory {junit.parent} does not exist")

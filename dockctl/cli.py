"""dockctl command line: the only place that prints for users and picks exit codes.

Exit codes: 0 all expectations met (or none given), 1 an expectation failed, 2 bad input or
usage, 3 an internal error (or a case ended in error), 130 interrupted.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import json
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer
import yaml
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dockctl import __version__, mcaplog, state, yamlsrc
from dockctl import campaign as campaign_mod
from dockctl.errors import DockctlError, LogError, ScenarioError, printable
from dockctl.executor import LOG_MODES, StopRequests, default_jobs
from dockctl.fsutil import RefusedError, atomic_write_text, check_output, read_bounded
from dockctl.htmlreport import REPORT, write_report
from dockctl.metrics import CaseRow
from dockctl.report import FAILED_SHOWN, failed_cases, to_junit, write_summary
from dockctl.runs import AUTO_LOGS_UP_TO, RESOLVED, Run, RunError, select_failed, select_ids

EXIT_OK, EXIT_EXPECTATION, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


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


class _Command(typer.core.TyperCommand):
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


class _Console(Console):
    """A console that prints text with its control characters escaped (errors.printable):
    messages quote the user's files, and a file's bytes must not drive the terminal."""

    def print(self, *objects: Any, **kwargs: Any) -> None:
        super().print(*(printable(o) if isinstance(o, str) else o for o in objects), **kwargs)


out = _Console(highlight=False, soft_wrap=True)
err = _Console(stderr=True, highlight=False, soft_wrap=True)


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


def _fail(lines: list[str] | str, code: int = EXIT_INPUT) -> typer.Exit:
    for line in [lines] if isinstance(lines, str) else lines:
        err.print(line, markup=False)
    return typer.Exit(code)


def _load(file: Path) -> campaign_mod.Loaded:
    try:
        return campaign_mod.load(file)
    except ScenarioError as exc:
        raise _fail(exc.problems) from None


JSON_HELP = "Print one JSON document on stdout instead, for scripts."
JsonOption = Annotated[bool, typer.Option("--json", help=JSON_HELP)]
LogFile = Annotated[Path, typer.Argument(metavar="LOG.mcap", help="A case's MCAP log.")]


@app.command(cls=_Command)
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


@app.command(cls=_Command)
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
    _write_output(output, text)


@app.command(cls=_Command)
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


class _Progress:
    """A live bar on a terminal; plain periodic lines otherwise (CI logs; every batch with -v)."""

    def __init__(self, total: int, already: int = 0, succeeded: int = 0, every_s: float = 5.0):
        self.total, self.done, self.ok = total, already, succeeded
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

    def update(self, rows: list[CaseRow]) -> None:
        self.done += len(rows)
        self.ok += sum(r["success"] for r in rows)
        if self.bar is not None:
            self.bar.update(self.task, completed=self.done, ok=self.ok)
            return
        now = time.monotonic()
        if now - self.last >= self.every_s or self.done == self.total:
            self.last = now
            el = now - self.t0
            ran = self.done - self.start_done
            eta = el / ran * (self.total - self.done) if ran else 0.0
            err.print(
                f"[{self.done}/{self.total}] {self.ok} succeeded, "
                f"{el:.0f} s elapsed, about {eta:.0f} s to go",
                markup=False,
            )

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _table(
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


def _print_summary(
    summary: dict[str, Any], out_dir: Path, verbose: bool = False, report: bool = False
) -> None:
    agg = summary["aggregate"]
    rows = summary["cases"]
    if rows and (len(rows) <= TABLE_UP_TO or verbose):
        numbers = (
            ("time_to_dock_s", 2),
            ("switch_time_s", 2),
            ("landing_offset_m", 4),
            ("touchdown_speed_mps", 3),
        )
        _table(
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
    ttd = agg["time_to_dock_s"]
    rate = agg["success_rate"] or 0.0
    out.print(
        f"{agg['succeeded']}/{agg['cases']} succeeded ({100 * rate:.1f}%, "
        f"95% CI {100 * lo:.1f}-{100 * hi:.1f}%)",
        markup=False,
    )
    if ttd["p50"] is not None:
        out.print(
            f"time to dock: p50 {ttd['p50']:.2f} s, p90 {ttd['p90']:.2f} s, max {ttd['max']:.2f} s",
            markup=False,
        )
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
    _print_failed(summary, out_dir, verbose)
    out.print(f"summary: {out_dir / 'summary.md'}", markup=False)
    if report:
        out.print(f"report: {out_dir / REPORT}", markup=False)


def _print_failed(summary: dict[str, Any], out_dir: Path, verbose: bool) -> None:
    """The failed cases, each with its values, reason, log and rerun command (the first
    FAILED_SHOWN, all with -v)."""
    failed = failed_cases(summary, out_dir)
    shown = failed if verbose else failed[:FAILED_SHOWN]
    if failed:
        out.print(f"failed cases ({len(failed)}):", markup=False)
    for f in shown:
        out.print(f"  {f['id']} {f['outcome']}: {f['reason']}", markup=False)
        if f["values"]:
            out.print(f"    values: {f['values']}", markup=False)
        if f["log"]:
            out.print(f"    log: {f['log']}", markup=False)
        out.print(f"    rerun: {f['command']}", markup=False)
    if len(failed) > len(shown):
        out.print(f"  and {len(failed) - len(shown)} more (summary.csv lists all)", markup=False)


def _exit_code(summary: dict[str, Any]) -> int:
    """The worst of: a case in error (3), a log that could not be written (2), an expectation
    that failed (1)."""
    rows = summary["cases"]
    return max(
        EXIT_INTERNAL * any(r["outcome"] == "error" for r in rows),
        EXIT_INPUT * any(r["log_error"] for r in rows),
        EXIT_EXPECTATION * any(not e["ok"] for e in summary["expectations"]),
    )


LogMode = enum.Enum("LogMode", {m: m for m in LOG_MODES}, type=str)  # choices, completed
PlotFormat = enum.Enum("PlotFormat", {"png": "png", "svg": "svg"}, type=str)
Executor = enum.Enum("Executor", {"local": "local", "dask": "dask"}, type=str)
LogsVia = enum.Enum("LogsVia", {m: m for m in ("auto", "worker", "scheduler")}, type=str)


def _need_dask() -> None:
    """Before anything is written: the Dask executor needs its optional extra."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        from dockctl.daskexec import MISSING

        raise _fail(MISSING) from None


def _seed_range(value: int | None) -> int | None:
    if value is not None and not 0 <= value < 2**63:
        raise typer.BadParameter(f"{value} is not in 0 to 2^63-1")
    return value


# run's arguments and options
_Files = Annotated[
    list[Path] | None,
    typer.Argument(
        metavar="FILE",
        help="Campaign YAML files, each run into its own directory (optional with --failed-from).",
        show_default=False,
    ),
]
_Output = Annotated[
    Path | None,
    typer.Option("-o", "--output", metavar="DIR", help="Output directory (one FILE)."),
]
_Jobs = Annotated[
    int | None,
    typer.Option("-j", "--jobs", metavar="N", help="Worker processes (default: all cores).", min=1),
]
_Logs = Annotated[
    LogMode | None,
    typer.Option(
        help="MCAP logs of every case, of the failed ones, or none (default: all up to "
        f"{AUTO_LOGS_UP_TO} cases, failures above).",
        show_default=False,
    ),
]
_Seed = Annotated[
    int | None,
    typer.Option(
        metavar="N", help="Override the campaign seed (0 to 2^63-1).", callback=_seed_range
    ),
]
_Sets = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="PATH=VALUE",
        help="Override a field for this run: a scenario field (current.speed=0.3) or a "
        "campaign field (seed=3, expect.min_success_rate=0.9); VALUE is YAML. Repeatable.",
        show_default=False,
    ),
]
_Only = Annotated[
    list[str] | None,
    typer.Option(
        metavar="ID",
        help="Run only these cases: ids or their cNNNN prefix; repeatable, or comma-separated.",
        show_default=False,
    ),
]
_FailedFrom = Annotated[
    Path | None,
    typer.Option(
        metavar="DIR",
        help="Rerun the failed cases of an earlier run with their seeds (its campaign.yaml "
        "unless FILE is given).",
        show_default=False,
    ),
]
_Force = Annotated[bool, typer.Option("--force", help="Write into a non-empty output directory.")]
_Resume = Annotated[
    bool,
    typer.Option("--resume", help="Continue the interrupted run in -o DIR: only missing cases."),
]
_RetryErrors = Annotated[
    bool,
    typer.Option("--retry-errors", help="With --resume: run the cases in error again."),
]
_Junit = Annotated[
    Path | None,
    typer.Option(
        metavar="FILE",
        help="Also write JUnit XML here: a test per case and per expectation.",
        show_default=False,
    ),
]
_ExecutorOption = Annotated[
    Executor,
    typer.Option(help="Where the cases run: local processes, or a Dask cluster."),
]
_Scheduler = Annotated[
    str | None,
    typer.Option(
        metavar="ADDRESS",
        help="With --executor dask: a running scheduler (tcp://host:8786); without, a "
        "local cluster of -j workers.",
        show_default=False,
    ),
]
_LogsVia = Annotated[
    LogsVia,
    typer.Option(
        help="With --executor dask: workers write the logs into the run directory, or "
        "return them for dockctl to write; auto: workers write when they see it.",
    ),
]
_NoReport = Annotated[
    bool, typer.Option("--no-report", help="Do not write report.html (the figures).")
]
_Quiet = Annotated[bool, typer.Option("-q", "--quiet", help="Print nothing but problems.")]
_Verbose = Annotated[
    bool,
    typer.Option(
        "-v", "--verbose", help="Also the run's set-up, every batch and every case's row."
    ),
]


@app.command(cls=_Command)
def run(
    files: _Files = None,
    output: _Output = None,
    jobs: _Jobs = None,
    logs: _Logs = None,
    seed: _Seed = None,
    set_: _Sets = None,
    only: _Only = None,
    failed_from: _FailedFrom = None,
    force: _Force = False,
    resume: _Resume = False,
    retry_errors: _RetryErrors = False,
    junit: _Junit = None,
    executor: _ExecutorOption = "local",
    scheduler: _Scheduler = None,
    logs_via: _LogsVia = "auto",
    no_report: _NoReport = False,
    as_json: JsonOption = False,
    quiet: _Quiet = False,
    verbose: _Verbose = False,
) -> None:
    """Run campaigns: simulate every case, write logs and summaries, judge expectations.

    The exit code is the worst of the runs'."""
    if scheduler is not None and executor.value != "dask":
        raise _fail("--scheduler: only with --executor dask")
    if retry_errors and not resume:
        raise _fail("--retry-errors: only with --resume")
    if executor.value == "dask":
        _need_dask()
    if junit is not None:
        _check_output(junit)
    show = _Show(quiet=quiet or as_json, verbose=verbose, report=not no_report)
    with _dask_scheduler(executor.value, scheduler, jobs or default_jobs(), show) as address:
        requests = _requests(files, output, failed_from, set_ or [], only or [], resume, seed)
        if failed_from is not None and not requests[0][2]:
            if not quiet:
                err.print(f"{failed_from}: no failed cases to rerun", markup=False)
            raise typer.Exit(EXIT_OK)
        show = dataclasses.replace(show, dask=(executor.value, address(), logs_via.value))
        mode = logs and logs.value
        runs = [_prepared(f, c, output, mode, force, resume, sel) for f, c, sel in requests]
        for run_ in runs:
            run_.retry_errors = retry_errors
        results = _run_all(runs, jobs or default_jobs(), show)
    code = max((c_ for _, _, c_ in results), default=EXIT_OK)
    if junit is not None:
        _write_junit(junit, [s for _, s, _ in results])
    if as_json:
        doc = [
            {"file": r.file, "run_dir": str(r.dir), "exit_code": c_, "summary": s}
            for r, s, c_ in results
        ]
        typer.echo(json.dumps({"exit_code": code, "runs": doc}, indent=1, allow_nan=False))
    raise typer.Exit(code)


def _run_all(runs: list[Run], jobs: int, show: _Show) -> list[tuple[Run, dict[str, Any], int]]:
    """Each prepared run in turn, (run, summary, exit code) each; an interruption ends all."""
    results = []
    for run_ in runs:
        summary, code = _run_one(run_, jobs, show)
        results.append((run_, summary, code))
        if code == EXIT_INTERRUPTED:
            break
    return results


@contextlib.contextmanager
def _dask_scheduler(
    executor: str, scheduler: str | None, jobs: int, show: _Show
) -> Iterator[Callable[[], str | None]]:
    """A function giving the Dask scheduler's address: --scheduler's, or a local cluster's
    (waited for), started before the campaign files are read so that it starts and its
    workers load the core meanwhile; None locally."""
    if executor != "dask" or scheduler is not None:
        yield lambda: scheduler
        return
    from dockctl.daskexec import local_cluster

    notify = _quiet_notify if show.quiet else _notify

    def address() -> str:
        try:
            return wait()
        except DockctlError as exc:
            raise _fail(str(exc)) from None

    with local_cluster(jobs, notify) as wait:
        yield address


@dataclass(frozen=True)
class _Show:
    quiet: bool
    verbose: bool
    report: bool
    dask: tuple[str, str | None, str] = ("local", None, "auto")  # executor, scheduler, logs via


Request = tuple[str, campaign_mod.Campaign, list[int] | None]  # file, campaign, selection


def _requests(
    files: list[Path] | None,
    output: Path | None,
    failed_from: Path | None,
    sets: list[str],
    only: list[str],
    resume: bool,
    seed: int | None,
) -> list[Request]:
    """Every file loaded and every selection resolved before anything runs: a mistake in the
    last file stops the whole command, with nothing written."""
    files = list(files or [])
    if not files and failed_from is None:
        raise _fail("run: name a campaign FILE (or an earlier run with --failed-from DIR)")
    if not files:
        files = [failed_from / RESOLVED]
    if len(files) > 1 and (output is not None or resume or failed_from or only):
        raise _fail("-o, --resume, --only and --failed-from name one run: give one FILE")
    problems: list[str] = []
    loaded = []
    for f in files:
        try:
            loaded.append(campaign_mod.load(f, sets))
        except ScenarioError as exc:
            problems += [p for p in exc.problems if p not in problems]  # --set lines once
    if problems:
        raise _fail(problems)
    out_ = []
    for f, ld in zip(files, loaded, strict=True):
        c = ld.campaign if seed is None else ld.campaign.model_copy(update={"seed": seed})
        selected = None
        try:
            if seed is not None:
                campaign_mod.check_draws(c, ld.source)  # other draws
            if failed_from is not None:
                selected = select_failed(failed_from, c)
            if only:
                chosen = select_ids(c, only)
                selected = chosen if selected is None else sorted(set(selected) & set(chosen))
        except ScenarioError as exc:
            raise _fail(exc.problems) from None
        except DockctlError as exc:
            raise _fail(str(exc)) from None
        out_.append((str(f), c, selected))
    return out_


def _prepared(
    file: str,
    c: campaign_mod.Campaign,
    output: Path | None,
    logs: str | None,
    force: bool,
    resume: bool,
    selected: list[int] | None,
) -> Run:
    try:
        if resume:
            if output is None:
                raise RunError("--resume: name the run's directory with -o DIR")
            return Run.resume(c, file, output, logs, selected)
        return Run.create(c, file, output, logs, force, selected)
    except DockctlError as exc:
        raise _fail(str(exc)) from None


def _run_one(run_: Run, jobs: int, show: _Show) -> tuple[dict[str, Any], int]:
    """Execute a prepared run with its progress shown and signals counted as stop requests,
    write its summary and print it: (summary, exit code)."""
    n = run_.case_count
    if show.verbose and not show.quiet:
        err.print(
            f"{run_.file}: {n} cases into {run_.dir} (logs: {run_.logs}, {jobs} workers, "
            f"{len(run_.rows)} already finished)",
            markup=False,
        )
    for notice in run_.notices:
        err.print(notice, markup=False)
    progress = None
    if not show.quiet:
        ok = sum(r["success"] for r in run_.rows.values())
        progress = _Progress(n, len(run_.rows), ok, every_s=0.0 if show.verbose else 5.0)
    stops = StopRequests(immediate=jobs <= 1)
    failed: DockctlError | None = None
    previous = {sig: signal.signal(sig, stops) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        on_batch = progress.update if progress else None
        executor, scheduler, via = show.dask
        try:
            run_.execute(
                jobs,
                on_batch,
                _notify,
                lambda: stops.count,
                report=show.report,
                executor=executor,
                scheduler=scheduler,
                logs_via=via,
            )
        except DockctlError as exc:
            failed = exc
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if progress is not None:
            progress.stop()
    if failed is not None:  # the run could not go on (a full disk): keep what finished
        err.print(str(failed), markup=False)
        _finish(run_, report=False)
        raise typer.Exit(EXIT_INPUT)
    summary = _finish(run_, show.report)
    if not show.quiet:
        _print_summary(summary, run_.dir, show.verbose, show.report)
    else:
        for e in summary["expectations"]:
            if not e["ok"]:
                err.print(f"{run_.file}: expectation FAILED: {e['reason']}", markup=False)
    if run_.interrupted:
        err.print(
            f"interrupted: {len(run_.rows)} of {n} cases finished; continue with "
            f"dockctl run {run_.file} -o {run_.dir} --resume",
            markup=False,
        )
        return summary, EXIT_INTERRUPTED
    return summary, _exit_code(summary)


def _finish(run_: Run, report: bool) -> dict[str, Any]:
    """The run's summary written (and its report); a file that cannot be written is named
    with the cause and how to write it again (exit 2)."""
    try:
        return run_.finish(report=report)
    except OSError as exc:
        run_.close()
        raise _fail(
            f"{exc.filename or run_.dir}: cannot write ({exc.strerror}); the finished cases "
            f"are in {run_.dir / 'cases.jsonl'}: free space, then dockctl run {run_.file} "
            f"-o {run_.dir} --resume"
        ) from None


def _write_junit(path: Path, summaries: list[dict[str, Any]]) -> None:
    if summaries:
        _write_output(path, to_junit(summaries))


def _check_output(path: Path, replace: bool = True) -> None:
    try:
        check_output(path, replace)
    except RefusedError as exc:
        raise _fail(str(exc)) from None


def _write_output(path: Path, text: str, replace: bool = True) -> None:
    """A file a command was asked to write: a new path, or an existing regular file when
    replace (never a device, a pipe, a directory or a symbolic link), with the usual mode."""
    _check_output(path, replace)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise _fail(f"{path}: cannot write ({exc.strerror})") from None


def _notify(message: str) -> None:
    err.print(message, markup=False)


def _quiet_notify(message: str) -> None:
    pass


@app.command(cls=_Command)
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
        info = mcaplog.inspect(file)
    except LogError as exc:
        raise _fail(str(exc)) from None
    if as_json:
        doc = {"file": str(file), **info, "attachments": sorted(info["attachments"])}
        typer.echo(json.dumps(doc, indent=1))
    else:
        _print_log(file, info)
    if extract_scenario is not None:
        _extract(file, info, extract_scenario, quiet=as_json, force=force)


@app.command(cls=_Command)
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
    from dockctl.caseplots import plot_log

    out_dir = output if output is not None else file.with_name(f"{file.stem}-figures")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        written = plot_log(file, out_dir, fmt.value)
    except LogError as exc:
        raise _fail(str(exc)) from None
    except OSError as exc:
        raise _fail(f"{out_dir}: cannot write there ({exc.strerror})") from None
    for path in written:
        out.print(str(path), markup=False)


def _print_log(file: Path, info: dict[str, Any]) -> None:
    _table(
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
    data = info["attachments"].get(mcaplog.ATTACHMENT)
    if data is None:
        raise _fail(f"{file}: has no {mcaplog.ATTACHMENT} attachment")
    _write_output(to, data.decode("utf-8"), replace=force)
    if not quiet:
        out.print(f"scenario written to {to}", markup=False)


@app.command(cls=_Command)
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
        summary = state.read_summary(directory)
        tracks_ = state.read_report_tracks(directory, summary["cases"])
    except FileNotFoundError:
        raise _fail(f"{directory}: no summary.json (is it a dockctl run directory?)") from None
    except state.StateError as exc:
        raise _fail(str(exc)) from None
    detail = _detail_cases(directory)
    try:
        if output is not None:
            check_output(output)
        if write:
            write_summary(directory, summary)
            write_report(directory, summary, tracks_, detail)
        if output is not None:
            write_report(directory, summary, tracks_, detail, to=output)
        _print_summary(summary, directory)
    except RefusedError as exc:
        raise _fail(str(exc)) from None
    except OSError as exc:
        raise _fail(f"{exc.filename or directory}: cannot write ({exc.strerror})") from None
    except (KeyError, TypeError, ValueError) as exc:  # an aggregate edited by hand
        what = f"{type(exc).__name__}: {exc}"
        raise _fail(f"{directory / 'summary.json'}: not a dockctl summary ({what})") from None
    if output is not None:
        out.print(f"report: {output}", markup=False)
    raise typer.Exit(_exit_code(summary))


def _detail_cases(directory: Path) -> list[str]:
    """The cases a run's report details, from its resolved campaign (none if unreadable)."""
    try:
        doc = yaml.safe_load(read_bounded(directory / RESOLVED, yamlsrc.MAX_BYTES))
        return [str(c) for c in doc["report"]["detail_cases"]]
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError):
        return []


def main() -> None:
    """Console entry point: user mistakes exit 2 with a message, bugs exit 3."""
    try:
        command = typer.main.get_command(app)
        code = command.main(prog_name="dockctl", standalone_mode=False)
        if code == EXIT_INTERRUPTED:
            _interrupted_exit()
        sys.exit(code or 0)
    except typer.TyperException as exc:  # a usage error: one line, the usage a --help away
        ctx = getattr(exc, "ctx", None)
        message = exc.format_message().replace("Value error, ", "")  # typer's choice check
        if ctx is not None and message == ctx.get_help():  # no arguments: the help
            err.print(message, markup=False)
        else:
            hint = f" (see {ctx.command_path} --help)" if ctx is not None else ""
            err.print(f"{message}{hint}", markup=False)
        sys.exit(EXIT_INPUT)
    except (typer.Abort, KeyboardInterrupt):
        _interrupted_exit()
    except DockctlError as exc:
        err.print(str(exc), markup=False)
        sys.exit(EXIT_INPUT)
    except Exception as exc:  # noqa: BLE001 - the boundary: a bug, reported briefly
        if _caused_by_interrupt(exc):  # a Ctrl-C inside an extension's import
            _interrupted_exit()
        if os.environ.get("DOCKCTL_DEBUG"):
            raise
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (DOCKCTL_DEBUG=1 shows the traceback)",
            markup=False,
        )
        sys.exit(EXIT_INTERNAL)


def _caused_by_interrupt(exc: BaseException | None) -> bool:
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _interrupted_exit() -> None:
    """Exit 130 at once. A KeyboardInterrupt raised inside an extension module's import
    leaves Python 3.11 to end itself by SIGINT at its exit, and the code would be lost."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(EXIT_INTERRUPTED)

"""dockctl run: campaigns run into their directories, their progress shown, their summaries
printed and the worst exit code returned."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Annotated, Any

import typer

from dockctl import api
from dockctl.campaign.vehicle import campaign_vehicles, is_shipped
from dockctl.cli import options as o
from dockctl.cli.console import (
    EXIT_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    Progress,
    check_junit,
    err,
    fail,
    notify,
    print_summary,
    quiet,
    write_output,
)
from dockctl.errors import DockctlError
from dockctl.report.junit import to_junit
from dockctl.report.table import Table
from dockctl.rundir import REPORT, TABLE
from dockctl.runner import Options, Run
from dockctl.runner.batch import Executor, default_jobs
from dockctl.runner.directory import refuse_overwriting
from dockctl.runner.local import Local

WorkerWait = Annotated[
    float | None,
    typer.Option(
        "--worker-wait",
        min=1,
        max=86_400,
        metavar="SECONDS",
        help="With --executor dask: how long a run left without any worker waits for one "
        "before it stops as interrupted (--resume runs the rest).  [default: 120]",
        show_default=False,
    ),
]


@dataclass(frozen=True)
class _Show:
    """What the terminal shows of a run."""

    quiet: bool
    verbose: bool
    report: bool


def run(
    files: o.Files = None,
    output: o.Output = None,
    jobs: o.Jobs = None,
    logs: o.LogsOption = None,
    max_logs: o.MaxLogs = None,
    log_format: o.LogFormatOption = None,
    seed: o.Seed = None,
    set_: o.Sets = None,
    only: o.Only = None,
    failed_from: o.FailedFrom = None,
    force: o.Force = False,
    resume: o.Resume = False,
    retry_errors: o.RetryErrors = False,
    junit: o.Junit = None,
    executor: o.ExecutorOption = "local",
    scheduler: o.Scheduler = None,
    logs_via: o.LogsViaOption = "auto",
    worker_wait: WorkerWait = None,
    no_report: o.NoReport = False,
    as_json: o.JsonOption = False,
    quiet_: o.Quiet = False,
    verbose: o.Verbose = False,
) -> None:
    """Run campaigns: simulate every case, write logs and summaries, judge expectations.

    The exit code is the worst of the runs'."""
    dask = (scheduler, logs_via.value, worker_wait)
    _check_usage(files, output, resume, force, failed_from, only, retry_errors, executor, dask)
    if junit is not None:
        check_junit(junit, files or [], output, failed_from)
    show = _Show(quiet=quiet_ or as_json, verbose=verbose, report=not no_report)
    jobs = jobs or default_jobs()
    with _executor(executor.value, jobs, dask, show) as chosen:
        loaded = api.campaigns(files or [], set=set_, seed=seed, only=only, failed_from=failed_from)
        if junit is not None:
            _refuse_vehicle_files(junit, loaded)
        _nothing_to_rerun(failed_from, loaded, quiet_)
        opts = Options(
            logs=logs and logs.value,
            max_logs=max_logs,
            log_format=log_format and log_format.value,
            force=force,
            retry_errors=retry_errors,
            report=show.report,
            executor=chosen(),
            notify=notify,
        )
        runs = [
            Run.open(c.model, c.file, output, replace(opts, selected=c.selected), resume)
            for c in loaded
        ]
        results = _run_all(runs, jobs, show)
    code = max((c_ for _, _, c_ in results), default=EXIT_OK)
    if junit is not None and results:
        write_output(junit, to_junit([(s, Table(r.dir / TABLE)) for r, s, _ in results]))
    if as_json:
        _print_json(results, code)
    raise typer.Exit(code)


def _nothing_to_rerun(failed_from: Path | None, loaded: list, quiet: bool) -> None:
    """--failed-from a run that has no failed case: said, and a success."""
    if failed_from is not None and not loaded[0].selected:
        if not quiet:
            err.print(f"{failed_from}: no failed cases to rerun", markup=False)
        raise typer.Exit(EXIT_OK)


def _print_json(results: list[tuple[Run, dict[str, Any], int]], code: int) -> None:
    """--json: one document, each run's file, directory, exit code and summary."""
    doc = [
        {"file": r.file, "run_dir": str(r.dir), "exit_code": c_, "summary": s}
        for r, s, c_ in results
    ]
    typer.echo(json.dumps({"exit_code": code, "runs": doc}, indent=1, allow_nan=False))


def _check_usage(files, output, resume, force, failed_from, only, retry_errors, executor, dask):
    """Combinations of options that cannot hold, refused before anything is read."""
    if force and resume:
        raise fail("--force: not with --resume (which continues the run in -o DIR)")
    for given, option in zip((dask[0], dask[2]), ("--scheduler", "--worker-wait"), strict=True):
        if given is not None and executor.value != "dask":
            raise fail(f"{option}: only with --executor dask")
    if retry_errors and not resume:
        raise fail("--retry-errors: only with --resume")
    if not files and failed_from is None:
        raise fail("run: name a campaign FILE (or an earlier run with --failed-from DIR)")
    if files and len(files) > 1 and (output is not None or resume or failed_from or only):
        raise fail("-o, --resume, --only and --failed-from name one run: give one FILE")
    if executor.value == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError:
            from dockctl.runner.dask import MISSING

            raise fail(MISSING) from None


def _refuse_vehicle_files(junit: Path, loaded: list[api.Campaign]) -> None:
    """--junit's file is not a vehicle file a campaign reads either (once they are loaded)."""
    read = [Path(v) for c in loaded for v in campaign_vehicles(c.model) if not is_shipped(v)]
    try:
        refuse_overwriting(junit, read, [])
    except DockctlError as exc:
        raise fail(str(exc)) from None


@contextlib.contextmanager
def _executor(
    kind: str, jobs: int, dask: tuple[str | None, str, float | None], show: _Show
) -> Iterator[Callable[[], Executor]]:
    """A function giving the executor: local, or Dask (dask: --scheduler, --logs-via and
    --worker-wait) at the scheduler's address or on a local cluster started now, so that it
    starts while the campaign files are read."""
    if kind != "dask":
        yield lambda: Local(jobs)
        return
    from dockctl.runner.dask import WORKER_WAIT_S, Dask, scheduler_address

    scheduler, logs_via, worker_wait = dask
    with scheduler_address(scheduler, jobs, quiet if show.quiet else notify) as address:
        yield lambda: Dask(jobs, address(), logs_via, worker_wait or WORKER_WAIT_S)


def _run_all(runs: list[Run], jobs: int, show: _Show) -> list[tuple[Run, dict[str, Any], int]]:
    """Each prepared run in turn, (run, summary, exit code) each; an interruption ends all."""
    results = []
    for run_ in runs:
        summary, code = _run_one(run_, jobs, show)
        results.append((run_, summary, code))
        if code == EXIT_INTERRUPTED:
            break
    return results


def _run_one(run_: Run, jobs: int, show: _Show) -> tuple[dict[str, Any], int]:
    """Execute a prepared run with its progress shown (api.execute), and print its summary:
    (summary, exit code)."""
    n = run_.case_count
    if show.verbose and not show.quiet:
        err.print(
            f"{run_.file}: {n} cases into {run_.dir} (logs: {run_.logs}, {jobs} workers, "
            f"{run_.finished} already finished)",
            markup=False,
        )
    for notice in run_.notices:
        err.print(notice, markup=False)
    progress = None
    if not show.quiet:
        done, ok = run_.finished, run_.ledger.succeeded
        progress = Progress(n, done, ok, 0.0 if show.verbose else 5.0, run_.stopping is not None)
    try:
        result = api.execute(run_, progress.update if progress else None, notify)
    except api.RunStoppedError as exc:  # the run could not go on (a full disk): kept what finished
        err.print(str(exc), markup=False)
        raise typer.Exit(EXIT_INPUT) from None
    except DockctlError as exc:
        raise fail(str(exc)) from None
    finally:
        if progress is not None:
            progress.stop()
    summary = result.summary
    if not show.quiet:
        print_summary(summary, run_.dir, show.verbose, show.report and not run_.report_skipped)
    else:
        for e in summary["expectations"]:
            if not e["ok"]:
                err.print(f"{run_.file}: expectation FAILED: {e['reason']}", markup=False)
    if run_.report_skipped:
        err.print(
            f"{run_.dir / REPORT}: not written (interrupted); the summary is complete: "
            f"dockctl report {run_.dir} --write draws it",
            markup=False,
        )
    if run_.interrupted:
        err.print(
            f"interrupted: {run_.finished} of {n} cases finished; continue with "
            f"dockctl run {run_.file} -o {run_.dir} --resume",
            markup=False,
        )
    return summary, result.exit_code

"""A campaign run into its directory (dockctl.run), its signals counted as requests to stop."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, Literal

from dockctl.api.campaigns import Campaign, load
from dockctl.api.results import RunResult
from dockctl.errors import DockctlError
from dockctl.runner import Options
from dockctl.runner import Run as _Run
from dockctl.runner.batch import Executor, default_jobs
from dockctl.runner.local import FinishingStops, Local, StopRequests

Logs = Literal["all", "failures", "none"]


class NothingToRunError(DockctlError):
    """A rerun of an earlier run's failed cases (failed_from) when that run has none."""


def run(
    campaign: str | Path | Campaign,
    *,
    output: str | Path | None = None,
    seed: int | None = None,
    jobs: int | None = None,
    logs: Logs | None = None,
    max_logs: int | None = None,
    set: Sequence[str] | None = None,  # noqa: A002 - the command's --set
    only: Sequence[str] | None = None,
    failed_from: str | Path | None = None,
    force: bool = False,
    resume: bool = False,
    retry_errors: bool = False,
    report: bool = True,
    executor: Literal["local", "dask"] | Executor = "local",
    scheduler: str | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    notify: Callable[[str], None] | None = None,
) -> RunResult:
    """Run a campaign into its directory, as ``dockctl run`` does, and read the result.

    Parameters
    ----------
    campaign : str, Path or Campaign
        A campaign file, ``example:NAME``, or what `load` returned.
    output : str or Path, optional
        The run's directory; default ``runs/<name>-<timestamp>`` (made unique).
    seed, set, only, failed_from
        As for `load` (a Campaign given is loaded again from its file with them).
    jobs : int, optional
        Worker processes; default all cores. 1 runs in this process.
    logs : {"all", "failures", "none"}, optional
        MCAP logs of every case, of the failed ones, or none; default all up to 100 cases.
    max_logs : int, optional
        With ``logs="failures"``: logs of the first this many failed cases (default 100).
    force : bool
        Write into a non-empty ``output`` (an earlier run's files there are removed first).
    resume : bool
        Continue the interrupted run in ``output``.
    retry_errors : bool
        With resume: run the cases recorded as ``error`` again.
    report : bool
        Draw ``report.html`` beside the summary.
    executor : {"local", "dask"}
        Local worker processes, or a Dask cluster (the ``dask`` extra): at ``scheduler``'s
        address, or a local cluster of ``jobs`` workers started for the run.
    scheduler : str, optional
        A Dask scheduler's address (``tcp://host:8786``).
    on_progress : callable, optional
        Called after each finished batch with its case count and how many of them succeeded.
    notify : callable, optional
        Hears what the user should know while the run goes (a worker that died and its batch
        run again, a log that could not be written).

    Returns
    -------
    RunResult
        The run's directory read back. A run stopped by Ctrl-C or SIGTERM returns too, with
        ``interrupted`` set and every finished case kept: ``resume=True`` continues it.

    Raises
    ------
    ScenarioError
        The campaign's problems, located; nothing is written.
    NothingToRunError
        failed_from's run has no failed case.
    DockctlError
        A directory or file that cannot be used, or a run that could not go on (a full
        disk: its finished cases are kept and its summary written).
    """
    if isinstance(campaign, Campaign) and any(
        v is not None for v in (seed, set, only, failed_from)
    ):
        r = campaign._request
        campaign = load(
            r.get("path", campaign.file),
            set=[*r.get("set", []), *(set or [])],
            seed=seed if seed is not None else r.get("seed"),
            only=only if only is not None else r.get("only"),
            failed_from=failed_from if failed_from is not None else r.get("failed_from"),
        )
    elif not isinstance(campaign, Campaign):
        campaign = load(campaign, set=set, seed=seed, only=only, failed_from=failed_from)
    if campaign.selected == [] and campaign._request.get("failed_from") is not None:
        raise NothingToRunError(f"{campaign._request['failed_from']}: no failed cases to rerun")
    jobs = jobs or default_jobs()
    with _executor(executor, scheduler, jobs, notify or _silent) as chosen:
        opts = Options(
            logs=logs,
            max_logs=max_logs,
            selected=campaign.selected,
            force=force,
            retry_errors=retry_errors,
            report=report,
            executor=chosen,
            notify=notify or _silent,
        )
        out = None if output is None else Path(output)
        opened = _Run.open(campaign.model, campaign.file, out, opts, resume)
        return execute(opened, jobs, on_progress, notify or _silent)


def execute(
    opened: _Run,
    jobs: int,
    on_progress: Callable[[int, int], None] | None = None,
    notify: Callable[[str], None] = lambda message: None,
) -> RunResult:
    """A prepared run (runner.Run.open) executed and finished: its summary and report written,
    SIGINT and SIGTERM counted as requests to stop while it goes (in the main thread)."""
    try:
        with _signals(StopRequests(immediate=jobs <= 1)) as stops:
            opened.execute(on_progress, lambda: stops.count)
    except DockctlError as exc:  # the run could not go on (a full disk): keep what finished
        _finished(opened, False, notify)
        raise RunStoppedError(str(exc), _result(opened)) from None
    _finished(opened, None, notify)
    return _result(opened)


class RunStoppedError(DockctlError):
    """A run that could not go on (a full disk, say): what finished is kept, its summary
    written, and ``result`` reads it."""

    def __init__(self, message: str, result: RunResult):
        super().__init__(message)
        self.result = result


def _finished(opened: _Run, report: bool | None, notify: Callable[[str], None]) -> None:
    """The run's summary written (and its report, unless report is False); a file that cannot
    be written is a DockctlError naming it, how the finished cases are kept and resumed."""
    try:
        with _signals(FinishingStops(notify)):
            opened.finish(report=report)
    except OSError as exc:
        opened.close()
        raise DockctlError(
            f"{exc.filename or opened.dir}: cannot write ({exc.strerror}); the finished cases "
            f"are in {Path(opened.dir) / 'journal'}: free space, then dockctl run "
            f"{opened.file} -o {opened.dir} --resume"
        ) from None


def _result(opened: _Run) -> RunResult:
    return RunResult(
        Path(opened.dir),
        file=str(opened.file),
        interrupted=opened.interrupted,
        report_skipped=opened.report_skipped,
    )


@contextlib.contextmanager
def _signals(handler: Callable[[int, Any], None]) -> Iterator[Any]:
    """handler for SIGINT and SIGTERM meanwhile, where this thread may set one (the main)."""
    if threading.current_thread() is not threading.main_thread():
        yield handler
        return
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield handler
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def _executor(
    kind: str | Executor, scheduler: str | None, jobs: int, notify: Callable[[str], None]
) -> Iterator[Executor]:
    if not isinstance(kind, str):
        yield kind
        return
    if kind == "local":
        if scheduler is not None:
            raise DockctlError("scheduler: only with executor 'dask'")
        yield Local(jobs)
        return
    if kind != "dask":
        raise DockctlError(f"executor: {kind!r} is neither 'local' nor 'dask'")
    from dockctl.runner.cluster import MISSING

    try:
        from dockctl.runner.dask import Dask, scheduler_address
    except ImportError:
        raise DockctlError(MISSING) from None
    with scheduler_address(scheduler, jobs, notify) as address:
        yield Dask(jobs, address(), "auto")


def _silent(message: str) -> None:
    pass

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
    log_format: Literal["foxglove", "ros2"] | None = None,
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
        A campaign file, ``example:NAME``, or what `load` returned (loaded again where any of
        seed, set, only and failed_from, which are `load`'s, is given).
    output, jobs, logs, max_logs, log_format
        ``dockctl run``'s ``-o``, ``-j`` (1: in this process), ``--logs``, ``--max-logs`` and
        ``--log-format`` (``"ros2"``: logs that ROS 2's tools read as bags).
    force, resume, retry_errors, report, executor, scheduler
        ``--force``, ``--resume``, ``--retry-errors``, the report, ``--executor`` (``"dask"``
        needs the ``dask`` extra) and ``--scheduler``: the command reference says each.
    on_progress : callable, optional
        Called after each batch with its case count and how many of them succeeded.
    notify : callable, optional
        Hears what the user should know meanwhile (a worker that died, a log not written).

    Returns
    -------
    RunResult
        The run read back. One stopped by Ctrl-C or SIGTERM returns too, ``interrupted`` set
        and its finished cases kept: ``resume=True`` continues it.

    Raises
    ------
    ScenarioError, NothingToRunError, DockctlError
        The campaign's located problems (nothing written); failed_from's run has no failed
        case; a directory that cannot be used, or a run that could not go on.
    """
    campaign = _requested(campaign, seed, set, only, failed_from)
    jobs, say = jobs or default_jobs(), notify or _silent
    with _executor(executor, scheduler, jobs, say) as chosen:
        opts = Options(logs, max_logs, campaign.selected, force, retry_errors, report,
                       log_format, chosen, say)  # fmt: skip
        out = None if output is None else Path(output)
        opened = _Run.open(campaign.model, campaign.file, out, opts, resume)
        return execute(opened, on_progress, say)


def _requested(
    campaign: str | Path | Campaign,
    seed: int | None,
    sets: Sequence[str] | None,
    only: Sequence[str] | None,
    failed_from: str | Path | None,
) -> Campaign:
    """The campaign to run: a file loaded, or a loaded one loaded again with the options it
    is given on top of those it was loaded with; one with nothing selected to rerun refused."""
    if isinstance(campaign, Campaign) and any(
        v is not None for v in (seed, sets, only, failed_from)
    ):
        r = campaign._request
        campaign = load(
            r.get("path", campaign.file),
            set=[*r.get("set", []), *(sets or [])],
            seed=seed if seed is not None else r.get("seed"),
            only=only if only is not None else r.get("only"),
            failed_from=failed_from if failed_from is not None else r.get("failed_from"),
        )
    elif not isinstance(campaign, Campaign):
        campaign = load(campaign, set=sets, seed=seed, only=only, failed_from=failed_from)
    if campaign.selected == [] and campaign._request.get("failed_from") is not None:
        raise NothingToRunError(f"{campaign._request['failed_from']}: no failed cases to rerun")
    return campaign


def execute(
    opened: _Run,
    on_progress: Callable[[int, int], None] | None = None,
    notify: Callable[[str], None] = lambda message: None,
) -> RunResult:
    """A prepared run (runner.Run.open) executed and finished: its summary and report written,
    SIGINT and SIGTERM counted as requests to stop while it goes (in the main thread)."""
    try:
        with _signals(
            StopRequests(immediate=opened.options.executor.in_process(opened.campaign))
        ) as stops:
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

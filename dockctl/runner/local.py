"""The local executor: batches on worker processes of this machine.

A process that dies (killed, out of memory), or that has not finished its batch by the
batch's deadline (stopped, hung), loses only its batch, which is retried once in a fresh
process and then recorded as `error`. Workers die with the parent process.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import struct
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

from dockctl import child
from dockctl.campaign import Campaign, Cases, field_range
from dockctl.campaign.cases import values_flown
from dockctl.runner import batch, worker
from dockctl.runner.batch import Batch, Calls, Done, Plan, Worker
from dockctl.sim.timing import step_count

GRACE_S = 3.0  # on interruption, running batches get this long to finish
POLL_S = 0.2  # how often the scheduler looks for finished batches and stop requests
# A batch not finished within DEADLINE_S plus S_PER_STEP for each step of its cases (the
# longest time limit over the shortest dt) is taken from its worker (stopped, hung), which is
# killed, and runs again: ten times a recorded and logged step's cost, with room for a start;
# a plugin's law adds LAW_SLACK times its measured time a call (a slow controller is not a hung
# one, and what a case gives must not depend on -j).
DEADLINE_S = 120.0
S_PER_STEP = 5e-4
LAW_SLACK = 4.0
FRAME_S = 0.05  # a rendered camera's frame, drawn and read: ten times its measured cost


def batch_deadline(plan: Plan) -> Callable[[int], float]:
    """The deadline [s] of a batch of n cases of plan's campaign, for whichever executor."""
    from dockctl.runner.conformance import law_time
    from dockctl.runner.select import plugins_flown

    c = plan.campaign
    case_steps = step_count(field_range(c, "time_limit_s")[1], field_range(c, "dt")[0])
    per_step = S_PER_STEP + LAW_SLACK * max(map(law_time, plugins_flown(c)), default=0.0)
    per_case = per_step * case_steps + FRAME_S * rendered_frames(c)
    return lambda n: DEADLINE_S + per_case * n


def rendered_frames(c: Campaign) -> float:
    """The most frames a case of c's may draw with the rendered camera (0 if none renders):
    one a frame period of its longest time limit, a frame a step where the rate is none."""
    if "rendered" not in values_flown(c, "camera.model"):
        return 0.0
    rates = values_flown(c, "camera.frame_rate_hz")
    fastest = 1.0 / field_range(c, "dt")[0] if None in rates else max(rates)
    return field_range(c, "time_limit_s")[1] * fastest


class _Worker:
    """A worker process and the batch it is running (None while idle): batches go to it on
    conn, results come back on results, read without blocking."""

    def __init__(self, ctx: Any, plan: Plan, cases: Cases | None):
        if not self._adopted(plan):
            self.needs_cases = cases is None  # forked before the campaign was expanded
            self.conn, child = ctx.Pipe()
            self.results, child_out = ctx.Pipe(duplex=False)
            args = (plan, child, child_out, os.getpid(), cases)
            self.proc = ctx.Process(target=worker.serve_in_child, args=args, daemon=True)
            self.proc.start()
            child.close()
            child_out.close()
        os.set_blocking(self.results.fileno(), False)
        self.received = bytearray()
        self.batch: Batch | None = None
        self.attempt = 0
        self.limit_s, self.due = 0.0, 0.0  # the running batch's deadline (see run)

    def _adopted(self, plan: Plan) -> bool:
        """Whether this is the worker forked as the command started (worker.start), told
        its plan now; False when there is none, or it has ended (its imports failed)."""
        forked = worker.take()
        if forked is None:
            return False
        self.proc, self.conn, self.results = forked
        try:
            self.conn.send(plan)
        except OSError:
            self.close(kill=True)
            return False
        self.needs_cases = True
        return True

    def run(self, batch: Batch, attempt: int, limit_s: float) -> None:
        self.batch, self.attempt = batch, attempt
        self.limit_s, self.due = limit_s, time.monotonic() + limit_s
        self.conn.send(batch)

    def receive(self) -> Any:
        """The worker's message if it has arrived whole, else None (EOFError: it is gone)."""
        try:
            chunk = os.read(self.results.fileno(), 1 << 20)
        except BlockingIOError:
            return None
        if not chunk:
            raise EOFError
        self.received += chunk
        if len(self.received) < 8:
            return None
        (n,) = struct.unpack("<Q", self.received[:8])
        if len(self.received) < 8 + n:
            return None
        message = pickle.loads(self.received[8 : 8 + n])
        del self.received[: 8 + n]
        return message

    def close(self, kill: bool = False) -> None:
        if not kill:
            with contextlib.suppress(OSError):  # it may have died already
                self.conn.send(None)
            self.proc.join(timeout=GRACE_S)  # a stopped worker does not end by itself
        self.proc.kill()
        self.proc.join()
        self.conn.close()
        self.results.close()


class Interrupted(KeyboardInterrupt):  # noqa: N818 - an interruption, not an error
    """The run was asked to stop (SIGINT or SIGTERM)."""


class StopRequests:
    """SIGINT/SIGTERM handler that counts requests to stop.

    With worker processes the first request only sets the count, which the scheduler reads:
    an exception raised at an arbitrary point can land in multiprocessing's clean-up code,
    which swallows it. In-process runs (immediate) and a second request raise at once.
    """

    def __init__(self, immediate: bool):
        self.count, self.immediate = 0, immediate

    def __call__(self, signum: int = 0, frame: object = None) -> None:
        self.count += 1
        if self.immediate or self.count > 1:
            raise Interrupted()


class FinishingStops:
    """SIGINT/SIGTERM handler while a run's summary and report are written: the first request
    is said and lets them finish; a second raises KeyboardInterrupt, which skips the report
    (run.Run.finish), never the summary."""

    def __init__(self, notify: Callable[[str], None]):
        self.count, self.notify = 0, notify

    def __call__(self, signum: int = 0, frame: object = None) -> None:
        self.count += 1
        if self.count > 1:
            raise KeyboardInterrupt
        self.notify("writing the summary and report (Ctrl-C again skips the report)")


def in_process(campaign: Campaign, jobs: int) -> bool:
    """Whether a run's batches run in this process: one job, and only built-in controllers.
    A plugin's cases run in a worker even at -j 1, where a hook that loops meets the batch
    deadline and one that crashes loses its worker, not dockctl."""
    from dockctl.runner.select import plugins_flown

    return jobs <= 1 and not plugins_flown(campaign)


def execute(plan: Plan, batches: Iterable[Batch], jobs: int, calls: Calls) -> None:
    """Run batches on up to jobs processes (in this process where in_process), each finished
    one to calls.on_batch.

    calls.notify hears of worker processes that died and batches that are run again.
    calls.stops tells how often the run has been asked to stop (signal handlers count; see
    StopRequests): after the first request the batches that finish within GRACE_S are
    handed on and Interrupted is raised; a second request ends the grace at once.
    calls.meanwhile is called once while the workers simulate their first batches.
    """
    on_batch, stops = calls.on_batch, calls.stops
    batches = list(batches)
    if in_process(plan.campaign, jobs):
        worker.discard()
        here = Worker.of(plan)
        for b in batches:
            if calls.enough():
                return
            on_batch(batch.run_batch(here, b))
        return
    # the workers load the compiled core while this process expands the campaign
    pool = _Pool(plan, max(jobs, 1), batches, on_batch, calls.notify)
    try:
        pool.share(Cases(plan.campaign))
        pool.assign()
        calls.meanwhile()
        while pool.busy() and not stops():
            if calls.enough():
                pool.pending.clear()
            pool.assign()
            pool.collect(timeout=POLL_S)
        if not stops():
            return
        raise Interrupted()
    except KeyboardInterrupt:
        pool.pending.clear()
        deadline = time.monotonic() + GRACE_S
        try:
            while pool.busy() and time.monotonic() < deadline and stops() < 2:
                pool.collect(timeout=min(POLL_S, max(0.0, deadline - time.monotonic())))
        finally:
            pool.close(kill=True)
            if plan.log_dir is not None:
                remove_partial_logs(plan.log_dir)
        raise
    except BaseException:  # on_batch could not record (a full disk): stop the workers now
        pool.close(kill=True)
        raise
    finally:
        pool.close()


@dataclass(frozen=True)
class Local:
    """The local executor (runner.batch.Executor): jobs worker processes, or this process."""

    jobs: int

    def plan_for(self, plan: Plan, run_dir: Path, run_hash: str) -> Plan:
        return plan

    def in_process(self, campaign: Campaign) -> bool:
        return in_process(campaign, self.jobs)

    def execute(self, plan: Plan, batches: Iterable[Batch], calls: Calls) -> None:
        execute(plan, batches, self.jobs, calls)


class _Pool:
    """Up to jobs worker processes and the batches still to run, each with its attempt."""

    def __init__(self, plan: Plan, jobs: int, batches, on_batch, notify):
        self.plan, self.jobs, self.on_batch, self.notify = plan, jobs, on_batch, notify
        self.ctx = child.context()
        self.cases: Cases | None = None  # until share
        self.pending = deque((b, 0) for b in batches)
        n = min(jobs, len(self.pending))
        self.workers = [_Worker(self.ctx, plan, None) for _ in range(n)]
        self.deadline_s = batch_deadline(plan)

    def share(self, cases: Cases) -> None:
        """Send the expanded campaign to the workers forked before it existed; those forked
        later are given it as they start."""
        self.cases = cases
        for w in self.workers:
            if w.needs_cases:
                w.conn.send(cases)

    def busy(self) -> bool:
        return bool(self.pending) or any(w.batch is not None for w in self.workers)

    def assign(self) -> None:
        """Hand pending batches to idle workers, starting workers up to jobs."""
        for w in self.workers:
            if self.pending and w.batch is None:
                self._start(w)
        while self.pending and len(self.workers) < self.jobs:
            self.workers.append(_Worker(self.ctx, self.plan, self.cases))
            self._start(self.workers[-1])

    def _start(self, w: _Worker) -> None:
        batch, attempt = self.pending.popleft()
        w.run(batch, attempt, self.deadline_s(len(batch)))

    def collect(self, timeout: float | None) -> None:
        """Hand on the batches that finished; a worker that failed is replaced."""
        busy = {w.results: w for w in self.workers if w.batch is not None}
        for conn in wait(list(busy), timeout=timeout):
            w = busy[conn]
            try:
                message = w.receive()
            except (EOFError, OSError):
                message = ("died", None)
            if message is None:
                continue  # part of it: the rest comes later (or the deadline does)
            status, payload = message
            batch, attempt = w.batch, w.attempt
            w.batch = None
            if status == "ok":
                self.on_batch(payload)
                continue
            self.workers.remove(w)
            w.close(kill=True)
            if payload is None:
                payload = f"worker process died (exit code {w.proc.exitcode})"
            self.retry(batch, attempt, payload)
        now = time.monotonic()
        for w in [w for w in self.workers if w.batch is not None and now > w.due]:
            self.workers.remove(w)
            w.close(kill=True)
            why = f"no result within the batch's deadline of {w.limit_s:.0f} s (a stopped worker?)"
            self.retry(w.batch, w.attempt, why)

    def retry(self, batch: Batch, attempt: int, why: str) -> None:
        """A failed batch runs once more in a fresh process, then its cases are errors."""
        cases = self.cases
        span = f"cases {cases.id(batch[0])} to {cases.id(batch[-1])}"
        if attempt == 0:
            self.notify(f"{span}: {why}; running them again in a fresh process")
            self.pending.appendleft((batch, 1))
        else:
            self.notify(f"{span}: {why} again; recorded as error")
            self.on_batch(Done.errors(self.plan, cases, batch, f"{why}; its batch failed twice"))

    def close(self, kill: bool = False) -> None:
        for w in self.workers:
            w.close(kill)
        self.workers.clear()


def remove_partial_logs(log_dir: Path) -> None:
    """Temporary files of logs whose writing was cut off (no complete log is touched)."""
    for tmp in log_dir.glob(".*.mcap.*.tmp"):
        tmp.unlink(missing_ok=True)

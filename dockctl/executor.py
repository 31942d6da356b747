"""Run a campaign's cases in batches, each batch in a process of its own.

A case's result depends only on its scenario and seed (the core simulates each case on its
own), so neither the batches nor the number of workers change a number; the partition only
spreads the work, and depends on the campaign alone so that a resumed run redoes the same
batches. A process that dies (killed, out of memory), or that has not finished its batch by
the batch's deadline (stopped, hung), loses only its batch, which is retried once in a fresh
process and then recorded as `error`; a case that raises is recorded as `error` and its batch
goes on. Workers die with the parent process.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import pickle
import signal
import struct
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from dockctl import mcaplog
from dockctl.campaign import Campaign, Case, Cases, field_range
from dockctl.errors import LogError
from dockctl.metrics import CaseRow, case_row, error_row
from dockctl.sim.pack import pack, step_count

BATCH = 20  # cases a batch: small enough to keep the workers evenly busy to the end
LOG_MODES = ("all", "failures", "none")
GRACE_S = 3.0  # on interruption, running batches get this long to finish
POLL_S = 0.2  # how often the scheduler looks for finished batches and stop requests
TRACK_RATE_HZ = 2.0  # points per second of a logged case's plan-view track
# A batch not finished within DEADLINE_S plus S_PER_STEP for each step of its cases (the
# longest time limit over the shortest dt) is taken from its worker (stopped, hung), which is
# killed, and runs again: ten times a recorded and logged step's cost, with room for a start.
DEADLINE_S = 120.0
S_PER_STEP = 5e-4


class Finished(NamedTuple):
    """A case done: its index, its summary row and, if it was logged, its plan-view track
    (x, y, psi at TRACK_RATE_HZ, its current and platform) for the report and, when the
    caller writes the logs (Plan.logs_via), the log's bytes."""

    index: int
    row: CaseRow
    track: dict[str, Any] | None = None
    log: bytes | None = None


TOKEN_FILE = ".dockctl-run"  # in the log directory: proves a worker sees the run's directory


Rows = list[Finished]


@dataclass(frozen=True)
class Plan:
    """What to run: the cases, where logs go and which ones to keep."""

    campaign: Campaign
    logs: str  # all | failures | none
    log_dir: Path | None
    # where the logs are written: in log_dir by the process that simulates ("worker"), or
    # returned as bytes with the rows for the caller to write ("scheduler": Dask workers that
    # do not see the run directory); "auto" is "worker" when log_dir holds the run's token
    logs_via: str = "worker"
    token: str = ""  # the content of log_dir/TOKEN_FILE, for logs_via auto

    def batch_size(self, n: int) -> int:
        """Cases per batch for a campaign of n cases (never a function of the worker count):
        at most BATCH, and at least two batches so that two workers share a small campaign."""
        if self.campaign.batch_size:
            return self.campaign.batch_size
        return max(1, min(BATCH, -(-n // 2)))

    def batches(self, n: int) -> list[list[int]]:
        """Index lists of every batch of a campaign of n cases."""
        b = self.batch_size(n)
        return [list(range(s, min(s + b, n))) for s in range(0, n, b)]


def default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


_WORKER: dict[str, Any] = {}


def _init_worker(plan: Plan) -> None:
    if _WORKER.get("plan") is not plan:
        _WORKER["plan"] = plan
        _WORKER["cases"] = Cases(plan.campaign)


def _writes_logs_here(plan: Plan) -> bool:
    """Whether this process writes the logs itself (else it returns their bytes)."""
    if plan.logs_via != "auto":
        return plan.logs_via == "worker"
    try:
        return (plan.log_dir / TOKEN_FILE).read_text() == plan.token
    except (OSError, TypeError):
        return False


def run_batch(indices: list[int]) -> Rows:
    """Simulate one batch and return (index, summary row) per case.

    If the batch raises, its cases are simulated one at a time, so that only the case that
    raises is recorded as an error.
    """
    plan: Plan = _WORKER["plan"]
    cases: Cases = _WORKER["cases"]
    specs = [cases[i] for i in indices]
    try:
        return _simulate_and_log(plan, cases, specs)
    except Exception:  # noqa: BLE001 - isolate the failing case below
        if len(specs) == 1:
            return [Finished(specs[0].index, _error(specs[0], _raised()))]
    out: Rows = []
    for c in specs:
        try:
            out += _simulate_and_log(plan, cases, [c])
        except Exception:  # noqa: BLE001
            out.append(Finished(c.index, _error(c, _raised())))
    return out


def _raised() -> str:
    """Why the case being handled failed: the last line of its traceback."""
    return "the case raised " + traceback.format_exc(limit=1).strip().splitlines()[-1]


def _error(c: Case, why: str) -> CaseRow:
    return error_row(c.id, c.overrides, c.seed, why)


def _simulate_and_log(plan: Plan, cases: Cases, specs) -> Rows:
    """Each case, then its log while its trajectory is in memory. With --logs failures a case
    runs without recording first and, if it failed, once more recorded: the same bits."""
    from dockctl.sim.mission import simulate_case  # the compiled core, only where it runs

    scenarios = [cases.scenario(c) for c in specs]
    consts = pack(scenarios)
    here = plan.logs == "none" or _writes_logs_here(plan)
    out = []
    for c, s, k in zip(specs, scenarios, consts, strict=True):
        r = simulate_case(k, c.seed, record=plan.logs == "all")
        params = cases.params(c, s)
        logged = plan.logs == "all" or (plan.logs == "failures" and not r.success)
        if logged and r.trajectory is None:
            r = simulate_case(k, c.seed, record=True)
        row = case_row(c.id, params, c.seed, r, f"logs/{c.id}.mcap" if logged else None)
        track = data = None
        if logged:
            case = mcaplog.LoggedCase(c.id, c.seed, plan.campaign.name, params, s)
            track, data = plan_track(r, s), None
            try:
                with mcaplog.CaseLog(plan.log_dir / f"{c.id}.mcap" if here else None, case) as log:
                    log.write(r, row)
                data = None if here else log.data
            except LogError as exc:  # a full disk: the case's result stands without its log
                unwritten(row, str(exc))
        out.append(Finished(c.index, row, track, data))
    return out


def unwritten(row: CaseRow, why: str) -> None:
    """A case whose log could not be written: its row keeps the result and says why the log
    is missing (a resumed run simulates the case again to write it)."""
    row["log_error"], row["log"] = why, None


def plan_track(r: Any, s: Any) -> dict[str, Any]:
    """The x-y path and heading of a recorded case, thinned to TRACK_RATE_HZ (mm, mrad)."""
    tr = r.trajectory
    t = tr["t"]
    every = max(1, round(1.0 / (TRACK_RATE_HZ * (t[1] - t[0])))) if len(t) > 1 else 1
    keep = sorted({*range(0, len(t), every), len(t) - 1})
    finite = np.isfinite(tr["x"]) & np.isfinite(tr["y"]) & np.isfinite(tr["psi"])
    keep = [k for k in keep if finite[k]]  # a diverged case's last steps may not be
    return {
        "t": [round(float(t[k]), 3) for k in keep],
        "x": [round(float(tr["x"][k]), 3) for k in keep],
        "y": [round(float(tr["y"][k]), 3) for k in keep],
        "psi": [round(float(tr["psi"][k]), 3) for k in keep],
        "current": [round(float(v), 4) for v in r.current_n],
        "platform": [s.platform.x, s.platform.y],
    }


_PR_SET_PDEATHSIG = 1  # prctl's option, from <linux/prctl.h>


def die_with_parent(parent: int | None = None) -> None:
    """Have the kernel kill this process when its parent dies (Linux's PR_SET_PDEATHSIG): a
    worker of a killed dockctl must not go on writing into a run directory that a resumed
    run now owns. parent: the parent's pid, if known, to catch a parent that died first."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if parent is not None and os.getppid() != parent:
        os._exit(1)


def _serve(plan: Plan, conn, out, parent: int) -> None:
    """A worker process: simulate each batch it is sent on conn until it is sent None, each
    result written to out (see _send). A batch that escapes run_batch's own error handling
    (MemoryError, ...) ends the process."""
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when a run stops
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        from dockctl.sim.mission import warm

        warm()  # the compiled core, while the parent expands the campaign
        if _WORKER.get("plan") is not plan:  # forked before the campaign was expanded
            _WORKER.update(plan=plan, cases=conn.recv())
        while (indices := conn.recv()) is not None:
            _send(out, ("ok", run_batch(indices)))
    except EOFError:
        pass
    except BaseException as exc:  # noqa: BLE001 - report, the parent decides
        _send(out, ("failed", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()
        out.close()


def _send(out: Any, message: Any) -> None:
    """A message to the parent, framed by its length. The parent reads it without blocking
    (_Worker.receive): a worker stopped halfway through writing cannot hang the run."""
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(struct.pack("<Q", len(data)) + data)
    while view:
        view = view[os.write(out.fileno(), view) :]


class _Worker:
    """A worker process and the batch it is running (None while idle): batches go to it on
    conn, results come back on results, read without blocking."""

    def __init__(self, ctx: Any, plan: Plan):
        self.needs_cases = _WORKER.get("plan") is not plan  # as _serve sees it
        self.conn, child = ctx.Pipe()
        self.results, child_out = ctx.Pipe(duplex=False)
        args = (plan, child, child_out, os.getpid())
        self.proc = ctx.Process(target=_serve, args=args, daemon=True)
        self.proc.start()
        child.close()
        child_out.close()
        os.set_blocking(self.results.fileno(), False)
        self.received = bytearray()
        self.batch: list[int] | None = None
        self.attempt = 0
        self.limit_s, self.due = 0.0, 0.0  # the running batch's deadline (see run)

    def run(self, batch: list[int], attempt: int, limit_s: float) -> None:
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


def execute(
    plan: Plan,
    batches: Iterable[list[int]],
    jobs: int,
    on_batch: Callable[[Rows], None],
    notify: Callable[[str], None] = lambda message: None,
    stops: Callable[[], int] = lambda: 0,
    meanwhile: Callable[[], None] = lambda: None,
) -> None:
    """Run batches on up to jobs processes (in this process for jobs = 1); on_batch gets each.

    notify hears of worker processes that died and batches that are run again. stops tells
    how often the run has been asked to stop (signal handlers count; see StopRequests): after
    the first request the batches that finish within GRACE_S are handed to on_batch and
    Interrupted is raised; a second request ends the grace at once. meanwhile is called
    once while the workers simulate their first batches (this process is idle then).
    """
    batches = list(batches)
    if jobs <= 1:
        _init_worker(plan)
        for b in batches:
            on_batch(run_batch(b))
        return
    # the workers load the compiled core while this process expands the campaign
    pool = _Pool(plan, jobs, batches, on_batch, notify)
    try:
        _init_worker(plan)
        pool.share(_WORKER["cases"])
        pool.assign()
        meanwhile()
        while pool.busy() and not stops():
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


class _Pool:
    """Up to jobs worker processes and the batches still to run, each with its attempt."""

    def __init__(self, plan: Plan, jobs: int, batches, on_batch, notify):
        self.plan, self.jobs, self.on_batch, self.notify = plan, jobs, on_batch, notify
        self.ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
        self.pending = deque((b, 0) for b in batches)
        self.workers = [_Worker(self.ctx, plan) for _ in range(min(jobs, len(self.pending)))]
        c = plan.campaign
        self.case_steps = step_count(field_range(c, "time_limit_s")[1], field_range(c, "dt")[0])

    def share(self, cases: Cases) -> None:
        """Send the expanded campaign to the workers forked before it existed."""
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
            self.workers.append(_Worker(self.ctx, self.plan))
            self._start(self.workers[-1])

    def _start(self, w: _Worker) -> None:
        batch, attempt = self.pending.popleft()
        w.run(batch, attempt, DEADLINE_S + S_PER_STEP * self.case_steps * len(batch))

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

    def retry(self, batch: list[int], attempt: int, why: str) -> None:
        """A failed batch runs once more in a fresh process, then its cases are errors."""
        cases: Cases = _WORKER["cases"]
        span = f"cases {cases[batch[0]].id} to {cases[batch[-1]].id}"
        if attempt == 0:
            self.notify(f"{span}: {why}; running them again in a fresh process")
            self.pending.appendleft((batch, 1))
        else:
            self.notify(f"{span}: {why} again; recorded as error")
            rows = [Finished(i, _error(cases[i], f"{why}; its batch failed twice")) for i in batch]
            self.on_batch(rows)

    def close(self, kill: bool = False) -> None:
        for w in self.workers:
            w.close(kill)
        self.workers.clear()


def remove_partial_logs(log_dir: Path) -> None:
    """Temporary files of logs whose writing was cut off (no complete log is touched)."""
    for tmp in log_dir.glob(".*.mcap.*.tmp"):
        tmp.unlink(missing_ok=True)

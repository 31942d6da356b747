"""Run a campaign's cases in batches, each batch in a process of its own.

A case's result depends only on its scenario and seed (the core simulates each case on its
own), so neither the batches nor the number of workers change a number; the partition only
spreads the work, and depends on the campaign alone so that a resumed run redoes the same
batches. A process that dies (killed, out of memory) loses only its batch, which is retried
once in a fresh process and then recorded as `error`; a case that raises is recorded as
`error` and its batch goes on.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path
from typing import Any

from dockctl import mcaplog
from dockctl.campaign import Campaign, Case, Cases
from dockctl.metrics import case_row, error_row
from dockctl.sim.mission import simulate_case, warm
from dockctl.sim.pack import pack

BATCH = 50  # cases a batch: small enough to keep two workers evenly busy to the end
LOG_MODES = ("all", "failures", "none")
GRACE_S = 3.0  # on interruption, running batches get this long to finish
POLL_S = 0.2  # how often the scheduler looks for finished batches and stop requests
Rows = list[tuple[int, dict[str, Any]]]


@dataclass(frozen=True)
class Plan:
    """What to run: the cases, where logs go and which ones to keep."""

    campaign: Campaign
    logs: str  # all | failures | none
    log_dir: Path | None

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
            return [(specs[0].index, _error(specs[0], _raised()))]
    out: Rows = []
    for c in specs:
        try:
            out += _simulate_and_log(plan, cases, [c])
        except Exception:  # noqa: BLE001
            out.append((c.index, _error(c, _raised())))
    return out


def _raised() -> str:
    """Why the case being handled failed: the last line of its traceback."""
    return "the case raised " + traceback.format_exc(limit=1).strip().splitlines()[-1]


def _error(c: Case, why: str) -> dict[str, Any]:
    return error_row(c.id, c.overrides, c.seed, why)


def _simulate_and_log(plan: Plan, cases: Cases, specs) -> Rows:
    """Each case, then its log while its trajectory is in memory. With --logs failures a case
    runs without recording first and, if it failed, once more recorded: the same bits."""
    scenarios = [cases.scenario(c) for c in specs]
    consts = pack(scenarios)
    out = []
    for c, s, k in zip(specs, scenarios, consts, strict=True):
        r = simulate_case(k, c.seed, record=plan.logs == "all")
        params = cases.params(c, s)
        logged = plan.logs == "all" or (plan.logs == "failures" and not r.success)
        if logged and r.trajectory is None:
            r = simulate_case(k, c.seed, record=True)
        row = case_row(c.id, params, c.seed, r, f"logs/{c.id}.mcap" if logged else None)
        if logged:
            name = plan.campaign.name
            mcaplog.write(plan.log_dir / f"{c.id}.mcap", c.id, c.seed, name, params, s, r, row)
        out.append((c.index, row))
    return out


def _child(plan: Plan, indices: list[int], conn) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when a run stops
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        _init_worker(plan)
        conn.send(("ok", run_batch(indices)))
    except BaseException as exc:  # noqa: BLE001 - report, the parent decides
        conn.send(("failed", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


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
) -> None:
    """Run batches on up to jobs processes (in this process for jobs = 1); on_batch gets each.

    notify hears of worker processes that died and batches that are run again. stops tells
    how often the run has been asked to stop (signal handlers count; see StopRequests): after
    the first request the batches that finish within GRACE_S are handed to on_batch and
    Interrupted is raised; a second request ends the grace at once.
    """
    _init_worker(plan)
    batches = list(batches)
    if jobs <= 1:
        for b in batches:
            on_batch(run_batch(b))
        return
    warm()  # load the compiled core once, before the workers are forked from this process
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    pending = deque((b, 0) for b in batches)
    running: dict[Any, tuple[Any, list[int], int]] = {}

    def start(batch: list[int], attempt: int) -> None:
        r, w = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_child, args=(plan, batch, w), daemon=True)
        p.start()
        w.close()
        running[r] = (p, batch, attempt)

    def collect(timeout: float | None) -> None:
        for conn in wait(list(running), timeout=timeout):
            p, batch, attempt = running.pop(conn)
            try:
                status, payload = conn.recv()
            except (EOFError, OSError):
                p.join()
                status, payload = "died", f"worker process died (exit code {p.exitcode})"
            conn.close()
            p.join()
            if status == "ok":
                on_batch(payload)
                continue
            cases: Cases = _WORKER["cases"]
            span = f"cases {cases[batch[0]].id} to {cases[batch[-1]].id}"
            if attempt == 0:
                notify(f"{span}: {payload}; running them again in a fresh process")
                pending.appendleft((batch, 1))
            else:
                notify(f"{span}: {payload} again; recorded as error")
                why = f"{payload}; its batch failed twice"
                on_batch([(i, _error(cases[i], why)) for i in batch])

    try:
        while (pending or running) and not stops():
            while pending and len(running) < jobs:
                start(*pending.popleft())
            collect(timeout=POLL_S)
        if not stops():
            return
        raise Interrupted()
    except KeyboardInterrupt:
        pending.clear()
        deadline = time.monotonic() + GRACE_S
        try:
            while running and time.monotonic() < deadline and stops() < 2:
                collect(timeout=min(POLL_S, max(0.0, deadline - time.monotonic())))
        finally:
            for p, _, _ in running.values():
                p.kill()
                p.join()
            running.clear()
            if plan.log_dir is not None:
                remove_partial_logs(plan.log_dir)
        raise


def remove_partial_logs(log_dir: Path) -> None:
    """Temporary files of logs whose writing was cut off (no complete log is touched)."""
    for tmp in log_dir.glob(".*.mcap.tmp"):
        tmp.unlink(missing_ok=True)

"""Run a campaign's cases in batches, across processes.

The partition of cases into batches depends only on the campaign and on whether trajectories
are recorded, never on the number of workers, so every -j gives the same bytes.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dockctl import mcaplog
from dockctl.campaign import Campaign, Cases
from dockctl.metrics import case_row
from dockctl.sim.mission import simulate

BATCH = 500  # cases simulated together: large enough to amortise numpy's per-call cost
BATCH_LOGGED = 32  # recorded trajectories cost ~1.8 MB per case-minute: keep a batch small
LOG_MODES = ("all", "failures", "none")


@dataclass(frozen=True)
class Plan:
    """What to run: the cases, where logs go and which ones to keep."""

    campaign: Campaign
    logs: str  # all | failures | none
    log_dir: Path | None
    source_name: str = "campaign"

    def batch_size(self, n: int) -> int:
        """Cases per batch for a campaign of n cases (never a function of the worker count).

        Logged runs record every trajectory, so their batches stay small, and a logged
        campaign is cut into at least two batches so that two workers share the writing.
        """
        if self.campaign.batch_size:
            return self.campaign.batch_size
        return BATCH if self.logs == "none" else max(1, min(BATCH_LOGGED, -(-n // 2)))

    def batches(self, n: int, skip: frozenset[int] = frozenset()) -> list[list[int]]:
        """Index lists of the batches still to run; finished cases (skip) drop out."""
        b = self.batch_size(n)
        out = []
        for s in range(0, n, b):
            idx = [i for i in range(s, min(s + b, n)) if i not in skip]
            if idx:
                out.append(idx)
        return out


def default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


_WORKER: dict[str, Any] = {}


def _init_worker(plan: Plan) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER["plan"] = plan
    _WORKER["cases"] = Cases(plan.campaign)


def run_batch(indices: list[int]) -> list[tuple[int, dict[str, Any]]]:
    """Simulate one batch (in a worker) and return (index, summary row) per case."""
    plan: Plan = _WORKER["plan"]
    cases: Cases = _WORKER["cases"]
    specs = [cases[i] for i in indices]
    scenarios = [cases.scenario(c) for c in specs]
    record = plan.logs != "none"
    results = simulate(scenarios, [c.seed for c in specs], record=record)
    out = []
    for c, s, r in zip(specs, scenarios, results, strict=True):
        params = cases.params(c, s)
        logged = record and (plan.logs == "all" or not r.success)
        row = case_row(c.id, params, c.seed, r, f"logs/{c.id}.mcap" if logged else None)
        if logged:
            name = plan.campaign.name
            mcaplog.write(plan.log_dir / f"{c.id}.mcap", c.id, c.seed, name, params, s, r, row)
        out.append((c.index, row))
    return out


def execute(
    plan: Plan,
    batches: Iterable[list[int]],
    jobs: int,
    on_batch: Callable[[list[tuple[int, dict[str, Any]]]], None],
) -> None:
    """Run batches on jobs processes (in this process for jobs = 1); on_batch gets each result."""
    batches = list(batches)
    if jobs <= 1 or len(batches) <= 1:
        _init_worker(plan)
        for b in batches:
            on_batch(run_batch(b))
        return
    # fork starts a worker without importing numpy and scipy again; spawn where there is none
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(
        max_workers=min(jobs, len(batches)),
        mp_context=ctx,
        initializer=_init_worker,
        initargs=(plan,),
    ) as pool:
        pending = {pool.submit(run_batch, b) for b in batches}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    on_batch(f.result())
        except BaseException:
            for f in pending:
                f.cancel()
            raise

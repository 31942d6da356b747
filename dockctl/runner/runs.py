"""Runs of scenarios outside a run directory, for the searches that choose their next runs
from the last ones (`dockctl boundary`, `dockctl estimate`): worker processes that load the
compiled core once and simulate what they are sent, or this process with one job. Each run
gives its success and its least margin (model.md sec. 7.2; a diverged case's is -inf)."""

from __future__ import annotations

import functools
import math
import multiprocessing as mp
import signal
from collections.abc import Sequence

from dockctl.campaign.scenario import Scenario

CHUNK = 4  # runs a worker takes at a time


class Runs:
    """A pool of workers kept for the whole search (a use of `with`)."""

    def __init__(self, jobs: int):
        self.pool = None
        if jobs > 1:
            ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
            self.pool = ctx.Pool(jobs, initializer=_init)

    def __enter__(self) -> Runs:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()

    def __call__(
        self, work: Sequence[tuple[Scenario, int]], margin: str | None = None
    ) -> list[tuple[bool, float]]:
        """(success, least margin) of each (scenario, seed), in order; with margin, that
        margin of model.md sec. 7.2 instead of the least (the event that it falls below 0)."""
        chunks = [list(work[k : k + CHUNK]) for k in range(0, len(work), CHUNK)]
        run = functools.partial(_simulated, margin=margin)
        done = self.pool.map(run, chunks) if self.pool else [run(w) for w in chunks]
        return [r for part in done for r in part]


def _init() -> None:
    """A worker's signals: the parent decides when to stop; terminate() ends it (not the
    handler it inherited). It loads the core with its first runs (an error there is the
    map's, which a failing initializer would not be: the pool would start it again)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _simulated(
    work: list[tuple[Scenario, int]], margin: str | None = None
) -> list[tuple[bool, float]]:
    from dockctl.sim.mission import simulate
    from dockctl.sim.result import least_margin

    out = []
    for r in simulate([s for s, _ in work], [seed for _, seed in work]):
        m = least_margin(r.margins) if margin is None else r.margins[margin]
        out.append((r.success, -math.inf if m is None else m))  # a diverged case's is none
    return out

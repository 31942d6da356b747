"""Runs of scenarios outside a run directory, for the searches that choose their next runs
from the last ones (`dockctl boundary`, `dockctl estimate`): worker processes that load the
compiled core once and simulate what they are sent, or this process with one job. Each run
gives its success and its least margin (model.md sec. 7.2; a diverged case's is -inf). A
run that ends in error (its controller's), or a worker that dies, ends the search with a
CaseError: a search has no row to record it in, and an answer without it would be wrong."""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from dockctl import child
from dockctl.campaign.scenario import Scenario
from dockctl.errors import CaseError

CHUNK = 4  # runs a worker takes at a time


class Runs:
    """A pool of workers kept for the whole search (a use of `with`)."""

    def __init__(self, jobs: int):
        self.pool = None
        if jobs > 1:
            ctx = child.context()
            self.pool = ProcessPoolExecutor(
                jobs, mp_context=ctx, initializer=_init, initargs=(os.getpid(),)
            )

    def __enter__(self) -> Runs:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.pool is not None:
            # an interrupt or an error ends the search now: the workers' runs are not waited for
            for process in list(self.pool._processes.values()):
                process.terminate()
            self.pool.shutdown(wait=True, cancel_futures=True)

    def __call__(
        self, work: Sequence[tuple[Scenario, int]], margin: str | None = None
    ) -> list[tuple[bool, float]]:
        """(success, least margin) of each (scenario, seed), in order; with margin, that
        margin of model.md sec. 7.2 instead of the least (the event that it falls below 0)."""
        chunks = [list(work[k : k + CHUNK]) for k in range(0, len(work), CHUNK)]
        run = functools.partial(_simulated, margin=margin)
        if self.pool is None:
            return [r for w in chunks for r in run(w)]
        try:
            done = list(self.pool.map(run, chunks))
        except BrokenProcessPool:
            why = "a worker process died (killed, or its controller crashed it)"
            raise CaseError(f"{why}: the search stops") from None
        return [r for part in done for r in part]


def _init(parent: int) -> None:
    """A worker's start (child.as_child): the parent decides when to stop, and terminates
    it. It loads the core with its first runs (an error there is the map's, which a failing
    initializer would not be: it would break the pool unexplained)."""
    child.as_child(parent)


def _simulated(
    work: list[tuple[Scenario, int]], margin: str | None = None
) -> list[tuple[bool, float]]:
    from dockctl.sim.mission import simulate
    from dockctl.sim.result import least_margin

    try:
        results = simulate([s for s, _ in work], [seed for _, seed in work])
    except Exception:  # noqa: BLE001 - which run, said as text (its error may not pickle)
        for s, seed in work:
            try:
                simulate([s], [seed])
            except Exception as exc:  # noqa: BLE001
                why = f"{type(exc).__name__}: {exc}"
                raise CaseError(f"a run (seed {seed}) ended in error: {why}") from None
        raise
    out = []
    for r in results:
        m = least_margin(r.margins) if margin is None else r.margins[margin]
        out.append((r.success, -math.inf if m is None else m))  # a diverged case's is none
    return out

"""A run that stops when its answer is known (monte_carlo.until): where it stops, and the
cases past that point forgotten.

The question is asked of the cases in case order, after each one, up to the first that has
not finished (report.sequential.answered): the answer depends on the cases' outcomes alone,
never on which worker finished first, so the run stops at the same case at any -j, on either
executor and after a resume. Cases past that point that ran meanwhile (at most the batches
running when it was found) are discarded with their logs and tracks, as if never run.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dockctl.campaign import Campaign, Until
from dockctl.report import sequential
from dockctl.runner.directory import RunError
from dockctl.runner.journal import Ledger


@dataclass
class Stopping:
    until: Until
    at: int | None = None  # the cases after which until was answered, once it has been
    looked: tuple[int, int] = (0, 0)  # the cases looked at, in order, and their successes

    @classmethod
    def of(cls, campaign: Campaign, selected: list[int] | None) -> Stopping | None:
        """The campaign's stopping rule, or None; refused with a selection of cases."""
        mc = campaign.monte_carlo
        if mc is None or mc.until is None:
            return None
        if selected is not None:
            raise RunError(
                "--only, --failed-from: a campaign with monte_carlo.until stops at the case "
                "its results decide, which a selection of its cases would not; add --set "
                "monte_carlo.until=null to run them"
            )
        return cls(mc.until)

    def look(self, ledger: Ledger) -> int | None:
        """The stopping point, looking at the cases finished in order since last asked."""
        if self.at is None:
            (n0, s0), done = self.looked, ledger.done
            prefix = len(done) if done.all() else int(np.argmin(done))
            if prefix > n0:
                new = ledger.success[n0:prefix]
                self.at = sequential.answered(new, self.until, s0, n0)
                self.looked = (prefix, s0 + int(np.count_nonzero(new)))
        return self.at

    def discard_past(self, run_dir: Path, ledger: Ledger, tracks: dict[int, Any]) -> None:
        """The finished cases from the stopping point on forgotten, with their logs."""
        assert self.at is not None
        past = (np.flatnonzero(ledger.done[self.at :]) + self.at).tolist()
        for i in past:
            if (log := ledger.logs.get(i)) is not None:
                with contextlib.suppress(OSError):
                    (run_dir / log).unlink()
            tracks.pop(i, None)
        ledger.drop(past)

"""What a run records: which cases get a log (--logs), and what is said before anything runs
when the recording will not be what was asked or its logs will be large."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dockctl.campaign import Campaign, field_range
from dockctl.logs.write import LOG_BYTES_PER_SAMPLE
from dockctl.sim.timing import MAX_RECORDED_SAMPLES, record_every, step_count

AUTO_LOGS_UP_TO = 100  # campaigns up to this many cases log every case by default
MAX_LOGS = 100  # --logs failures keeps the logs of at most this many cases by default
LARGE_LOG_BYTES = 50_000_000  # a log above this size, or logs above 100 times it, are named
LARGE_LOGS_BYTES = 100 * LARGE_LOG_BYTES


def recording_notices(c: Campaign, logs: str, n: int) -> list[str]:
    """What a campaign's recording will be, said before anything runs when it is not what
    was asked (a rate above 1/dt, a mission too long to record in full) or its logs will be
    large; from the longest time limit, the shortest dt and the highest rate it sweeps."""
    if logs == "none":
        return []
    longest, dt = field_range(c, "time_limit_s")[1], field_range(c, "dt")[0]
    asked = field_range(c, "record_rate_hz")[1]
    steps = step_count(longest, dt)
    rate = 1.0 / (record_every(asked, dt, steps) * dt)
    out = []
    if rate < asked * (1 - 1e-9):
        why = (
            f"above 1/dt = {1 / dt:g} Hz"
            if asked * dt > 1
            else f"more than {MAX_RECORDED_SAMPLES:,} samples a case in {longest:g} s"
        )
        out.append(f"{c.name}: record_rate_hz {asked:g} Hz is {why}; recorded at {rate:.4g} Hz")
    each = (steps * dt * rate + 1) * LOG_BYTES_PER_SAMPLE
    total = each * (n if logs == "all" else 0)
    if each >= LARGE_LOG_BYTES or total >= LARGE_LOGS_BYTES:
        out.append(
            f"{c.name}: a case's log may take up to {each / 1e6:,.0f} MB ({longest:g} s recorded "
            f"at {rate:.4g} Hz)"
            + (f", {total / 1e9:,.1f} GB for {n} cases" if total else "")
            + "; a lower record_rate_hz, or --logs failures, keeps them smaller"
        )
    return out


def default_logs(n: int) -> str:
    return "all" if n <= AUTO_LOGS_UP_TO else "failures"


def logs_to_write(run_dir: Path, ledger: Any, max_logs: int) -> list[int]:
    """The cases --logs failures keeps a log of whose log is not there yet: the first max_logs
    failed ones by case index (a runner.journal.Ledger's), so that the choice does not depend on
    the order in which the cases finish (they run unrecorded first; these run again
    recorded, the same bits)."""
    kept = [int(i) for i in ledger.failed()[:max_logs]]
    logs = ledger.logs
    return [i for i in kept if i not in logs or not (run_dir / logs[i]).is_file()]

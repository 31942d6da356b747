"""A batch of cases simulated in the process that runs it, and what comes back (Done): its
rows as one record batch of the cases table (report.table), the plan-view tracks of its
logged cases and (when the caller writes the logs) their logs' bytes.

A case's result depends only on its scenario and seed (the core simulates each case on its
own), so neither the batches nor the number of workers change a number; the partition only
spreads the work, and depends on the campaign alone so that a resumed run redoes the same
batches. A case that raises is recorded as `error` and its batch goes on. Both executors
(runner.local, runner.dask) run these batches.
"""

from __future__ import annotations

import functools
import os
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pyarrow as pa

from dockctl.campaign import Campaign, Case, Cases
from dockctl.campaign.controllers import version_of
from dockctl.errors import LogError
from dockctl.fsutil import atomic_write
from dockctl.logs.write import CaseLog, LoggedCase
from dockctl.report.table import Layout
from dockctl.rundir import TOKEN_FILE
from dockctl.runner.rows import batch_rows
from dockctl.sim.pack import pack, pack_columns
from dockctl.sim.row import CaseRow, case_row, error_row

BATCH = 20  # cases a batch: small enough to keep the workers evenly busy to the end
MAX_BATCHES = 500  # a larger campaign has larger batches: each is a part of the journal
LOG_MODES = ("all", "failures", "none")
LOG_FORMATS = ("foxglove", "ros2")  # a log's form: the default, or logs.ros2's
Batch = Sequence[int]  # the case indices of a batch (a range, or a selection's list)
TRACK_RATE_HZ = 2.0  # points per second of a logged case's plan-view track


@dataclass
class Done:
    """A batch done: its rows (the table's columns, `index` first), the plan-view tracks of
    its logged cases (their id and seed, then x, y, psi at TRACK_RATE_HZ, their current and
    platform) for the report,
    and, when the caller writes the logs (Plan.logs_via), the logs' bytes, by case index."""

    rows: pa.RecordBatch
    tracks: dict[int, dict[str, Any]]
    logs: dict[int, bytes]

    @classmethod
    def of(cls, layout: Layout, finished: list[tuple[int, CaseRow, Any, bytes | None]]) -> Done:
        """From (index, row, track or None, log bytes or None) of each case."""
        return cls(
            layout.batch((i, row) for i, row, _, _ in finished),
            {
                i: {"id": r["id"], "seed": r["seed"], **t}
                for i, r, t, _ in finished
                if t is not None
            },
            {i: b for i, _, _, b in finished if b is not None},
        )

    @classmethod
    def merged(cls, parts: list[Done]) -> Done:
        """The parts of a batch as one (their rows in the parts' order)."""
        rows = pa.Table.from_batches([p.rows for p in parts]).combine_chunks().to_batches()
        tracks = {i: t for p in parts for i, t in p.tracks.items()}
        return cls(rows[0], tracks, {i: b for p in parts for i, b in p.logs.items()})

    @classmethod
    def errors(cls, plan: Plan, cases: Cases, batch: Batch, why: str) -> Done:
        """Every case of batch recorded as `error`, with why."""
        return cls.of(plan.table, [(i, _error(cases[i], why), None, None) for i in batch])


@dataclass(frozen=True)
class Plan:
    """What to run: the cases, where logs go and which ones to keep."""

    campaign: Campaign
    logs: str  # all | none (--logs failures: none, then all for the failed cases it logs)
    log_dir: Path | None
    # where the logs are written: in log_dir by the process that simulates ("worker"), or
    # returned as bytes with the rows for the caller to write ("scheduler": Dask workers that
    # do not see the run directory); "auto" is "worker" when log_dir holds the run's token
    logs_via: str = "worker"
    token: str = ""  # the content of log_dir/TOKEN_FILE, for logs_via auto
    layout: Layout | None = None  # the rows' columns (None: the campaign's, tied to no run)
    log_format: str = "foxglove"  # one of LOG_FORMATS

    @property
    def table(self) -> Layout:
        return self.layout or Layout.of(self.campaign, "")

    def batch_size(self, n: int) -> int:
        """Cases per batch for a campaign of n cases (never a function of the worker count):
        at most BATCH, and at least two batches so that two workers share a small campaign,
        unless that makes more than MAX_BATCHES batches."""
        if self.campaign.batch_size:
            return self.campaign.batch_size
        return max(1, min(BATCH, -(-n // 2)), -(-n // MAX_BATCHES))

    def batches(self, n: int) -> list[Batch]:
        """The cases of every batch of a campaign of n cases (ranges: a million cases' worth
        of Python integers would take 36 MB)."""
        b = self.batch_size(n)
        return [range(s, min(s + b, n)) for s in range(0, n, b)]


@dataclass(frozen=True)
class Calls:
    """What an executor calls while it runs a run's batches: on_batch with each finished
    batch; notify with what the user should hear (workers that died, batches run again);
    stops for how often the run has been asked to stop (Interrupted is raised after the
    grace); meanwhile once, while the first batches run (the caller is idle then); enough
    for whether the run has its answer (monte_carlo.until): no batch is started after it
    says so, and the executor returns once those running have finished."""

    on_batch: Callable[[Done], None]
    notify: Callable[[str], None] = lambda message: None
    stops: Callable[[], int] = lambda: 0
    meanwhile: Callable[[], None] = lambda: None
    enough: Callable[[], bool] = lambda: False


class Executor(Protocol):
    """Where a run's batches run: this machine's processes (runner.local.Local) or a Dask
    cluster (runner.dask.Dask), on jobs workers. Chosen once, when the run is built."""

    jobs: int

    def in_process(self, campaign: Campaign) -> bool:
        """Whether the campaign's batches run in this process (a stop request then raises
        at once, there being no worker to wait for)."""
        ...

    def plan_for(self, plan: Plan, run_dir: Path, run_hash: str) -> Plan:
        """The plan as this executor's workers need it (made before the first batch)."""
        ...

    def execute(self, plan: Plan, batches: Iterable[Batch], calls: Calls) -> None:
        """Run the batches, making the calls (Calls) as they go."""
        ...


MAX_JOBS = 512  # worker processes: more than any one machine's cores, fewer than a fork bomb


def default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@dataclass(frozen=True)
class Worker:
    """What a process that runs batches holds: the run's plan and its campaign expanded once
    (made by the parent, or sent to a worker forked before it existed)."""

    plan: Plan
    cases: Cases

    @classmethod
    def of(cls, plan: Plan) -> Worker:
        return cls(plan, Cases(plan.campaign))


def _writes_logs_here(plan: Plan) -> bool:
    """Whether this process writes the logs itself (else it returns their bytes)."""
    if plan.logs_via != "auto":
        return plan.logs_via == "worker"
    try:
        return (plan.log_dir / TOKEN_FILE).read_text() == plan.token
    except (OSError, TypeError):
        return False


def run_batch(worker: Worker, indices: Batch) -> Done:
    """Simulate one batch of the worker's run: its rows, tracks and logs.

    If the batch raises, its cases are simulated one at a time, so that only the case that
    raises is recorded as an error.
    """
    plan, cases = worker.plan, worker.cases
    specs = cases.batch(indices)
    try:
        return _simulate_and_log(plan, cases, specs)
    except Exception:  # noqa: BLE001 - isolate the failing case below
        if len(specs) == 1:
            return Done.of(plan.table, [(specs[0].index, _error(specs[0], _raised()), None, None)])
    parts = []
    for spec in specs:
        try:
            parts.append(_simulate_and_log(plan, cases, [spec]))
        except Exception:  # noqa: BLE001
            parts.append(Done.of(plan.table, [(spec.index, _error(spec, _raised()), None, None)]))
    return Done.merged(parts)


def _raised() -> str:
    """Why the case being handled failed: the last line of its traceback."""
    return "the case raised " + traceback.format_exc(limit=1).strip().splitlines()[-1]


def _error(spec: Case, why: str) -> CaseRow:
    return error_row(spec.id, spec.overrides, spec.seed, why)


def _simulate_and_log(plan: Plan, cases: Cases, specs: list[Case]) -> Done:
    """The batch's cases: with plan.logs all, each recorded and its log written while its
    trajectory is in memory; else each unrecorded, its end state kept in an array of the
    batch's and the rows made from those arrays (runner.rows). --logs failures runs the cases
    unrecorded, then the failed ones it keeps a log of again, recorded
    (runner.lifetime.Run._log_failures): the same bits. A case that raises is an error row."""
    if plan.logs == "all":
        scenarios = [cases.scenario(spec) for spec in specs]
        return Done.of(plan.table, _recorded(plan, cases, specs, scenarios, pack(scenarios)))
    columns = cases.columns(specs)
    consts = None if columns is None else pack_columns(columns)
    if consts is not None:
        variants, params = [columns.base.control.variant] * len(specs), columns.params
    else:  # a value that is not a number, or one that a model rule reads: case by case
        scenarios = [cases.scenario(spec) for spec in specs]
        consts, variants = pack(scenarios), [s.control.variant for s in scenarios]
        used = [cases.params(spec, s) for spec, s in zip(specs, scenarios, strict=True)]
        params = {p: [u[p] for u in used] for p in specs[0].overrides} if specs else {}
    return _unrecorded(plan, specs, consts, variants, params)


def _unrecorded(plan: Plan, specs, consts, variants, params) -> Done:
    """The cases flown unrecorded (params: the values each uses, by path) and their rows."""
    from dockctl.sim import mission  # the compiled core, only where it runs
    from dockctl.sim.core.layout import SIGNALS, STATE
    from dockctl.sim.navigation import noise_plans

    states, sigs, blank = np.zeros(len(specs), STATE), np.zeros(1, SIGNALS), np.zeros(1, SIGNALS)
    errors = {}
    plans = noise_plans(consts)
    for k, (spec, variant) in enumerate(zip(specs, variants, strict=True)):
        sigs[:] = blank
        try:
            mission.fly_variant(
                consts[k : k + 1], states[k : k + 1], sigs, spec.seed, variant, plans[k]
            )
        except Exception:  # noqa: BLE001 - the case is an error row, its batch goes on
            errors[k] = _raised()
    for k in errors:  # its row gives the values it was given
        for p, col in params.items():
            col[k] = specs[k].overrides[p]
    flown = [controller_of(v) for v in variants]
    rows = batch_rows(plan.table, specs, params, consts, states, errors, flown)
    return Done(rows, {}, {})


def _recorded(plan: Plan, cases: Cases, specs, scenarios, consts) -> list[tuple]:
    """Each case recorded, with its row, its track and (when the caller writes the logs)
    its log's bytes."""
    from dockctl.sim import mission

    here = _writes_logs_here(plan)
    out = []
    for spec, s, const in zip(specs, scenarios, consts, strict=True):
        r = mission.simulate_variant(const, spec.seed, True, s.control.variant)
        params = cases.params(spec, s)
        log_path = f"logs/{spec.id}.mcap"
        row = case_row(spec.id, params, spec.seed, r, log_path, controller_of(s.control.variant))
        case = LoggedCase(spec.id, spec.seed, plan.campaign.name, params, s)
        track, data = plan_track(r, s), None
        try:
            path = plan.log_dir / f"{spec.id}.mcap" if here else None
            with CaseLog(path, case, plan.log_format) as log:
                log.write(r, row)
            data = None if here else log.data
        except LogError as exc:  # a full disk: the case's result stands without its log
            unwritten(row, str(exc))
        out.append((spec.index, row, track, data))
    return out


@functools.lru_cache(maxsize=64)
def controller_of(variant: str) -> str:
    """The controller as a row names it: its name, package and version."""
    return f"{variant} ({version_of(variant)})"


def write_returned_logs(run_dir: Path, layout: Layout, done: Done) -> pa.RecordBatch:
    """The logs a worker returned (Plan.logs_via scheduler), written into the run directory;
    the batch's rows, with the log_error of each log that could not be written."""
    pairs = layout.rows(done.rows)
    for i, row in pairs:
        if (data := done.logs.get(i)) is not None:
            try:
                atomic_write(run_dir / row["log"], data)
            except OSError as exc:
                unwritten(row, f"{exc.filename}: cannot write the log ({exc.strerror})")
    return layout.batch(pairs)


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

"""A run's lifetime on disk: its directory, the manifest that --resume checks, the fsynced
journal of finished cases, the cases still pending and the summary.

The CLI, the tests and a Python user drive a run alike:

    run = Run.create(loaded.campaign, file="scenarios/smoke.yaml", output=Path("out"))
    run.execute(jobs=2)
    summary = run.finish()          # summary.json, .csv and .md written

or in one call, `run_campaign(...)`. Nothing here prints or picks exit codes; problems a user
can act on raise RunError.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import fcntl
import functools
import hashlib
import json
import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

from dockctl import __version__, mcaplog, state
from dockctl.campaign import Campaign, Cases, case_count, case_index, field_range
from dockctl.errors import DockctlError
from dockctl.executor import (
    LOG_MODES,
    TOKEN_FILE,
    Finished,
    Plan,
    default_jobs,
    execute,
    unwritten,
)
from dockctl.fsutil import atomic_write, atomic_write_text
from dockctl.htmlreport import preload, write_report
from dockctl.metrics import CaseRow
from dockctl.report import RESOLVED, build_summary, write_summary
from dockctl.sim.pack import MAX_RECORDED_SAMPLES, record_every, step_count

JOURNAL = "cases.jsonl"
TRACKS = "tracks.jsonl"  # plan-view tracks of the logged cases, for the report
MANIFEST = "run.json"
RUNS = Path("runs")  # where runs go without -o
LOCK = ".dockctl-lock"  # locked by the run writing a directory
AUTO_LOGS_UP_TO = 100  # campaigns up to this many cases log every case by default

OnBatch = Callable[[list[CaseRow]], None]


class RunError(DockctlError):
    """A run directory that cannot be used as asked (exists, not writable, not resumable)."""


def campaign_hash(c: Campaign) -> str:
    """The content hash that ties a run directory to its campaign (after --seed and --set)."""
    return hashlib.sha256(c.model_dump_json().encode()).hexdigest()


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
    each = (steps * dt * rate + 1) * mcaplog.LOG_BYTES_PER_SAMPLE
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


@dataclass
class Run:
    """A run directory and the cases it has finished (by index)."""

    dir: Path
    campaign: Campaign
    file: str
    logs: str
    selected: list[int] | None = None  # a subset of the campaign's cases (--only); None: all
    rows: dict[int, CaseRow] = field(default_factory=dict)
    tracks: dict[int, dict[str, Any]] = field(default_factory=dict)
    interrupted: bool = False
    lock_fd: int | None = field(default=None, repr=False)  # see lock()
    notices: list[str] = field(default_factory=list)  # what resuming skipped, for the user
    retry_errors: bool = False  # resuming: cases recorded as `error` run again
    notify: Callable[[str], None] = field(default=lambda message: None, repr=False)

    @functools.cached_property
    def hash(self) -> str:
        """The campaign's hash, which every journal line carries (state.Owner)."""
        return campaign_hash(self.campaign)

    # --- creating and resuming ------------------------------------------------------------

    @classmethod
    def create(
        cls,
        campaign: Campaign,
        file: str | Path,
        output: Path | None = None,
        logs: str | None = None,
        force: bool = False,
        selected: list[int] | None = None,
    ) -> Run:
        """A fresh run directory with the resolved campaign and the manifest."""
        n = len(selected) if selected is not None else case_count(campaign)
        logs = _checked_logs(logs) or default_logs(n)
        path, held = _fresh_dir(campaign.name, output, force)
        run = cls(path, campaign, str(file), logs, selected, lock_fd=held)
        run.notices += recording_notices(campaign, logs, n)
        resolved = yaml.safe_dump(campaign.model_dump(mode="json"), sort_keys=False)
        _clear_previous(run.dir)
        atomic_write_text(run.dir / RESOLVED, resolved)
        atomic_write_text(run.dir / MANIFEST, json.dumps(run._manifest(), indent=1) + "\n")
        return run

    @classmethod
    def resume(
        cls,
        campaign: Campaign,
        file: str | Path,
        output: Path,
        logs: str | None = None,
        selected: list[int] | None = None,
    ) -> Run:
        """The interrupted run in output, if it was started from this campaign."""
        if not (output / MANIFEST).exists():
            raise RunError(f"{output}: no run to resume (no {MANIFEST})")
        held = lock(output)
        try:
            manifest = _checked_manifest(output, campaign, file, logs, selected)
            run = cls(output, campaign, str(file), manifest["logs"], selected, lock_fd=held)
            run._read_state()
        except DockctlError:
            os.close(held)  # refused: the directory is free again
            raise
        return run

    def _read_state(self) -> None:
        """The journalled rows and tracks of this run (lines of any other skipped, a line cut
        off by a crash dropped), with a notice for each thing skipped or dropped."""
        owner = state.Owner.of(self.hash, Cases(self.campaign), self.selected)
        for name in (JOURNAL, TRACKS):
            cut = state.drop_cut_line(self.dir / name)
            self.notices += [cut] if cut else []
        self.rows, skipped = state.read_lines(self.dir / JOURNAL, owner, check_row=True)
        self.tracks, skipped_tracks = state.read_lines(self.dir / TRACKS, owner, check_row=False)
        self.notices += skipped + skipped_tracks

    def _manifest(self) -> dict[str, Any]:
        out = {"campaign_sha256": self.hash, "logs": self.logs}
        out["cases"] = self.case_count
        if self.selected is not None:
            out["selected"] = self.selected
        return out

    # --- running ----------------------------------------------------------------------------

    @property
    def case_count(self) -> int:
        return len(self.selected) if self.selected is not None else case_count(self.campaign)

    @property
    def plan(self) -> Plan:
        log_dir = None if self.logs == "none" else self.dir / "logs"
        return Plan(campaign=self.campaign, logs=self.logs, log_dir=log_dir)

    def pending(self) -> list[list[int]]:
        """The batches still to run. The partition is the whole campaign's (so that numbers
        and batches do not depend on a selection); a batch counts as finished only when all
        its cases are: a partly journalled batch runs again whole (its rows are dropped), as
        after a crash."""
        batches = self.plan.batches(case_count(self.campaign))
        if self.selected is not None:
            keep = set(self.selected)
            batches = [[i for i in b if i in keep] for b in batches]
        todo = [b for b in batches if b and not all(self._finished(i) for i in b)]
        for b in todo:
            for i in b:
                self.rows.pop(i, None)
                self.tracks.pop(i, None)
        return todo

    def _finished(self, i: int) -> bool:
        """Whether case i needs no simulation: journalled, with its log (a full disk may have
        kept it from being written), and not an error to retry."""
        row = self.rows.get(i)
        if row is None or row["log_error"]:
            return False
        return not (self.retry_errors and row["outcome"] == "error")

    def execute(
        self,
        jobs: int | None = None,
        on_batch: OnBatch | None = None,
        notify: Callable[[str], None] | None = None,
        stop_requests: Callable[[], int] = lambda: 0,
        report: bool = True,
        executor: str = "local",
        scheduler: str | None = None,
        logs_via: str = "auto",
    ) -> bool:
        """Run the pending batches, each finished batch's rows fsynced to the journal; True when
        every case finished, False when the run was interrupted (KeyboardInterrupt, or
        stop_requests() above zero)."""
        self.notify = notify or _quiet
        plan, todo = self._plan_for(executor, logs_via), self.pending()
        run_batches = execute
        if executor == "dask":
            from dockctl.daskexec import execute_dask

            run_batches = functools.partial(execute_dask, scheduler=scheduler)
        with (
            open(self.dir / JOURNAL, "ab", buffering=0) as journal,  # nothing left buffered
            open(self.dir / TRACKS, "ab", buffering=0) as tracks,  # if a write fails
        ):
            record = functools.partial(self._record, journal=journal, tracks=tracks, then=on_batch)
            try:
                run_batches(
                    plan,
                    todo,
                    jobs or default_jobs(),
                    record,
                    self.notify,
                    stop_requests,
                    meanwhile=preload if report else _quiet_none,
                )
            except KeyboardInterrupt:  # the cases that finished in the grace may be all
                self.interrupted = not self.complete
        return not self.interrupted

    def _plan_for(self, executor: str, logs_via: str) -> Plan:
        """The plan, its log directory made; on Dask, with this run's token for the workers
        (a remote worker writes logs only where it finds the token)."""
        plan = self.plan
        if plan.log_dir is None:
            return plan
        plan.log_dir.mkdir(exist_ok=True)
        if executor == "local":
            return plan
        token = f"{campaign_hash(self.campaign)}:{uuid.uuid4()}"
        atomic_write_text(self.dir / TOKEN_FILE, token)
        log_dir = plan.log_dir.resolve()
        return dataclasses.replace(plan, log_dir=log_dir, logs_via=logs_via, token=token)

    def _record(
        self, batch: list[Finished], journal: IO[bytes], tracks: IO[bytes], then: OnBatch | None
    ) -> None:
        """A finished batch: logs returned by workers written, rows and tracks journalled and
        fsynced (the journal last: a row implies its track and log), then handed on. A log
        that cannot be written leaves its case's result standing (log_error); a journal that
        cannot be written ends the run (RunError, saying how to resume)."""
        rows, track_lines = [], []
        for i, row, track, log in batch:
            if log is not None:
                try:
                    atomic_write(self.dir / row["log"], log)
                except OSError as exc:
                    unwritten(row, f"{exc.filename}: cannot write the log ({exc.strerror})")
            if row["log_error"]:
                self.notify(f"{row['id']}: {row['log_error']}; its result is kept")
            tie = {"index": i, "run": self.hash}
            rows.append(json.dumps({**tie, **row}, allow_nan=False) + "\n")
            if track is not None:
                self.tracks[i] = {"id": row["id"], **track}
                entry = {**tie, "id": row["id"], "seed": row["seed"], **track}
                track_lines.append(json.dumps(entry) + "\n")
        for f, lines in ((tracks, track_lines), (journal, rows)):
            try:
                _append(f, "".join(lines).encode())
            except OSError as exc:
                raise RunError(
                    f"{f.name}: cannot write ({exc.strerror}); the cases journalled before "
                    f"are kept: free space, then dockctl run {self.file} -o {self.dir} --resume"
                ) from None
        self.rows.update((f.index, f.row) for f in batch)
        if then is not None:
            then([f.row for f in batch])

    # --- the summary ------------------------------------------------------------------------

    @property
    def complete(self) -> bool:
        return len(self.rows) == self.case_count

    def summary(self) -> dict[str, Any]:
        meta = {
            "name": self.campaign.name,
            "file": self.file,
            "seed": self.campaign.seed,
            "dockctl_version": __version__,
            "case_count": self.case_count,
            "complete": self.complete,
        }
        ordered = [self.rows[i] for i in sorted(self.rows)]
        c = self.campaign
        drawn = list(c.monte_carlo.params) if c.monte_carlo else []
        return build_summary(meta, ordered, list(c.sweep), c.expect, drawn)

    def finish(self, report: bool = True) -> dict[str, Any]:
        """Write summary.json, .csv, .md and (unless report is False) report.html, marked
        incomplete if cases are missing."""
        summary = self.summary()
        write_summary(self.dir, summary)
        if report:
            tracks = [self.tracks[i] for i in sorted(self.tracks)]
            write_report(self.dir, summary, tracks, self.campaign.report.detail_cases)
        self.close()
        return summary

    def close(self) -> None:
        """Release the directory's lock (finish does; so does the process's end)."""
        if self.lock_fd is not None:
            os.close(self.lock_fd)
            self.lock_fd = None


def _append(f: IO[bytes], data: bytes) -> None:
    """data appended to an unbuffered file and fsynced (a short write goes on)."""
    view = memoryview(data)
    while view:
        view = view[f.write(view) :]
    os.fsync(f.fileno())


def _checked_manifest(
    output: Path, campaign: Campaign, file: str | Path, logs: str | None, selected: list[int] | None
) -> dict[str, Any]:
    """The manifest of the run in output, if it was started from this campaign and selection."""
    try:
        manifest = state.read_manifest(output, LOG_MODES)
    except FileNotFoundError:
        raise RunError(f"{output}: no run to resume (no {MANIFEST})") from None
    if manifest["campaign_sha256"] != campaign_hash(campaign):
        raise RunError(
            f"{file}: not the campaign of the run in {output} (its content hash differs); "
            "resume with the same file, --seed and --set"
        )
    if manifest.get("selected") != selected:
        raise RunError(
            f"{output}: the run was started with other cases selected (--only, "
            "--failed-from); resume with the same selection"
        )
    if _checked_logs(logs) not in (None, manifest["logs"]):
        raise RunError(f"--logs: the run in {output} was started with --logs {manifest['logs']}")
    return manifest


def run_campaign(
    campaign: Campaign,
    file: str | Path,
    output: Path | None = None,
    jobs: int | None = None,
    logs: str | None = None,
    resume: bool = False,
    force: bool = False,
    selected: list[int] | None = None,
    on_batch: OnBatch | None = None,
) -> tuple[Run, dict[str, Any]]:
    """Create (or resume) a run, execute it and write its summary: one call for scripts."""
    if resume:
        if output is None:
            raise RunError("--resume: name the run's directory with -o DIR")
        run = Run.resume(campaign, file, output, logs, selected)
    else:
        run = Run.create(campaign, file, output, logs, force, selected)
    run.execute(jobs, on_batch)
    return run, run.finish()


def select_ids(campaign: Campaign, ids: list[str]) -> list[int]:
    """Indices of the cases named by id or by their cNNNN prefix (repeated or comma-separated
    arguments), in campaign order."""
    cases = Cases(campaign)
    wanted = [w.strip() for arg in ids for w in arg.split(",") if w.strip()]
    out = set()
    for w in wanted:
        i = case_index(w)
        if not 0 <= i < len(cases) or ("_" in w and cases[i].id != w):
            last = cases[len(cases) - 1].id.split("_")[0]
            raise RunError(
                f"--only {w}: no such case in {campaign.name} (ids c{0:0{cases.width}d} to {last}, "
                "see dockctl cases)"
            )
        out.add(i)
    return sorted(out)


def select_failed(run_dir: Path, campaign: Campaign) -> list[int]:
    """Indices of the cases that failed in the run in run_dir, checked to be the same cases
    (id and seed) in campaign, so that they rerun with their exact seeds."""
    try:
        summary = state.read_summary(run_dir)
    except FileNotFoundError:
        raise RunError(f"--failed-from {run_dir}: no summary.json (not a run directory?)") from None
    except state.StateError as exc:
        raise RunError(f"--failed-from: {exc}") from None
    failed = [(r["id"], r["seed"]) for r in summary["cases"] if not r["success"]]
    cases = Cases(campaign)
    out = []
    for case_id, seed in failed:
        i = case_index(str(case_id))
        here = cases[i] if 0 <= i < len(cases) else None
        if here is None or here.id != case_id or here.seed != seed:
            raise RunError(
                f"--failed-from {run_dir}: case {case_id} (seed {seed}) is not a case of "
                f"{campaign.name} (another campaign or seed); rerun with the run's {RESOLVED}"
            )
        out.append(i)
    return sorted(out)


def _checked_logs(logs: str | None) -> str | None:
    if logs is not None and logs not in LOG_MODES:
        raise RunError(f"--logs: {logs!r} is not one of {', '.join(LOG_MODES)}")
    return logs


def _fresh_dir(name: str, output: Path | None, force: bool) -> tuple[Path, int]:
    """The run's directory, created, locked (see lock) and proven writable before anything is
    simulated, and its lock. Without output: runs/<name>-<timestamp>, made unique by a suffix
    (created exclusively, so two runs started in the same second get two directories)."""
    if output is None:
        path = _unique_dir(RUNS / f"{name}-{dt.datetime.now():%Y%m%d-%H%M%S}")
        return path, lock(path)
    if output.exists() and not output.is_dir():
        raise RunError(f"{output}: exists and is not a directory")
    try:
        output.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f"{output}: cannot write there ({exc.strerror})") from None
    held = lock(output)
    try:
        if any(p.name != LOCK for p in output.iterdir()) and not force:
            raise RunError(f"{output}: not empty; use --force to write into it")
        probe_write(output)
    except (RunError, OSError) as exc:
        (output / LOCK).unlink(missing_ok=True)  # ours: refused, the directory is as it was
        os.close(held)
        if isinstance(exc, RunError):
            raise
        raise RunError(f"{output}: cannot write there ({exc.strerror})") from None
    return output, held


PREVIOUS = (MANIFEST, RESOLVED, JOURNAL, TRACKS, TOKEN_FILE, "report.html")
PREVIOUS += tuple(f"summary.{ext}" for ext in ("json", "csv", "md"))


def _clear_previous(directory: Path) -> None:
    """The files of an earlier run in directory (--force), and only those: its logs too, so
    that none is taken for one of this run's."""
    for name in PREVIOUS:
        (directory / name).unlink(missing_ok=True)
    logs = directory / "logs"
    if logs.is_dir() and not logs.is_symlink():
        for p in [*logs.glob("*.mcap"), *logs.glob(".*.mcap.*.tmp")]:
            p.unlink(missing_ok=True)


def lock(directory: Path) -> int:
    """An exclusive advisory lock on directory/LOCK, held by the returned descriptor for the
    run's lifetime (the process's, at most): a second dockctl writing there is refused."""
    try:
        fd = os.open(directory / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise RunError(f"{directory}: cannot write there ({exc.strerror})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise RunError(f"{directory}: another dockctl run is writing there") from None
    return fd


def _unique_dir(stem: Path) -> Path:
    try:
        stem.parent.mkdir(parents=True, exist_ok=True)
        for k in range(1, 1000):
            path = stem if k == 1 else stem.with_name(f"{stem.name}-{k}")
            try:
                path.mkdir()
            except FileExistsError:
                continue
            probe_write(path)
            return path
    except OSError as exc:
        raise RunError(f"{stem.parent}: cannot write there ({exc.strerror})") from None
    raise RunError(f"{stem}: 999 runs of that name started in one second")


def probe_write(directory: Path) -> None:
    """Write and remove a small file: a full or read-only disk shows before any simulation."""
    probe = directory / ".dockctl-write-test"
    try:
        with open(probe, "wb") as f:
            f.write(b"x" * 65536)
            f.flush()
            os.fsync(f.fileno())
    finally:
        probe.unlink(missing_ok=True)


def _quiet(message: str) -> None:
    pass


def _quiet_none() -> None:
    pass

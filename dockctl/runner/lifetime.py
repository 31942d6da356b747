"""A run's lifetime on disk: its directory, the manifest that --resume checks, the fsynced
journal of finished cases, the cases still pending and the summary.

The CLI, the tests and a Python user drive a run alike; a run takes its options when it is
built and its executor decides where the batches run:

    run = Run.open(loaded.campaign, "scenarios/smoke.yaml", Path("out"), Options(logs="none"))
    run.execute()
    summary = run.finish()          # cases.parquet, summary.json, .md and report.html written

(or in one call, `dockctl.run`). Nothing here prints or picks exit codes; problems a user
can act on raise RunError.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from dockctl import __version__
from dockctl.campaign import Campaign, Cases, case_count
from dockctl.errors import DockctlError
from dockctl.fsutil import append_synced, atomic_write, atomic_write_text
from dockctl.report.html import preload, write_report
from dockctl.report.summary import build_summary, write_summary
from dockctl.report.table import Layout, Table
from dockctl.rundir import LOGS, MANIFEST, RESOLVED, TABLE, TRACKS
from dockctl.runner import state
from dockctl.runner.batch import (
    Batch,
    Calls,
    Done,
    Executor,
    Plan,
    default_jobs,
    write_returned_logs,
)
from dockctl.runner.directory import (
    RunError,
    appending,
    check_state_files,
    clear_previous,
    fresh_dir,
    lock,
)
from dockctl.runner.journal import Journal, Ledger, log_errors
from dockctl.runner.local import Local
from dockctl.runner.recording import MAX_LOGS, default_logs, logs_to_write, recording_notices
from dockctl.runner.select import controller_versions
from dockctl.runner.stopping import Stopping

OnBatch = Callable[[int, int], None]  # a batch's cases, and how many of them succeeded


@dataclass(frozen=True)
class Options:
    """How a run runs, fixed when it is built."""

    logs: str | None = None  # all | failures | none; None: by the case count (default_logs)
    max_logs: int | None = None  # --logs failures: logs kept at most; None: MAX_LOGS (or resumed)
    selected: list[int] | None = None  # a subset of the campaign's cases (--only); None: all
    force: bool = False  # a fresh run may write into a non-empty directory (an earlier run's)
    retry_errors: bool = False  # resuming: cases recorded as `error` run again
    report: bool = True  # report.html beside the summary
    log_format: str | None = None  # foxglove | ros2 (logs.ros2); None: foxglove (or resumed)
    executor: Executor = field(default_factory=lambda: Local(default_jobs()))
    notify: Callable[[str], None] = lambda message: None  # what the user should hear


@dataclass
class Run:
    """A run directory and what it knows of the cases it has finished (runner.journal.Ledger)."""

    dir: Path
    campaign: Campaign
    file: str
    logs: str  # the log mode in force (Options.logs resolved)
    options: Options = Options()
    max_logs: int = MAX_LOGS  # in force with --logs failures (Options.max_logs resolved)
    log_format: str = "foxglove"  # Options.log_format resolved
    tracks: dict[int, dict[str, Any]] = field(default_factory=dict)
    interrupted: bool = False
    report_skipped: bool = False  # a stop request while the report was drawn (see finish)
    lock_fd: int | None = field(default=None, repr=False)  # see directory.lock
    notices: list[str] = field(default_factory=list)  # what resuming skipped, for the user
    stopping: Stopping | None = None  # monte_carlo.until's, made with the run

    @functools.cached_property
    def hash(self) -> str:
        """The campaign's hash, which every journal line carries (state.Owner)."""
        return state.campaign_hash(self.campaign)

    @property
    def selected(self) -> list[int] | None:
        return self.options.selected

    @functools.cached_property
    def layout(self) -> Layout:
        """The columns of the run's cases table, tied to the run by its hash."""
        return Layout.of(self.campaign, self.hash)

    @functools.cached_property
    def journal(self) -> Journal:
        return Journal(self.dir, self.layout, case_count(self.campaign), self.selected)

    @property
    def ledger(self) -> Ledger:
        return self.journal.ledger

    @property
    def finished(self) -> int:
        """The cases finished (and not to run again)."""
        return len(self.ledger)

    # --- creating and resuming ------------------------------------------------------------

    @classmethod
    def open(
        cls,
        campaign: Campaign,
        file: str | Path,
        output: Path | None = None,
        options: Options = Options(),
        resume: bool = False,
    ) -> Run:
        """A fresh run (in output, or a new directory under runs/), or with resume the
        interrupted run in output."""
        if not resume:
            return cls.create(campaign, file, output, options)
        if output is None:
            raise RunError("--resume: name the run's directory with -o DIR")
        return cls.resume(campaign, file, output, options)

    @classmethod
    def create(
        cls,
        campaign: Campaign,
        file: str | Path,
        output: Path | None = None,
        options: Options = Options(),
    ) -> Run:
        """A fresh run directory with the resolved campaign and the manifest."""
        sel = options.selected
        stopping = Stopping.of(campaign, sel)
        n = len(sel) if sel is not None else case_count(campaign)
        logs = state.checked_logs(options.logs) or default_logs(n)
        if options.max_logs is not None and logs != "failures":
            raise RunError(f"--max-logs keeps failed cases' logs: with --logs {logs} it has none")
        log_format = state.checked_format(options.log_format)
        path, held = fresh_dir(campaign.name, output, options.force)
        max_logs = MAX_LOGS if options.max_logs is None else options.max_logs
        run = cls(path, campaign, str(file), logs, options, max_logs, log_format, lock_fd=held)
        run.stopping = stopping
        run.notices += recording_notices(campaign, logs, n)
        resolved = yaml.safe_dump(campaign.model_dump(mode="json"), sort_keys=False)
        clear_previous(run.dir)
        atomic_write_text(run.dir / RESOLVED, resolved)
        atomic_write_text(run.dir / MANIFEST, json.dumps(run._manifest(), indent=1) + "\n")
        return run

    @classmethod
    def resume(
        cls, campaign: Campaign, file: str | Path, output: Path, options: Options = Options()
    ) -> Run:
        """The interrupted run in output, if it was started from this campaign."""
        if not (output / MANIFEST).exists():
            raise RunError(f"{output}: no run to resume (no {MANIFEST})")
        check_state_files(output)
        stopping = Stopping.of(campaign, options.selected)
        held = lock(output)
        try:
            manifest = state.checked_manifest(output, campaign, file, options)
            logs, max_logs = manifest["logs"], manifest.get("max_logs", MAX_LOGS)
            form = manifest.get("log_format", "foxglove")
            run = cls(output, campaign, str(file), logs, options, max_logs, form, lock_fd=held)
            run.stopping = stopping
            run._read_state()
        except DockctlError:
            os.close(held)  # refused: the directory is free again
            raise
        return run

    def _read_state(self) -> None:
        """The journalled rows and tracks of this run (parts and lines of any other skipped, a
        line cut off by a crash dropped, rows of batches that run again dropped), with a notice
        for each thing skipped or dropped."""
        owner = self._owner()
        cut = state.drop_cut_line(self.dir / TRACKS)
        self.notices += [cut] if cut else []
        self.notices += self.journal.read()
        self.tracks, skipped_tracks = state.read_lines(self.dir / TRACKS, owner)
        self.notices += skipped_tracks
        self.pending()  # so that the ledger counts only the cases that will not run again
        self._look()

    def _manifest(self) -> dict[str, Any]:
        out = {"campaign_sha256": self.hash, "logs": self.logs}
        if self.logs == "failures":
            out["max_logs"] = self.max_logs
        if self.log_format != "foxglove":  # the default's manifest as it always was
            out["log_format"] = self.log_format
        out["cases"] = self.case_count
        if self.selected is not None:
            out["selected"] = self.selected
        return out

    # --- running ----------------------------------------------------------------------------

    @property
    def case_count(self) -> int:
        """The cases of the run: those selected, or the campaign's (until it is answered)."""
        if self.stop_at is not None:
            return self.stop_at
        return len(self.selected) if self.selected is not None else case_count(self.campaign)

    @property
    def stop_at(self) -> int | None:
        """The cases after which monte_carlo.until was answered, once it has been."""
        return None if self.stopping is None else self.stopping.at

    def _look(self) -> None:
        """monte_carlo.until looks at the cases finished since it last did; the cases past
        its answer are discarded (runner.stopping)."""
        if self.stopping is not None and self.stopping.look(self.ledger) is not None:
            self.stopping.discard_past(self.dir, self.ledger, self.tracks)

    @property
    def plan(self) -> Plan:
        """What the cases run with: failed cases' logs come after (_log_failures)."""
        if self.logs != "all":
            return Plan(campaign=self.campaign, logs="none", log_dir=None, layout=self.layout)
        return self._logged_plan

    def pending(self) -> list[Batch]:
        """The batches still to run. The partition is the whole campaign's (so that numbers
        and batches do not depend on a selection); a batch counts as finished only when all
        its cases are: a partly journalled batch runs again whole (its rows are dropped), as
        after a crash."""
        batches = self.plan.batches(case_count(self.campaign))
        if self.selected is not None:
            keep = set(self.selected)
            batches = [[i for i in b if i in keep] for b in batches]
        if self.stop_at is not None:
            batches = [[i for i in b if i < self.stop_at] for b in batches]
        finished = self.ledger.needs_no_run(self.dir, self.options.retry_errors)
        todo = [b for b in batches if b and not finished[b].all()]
        for b in todo:
            self.ledger.drop(b)
            for i in b if self.tracks else ():
                self.tracks.pop(i, None)
        return todo

    def execute(
        self, on_batch: OnBatch | None = None, stop_requests: Callable[[], int] = lambda: 0
    ) -> bool:
        """Run the pending batches on the run's executor, each finished batch's rows fsynced to
        the journal; True when every case finished, False when the run was interrupted
        (KeyboardInterrupt, or stop_requests() above zero)."""
        with appending(self.dir / TRACKS) as tracks:
            record = functools.partial(self._record, tracks=tracks, then=on_batch)
            try:
                self._execute(self.plan, self.pending(), record, stop_requests, True)
                if self.logs == "failures":
                    record = functools.partial(record, then=None)  # counted already
                    self._log_failures(record, stop_requests)
            except KeyboardInterrupt:  # the cases that finished in the grace may be all
                self.interrupted = not self.complete or bool(self._logs_missing())
        return not self.interrupted

    def _logs_missing(self) -> list[int]:
        if self.logs != "failures":
            return []
        return logs_to_write(self.dir, self.ledger, self.max_logs)

    def _execute(self, plan: Plan, todo, record, stop_requests, first: bool) -> None:
        if plan.log_dir is not None:
            plan.log_dir.mkdir(exist_ok=True)
            plan = self.options.executor.plan_for(plan, self.dir, self.hash)
        meanwhile = preload if self.options.report and first else lambda: None
        enough = lambda: self.stop_at is not None  # noqa: E731 - never, without until
        calls = Calls(record, self.options.notify, stop_requests, meanwhile, enough)
        self.options.executor.execute(plan, todo, calls)

    def _log_failures(self, record, stop_requests) -> None:
        """--logs failures: the first max_logs failed cases by index run again, recorded."""
        todo = self._logs_missing()
        if not todo:
            return
        plan = self._logged_plan
        b = plan.batch_size(len(todo))
        batches = [todo[s : s + b] for s in range(0, len(todo), b)]
        self.options.notify(f"writing the logs of {len(todo)} failed cases")
        self._execute(plan, batches, record, stop_requests, False)

    @property
    def _logged_plan(self) -> Plan:
        logs = self.dir / LOGS
        return Plan(self.campaign, "all", logs, layout=self.layout, log_format=self.log_format)

    def _record(self, done: Done, tracks: IO[bytes], then: OnBatch | None) -> None:
        """A finished batch: logs returned by workers written, tracks journalled and fsynced,
        then its rows as a journal part (last: a row implies its track and log), then handed
        on. A log that cannot be written leaves its case's result standing (log_error); a
        journal that cannot be written ends the run (RunError, saying how to resume)."""
        rows = write_returned_logs(self.dir, self.layout, done) if done.logs else done.rows
        for case_id, why in log_errors(rows):
            self.options.notify(f"{case_id}: {why}; its result is kept")
        lines = []
        for i, track in done.tracks.items():
            self.tracks[i] = {k: v for k, v in track.items() if k != "seed"}
            lines.append(json.dumps({"index": i, "run": self.hash, **track}) + "\n")
        try:
            append_synced(tracks, "".join(lines).encode())
            self.journal.append(rows)
        except OSError as exc:
            raise RunError(
                f"{exc.filename or tracks.name}: cannot write ({exc.strerror}); the cases "
                f"journalled before are kept: free space, then dockctl run {self.file} -o "
                f"{self.dir} --resume"
            ) from None
        self._look()
        if then is not None:
            then(len(rows), int(np.count_nonzero(rows.column("success").to_numpy(False))))

    # --- the summary ------------------------------------------------------------------------

    @property
    def complete(self) -> bool:
        return self.finished == self.case_count

    def summary(self) -> dict[str, Any]:
        meta = {
            "name": self.campaign.name,
            "file": self.file,
            "seed": self.campaign.seed,
            "dockctl_version": __version__,
            "controllers": controller_versions(self.campaign),
            "case_count": self.case_count,
            "complete": self.complete,
        }
        if self.logs == "failures":  # which failed cases have a log: the first max_logs
            meta["max_logs"] = self.max_logs
            meta["logs_left_out"] = max(0, len(self.ledger.failed()) - self.max_logs)
        self.journal.merge()
        c = self.campaign
        table = Table(self.dir / TABLE)
        return build_summary(meta, table, list(c.sweep), c.expect, c.monte_carlo, c.analysis.sobol)

    def finish(self, report: bool | None = None) -> dict[str, Any]:
        """Write cases.parquet (the journal merged), summary.json, .md and (with the report
        option, unless report is False) report.html, marked incomplete if cases are missing;
        the lock is released. A
        KeyboardInterrupt while the report is drawn skips it (report_skipped): the summary
        stands, and `dockctl report DIR --write` draws it later."""
        summary = self.summary()
        self._tracks_in_order()
        table = Table(self.dir / TABLE)
        write_summary(self.dir, summary, table, self.dir / RESOLVED)
        if self.options.report if report is None else report:
            tracks = [self.tracks[i] for i in sorted(self.tracks)]
            detail = self.campaign.report.detail_cases
            try:
                write_report(self.dir, summary, table, tracks, self.dir / RESOLVED, detail)
            except KeyboardInterrupt:
                self.report_skipped = True
        self.close()
        return summary

    def _owner(self) -> state.Owner:
        return state.Owner.of(self.hash, Cases(self.campaign), self.selected)

    def _tracks_in_order(self) -> None:
        """tracks.jsonl, journalled as batches finished, rewritten in case order (this run's
        lines, the last of each case's): the same bytes at any -j and after a resume."""
        path, lines = self.dir / TRACKS, {}
        with contextlib.suppress(FileNotFoundError):
            state.read_lines(path, self._owner(), raw=lines)
            kept = sorted(i for i in lines if self.stop_at is None or i < self.stop_at)
            atomic_write(path, b"".join(lines[i] for i in kept))

    def close(self) -> None:
        """Release the directory's lock (finish does; so does the process's end)."""
        if self.lock_fd is not None:
            os.close(self.lock_fd)
            self.lock_fd = None

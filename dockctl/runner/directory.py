"""A run directory on disk: its files' names, made fresh (or unique) and locked for one writer,
proven writable before anything is simulated, and an earlier run's files cleared (--force)."""

from __future__ import annotations

import datetime as dt
import fcntl
import json
import os
import re
import stat
import tempfile
from pathlib import Path
from typing import IO

from dockctl.errors import DockctlError
from dockctl.fsutil import read_bounded
from dockctl.rundir import (
    LOCK,
    LOGS,
    MANIFEST,
    PARTS,
    REPORT,
    RESOLVED,
    SUMMARY_JSON,
    SUMMARY_MD,
    TABLE,
    TOKEN_FILE,
    TRACKS,
)

RUNS = Path("runs")  # where runs go without -o


class RunError(DockctlError):
    """A run directory that cannot be used as asked (exists, not writable, not resumable)."""


def fresh_dir(name: str, output: Path | None, force: bool) -> tuple[Path, int]:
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
    if force:
        check_state_files(output)
    held = lock(output)
    try:
        if any(p.name != LOCK for p in output.iterdir()):
            if not force:
                raise RunError(f"{output}: not empty; use --force to write into it")
            _an_earlier_run(output)
        probe_write(output)
    except (RunError, OSError) as exc:
        (output / LOCK).unlink(missing_ok=True)  # ours: refused, the directory is as it was
        os.close(held)
        if isinstance(exc, RunError):
            raise
        raise RunError(f"{output}: cannot write there ({exc.strerror})") from None
    return output, held


PREVIOUS = (MANIFEST, RESOLVED, TABLE, TRACKS, TOKEN_FILE, REPORT, SUMMARY_JSON, SUMMARY_MD)
# a case's log, one being written (the names dockctl gives them, cNNNN[_values].mcap with at
# least four digits), and the token that tells Dask workers they see the run's directory;
# a journal's part (NNNNNNNN.parquet): what --force may remove of an earlier run, and nothing
# else a user keeps beside it
CASE_LOG = re.compile(r"\.?c[0-9]{4,}(_[^/]*)?\.mcap(\.[^/]*\.tmp)?")
JOURNAL_PART = re.compile(r"[0-9]{8}\.parquet")
MANIFEST_BYTES = 10_000_000  # run.json: a selection of a million cases fits


def _an_earlier_run(directory: Path) -> None:
    """That directory holds an earlier dockctl run (its run.json says so), so that --force
    may replace that run's files; anything else is refused untouched."""
    try:
        manifest = json.loads(read_bounded(directory / MANIFEST, MANIFEST_BYTES))
        ours = isinstance(manifest, dict) and "campaign_sha256" in manifest
    except (OSError, ValueError):
        ours = False
    if not ours or (directory / MANIFEST).is_symlink():
        raise RunError(
            f"{directory}: not a dockctl run directory (no run.json of a run); --force "
            "replaces only an earlier run's files: name an empty or new -o DIR"
        )


def clear_previous(directory: Path) -> None:
    """The files of an earlier run in directory (--force), and only those: its logs too, so
    that none is taken for one of this run's (any other file of logs/ stays)."""
    for name in PREVIOUS:
        (directory / name).unlink(missing_ok=True)
    logs = directory / LOGS
    if logs.is_dir() and not logs.is_symlink():
        for p in list(logs.iterdir()):
            if CASE_LOG.fullmatch(p.name) or p.name == TOKEN_FILE:
                p.unlink(missing_ok=True)
    parts = directory / PARTS
    if parts.is_dir() and not parts.is_symlink():
        for p in list(parts.iterdir()):
            if JOURNAL_PART.fullmatch(p.name):
                p.unlink()


def check_state_files(directory: Path) -> None:
    """Every state file and folder of a run directory that exists is dockctl's kind: a regular
    file (logs/: a directory), never a symbolic link, so that nothing is written through it
    to another place. A RunError names the first that is not."""
    for name in (*PREVIOUS, LOCK, LOGS, PARTS):
        path = directory / name
        try:
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            continue
        wanted = stat.S_ISDIR if name in (LOGS, PARTS) else stat.S_ISREG
        if stat.S_ISLNK(mode) or not wanted(mode):
            what = "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file"
            if name in (LOGS, PARTS) and not stat.S_ISLNK(mode):
                what = "not a directory"
            raise RunError(
                f"{path}: is {what}; a run directory holds only the files dockctl writes "
                "(move it away, or name another -o DIR)"
            )


def lock(directory: Path) -> int:
    """An exclusive advisory lock on directory/LOCK, held by the returned descriptor for the
    run's lifetime (the process's, at most): a second dockctl writing there is refused."""
    try:
        fd = os.open(directory / LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
    except OSError as exc:
        raise RunError(f"{directory}: cannot write there ({exc.strerror})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise RunError(f"{directory}: another dockctl run is writing there") from None
    return fd


def appending(path: Path) -> IO[bytes]:
    """A state file opened to append to, unbuffered (nothing is left behind in a buffer if a
    write fails); never through a symbolic link."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o666)
    return os.fdopen(fd, "ab", buffering=0)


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
    """Write and remove a small file: a full or read-only disk shows before any simulation.
    The file is a new one of a name of its own (O_EXCL), so that nothing planted in the
    directory, a link above all, is written through."""
    fd, name = tempfile.mkstemp(dir=directory, prefix=".dockctl-write-test.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(b"x" * 65536)
            f.flush()
            os.fsync(f.fileno())
    finally:
        Path(name).unlink(missing_ok=True)


def refuse_overwriting(output: Path, inputs: list[Path], run_dirs: list[Path]) -> None:
    """An output path a command was asked to write (--junit, report -o, --extract-scenario)
    may be neither one of the command's inputs nor a file of a run directory it reads or
    writes; a RunError says which."""
    target = output.resolve()
    for path in inputs:
        if target == Path(path).resolve():
            raise RunError(f"{output}: is an input of this command; refused (name another file)")
    for directory in run_dirs:
        where = Path(directory).resolve()
        if target.parent == where and target.name in (*PREVIOUS, LOCK):
            own = True
        else:
            own = target.is_relative_to(where / LOGS)
        if own:
            raise RunError(
                f"{output}: is a file of the run in {directory}; refused (name a file outside "
                "the run's own files)"
            )

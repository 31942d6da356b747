"""A run directory on disk: its files' names, made fresh (or unique) and locked for one writer,
proven writable before anything is simulated, and an earlier run's files cleared (--force)."""

from __future__ import annotations

import datetime as dt
import fcntl
import os
from pathlib import Path

from dockctl.errors import DockctlError
from dockctl.run.batch import TOKEN_FILE

RESOLVED = "campaign.yaml"  # the resolved campaign, every default filled in
JOURNAL = "cases.jsonl"
TRACKS = "tracks.jsonl"  # plan-view tracks of the logged cases, for the report
MANIFEST = "run.json"
RUNS = Path("runs")  # where runs go without -o
LOCK = ".dockctl-lock"  # locked by the run writing a directory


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


def clear_previous(directory: Path) -> None:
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

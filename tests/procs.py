"""Processes seen through Linux's /proc, for the tests that kill dockctl or its workers."""

from __future__ import annotations

from pathlib import Path

HAS_PROC = Path("/proc/self/task").exists()


def children(pid: int) -> list[int]:
    """The processes that pid's threads forked."""
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found += [int(c) for c in (task / "children").read_text().split()]
        except OSError:  # the thread ended
            continue
    return found


def descendants(pid: int) -> list[int]:
    """Every process below pid."""
    found, stack = [], [pid]
    while stack:
        kids = children(stack.pop())
        found += kids
        stack += kids
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie is dead

"""`njit`: numba's compiler with its on-disk cache, for every compiled function of the core.

numba keys a cached function by the source of its own file only, while a compiled function
inlines what it calls from the other modules of this package (and freezes their constants).
So that an edit anywhere in the core recompiles everything that depends on it, the cache
stamp of every function compiled here is the hash of all the core's sources: this folder's
modules and dockctl.limits, the only module outside it the core reads. An edit anywhere else
in dockctl leaves the compiled core as it is. A plugin's cached hooks, which inline the
core's, are stamped by their own source and the core's.

Compiling the core takes about a minute, so the compiled core is kept by that hash rather
than by where the sources are, in dockctl-core-<hash> under NUMBA_CACHE_DIR if it is set,
else under the user's cache directory (XDG_CACHE_HOME, or ~/.cache): another checkout of the
same sources (a clean clone for CI, a worktree) loads it. The KEPT_VERSIONS most recently
used versions are kept. Where neither is writable, numba's own places
(the package's __pycache__, then its user-wide directory).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent
_SOURCES = [*sorted(_PACKAGE.glob("*.py")), _PACKAGE.parent.parent / "limits.py"]
KEPT_VERSIONS = 6  # compiled cores kept in the user's cache directory, the newest used


def _sources_stamp() -> str:
    h = hashlib.sha256()
    for p in _SOURCES:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def _core_dir(stamp: str) -> Path:
    """The directory of this version's compiled core."""
    root = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("XDG_CACHE_HOME")
    return Path(root or Path.home() / ".cache") / f"dockctl-core-{stamp[:20]}"


def _used(core: Path, new: bool) -> None:
    """Mark core as used now; when it is new, remove all but the KEPT_VERSIONS newest used."""
    with contextlib.suppress(OSError):
        os.utime(core)
        if new:
            versions = sorted(core.parent.glob("dockctl-core-*"), key=lambda p: p.stat().st_mtime)
            for old in versions[:-KEPT_VERSIONS]:
                shutil.rmtree(old, ignore_errors=True)


def _ours(py_file: str) -> bool:
    return Path(py_file).resolve().parent == _PACKAGE


def _version_locator(caching, stamp: str) -> type:
    """The compiled core by the hash of its sources (see the module's docstring)."""
    core = _core_dir(stamp)
    marked: list[bool] = []  # once a process

    class VersionLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno

        def get_cache_path(self):
            return str(core)

        def get_source_stamp(self):
            return stamp

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _ours(py_file):
                return None
            new = not core.is_dir()
            found = super().from_function(py_func, py_file)  # None if it cannot be written
            if found is not None and not marked:
                marked.append(True)
                _used(core, new)
            return found

    return VersionLocator


def _stamped(base: type, stamp: str, core: bool) -> type:
    """numba's own place (base), for the core's functions (core) stamped by the core's
    sources, or for anything else compiled in a dockctl process (a plugin's hooks) stamped by
    its own source and the core's: a plugin's hooks inline the core's (core.hooks.views) and
    name its modules, so they compile again with a new core rather than load code that reads
    records or modules it no longer has."""

    class Locator(base):
        def get_source_stamp(self):
            return stamp if core else (super().get_source_stamp(), stamp)

        @classmethod
        def from_function(cls, py_func, py_file):
            return super().from_function(py_func, py_file) if _ours(py_file) == core else None

    Locator.__name__ = f"Dockctl{'' if core else 'Dependent'}{base.__name__}"
    return Locator


def _install_cache_locators() -> None:
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    bases = [getattr(caching, n, None) for n in names]
    needed = ("CacheImpl", "_CacheLocator", "_SourceFileBackedLocatorMixin")
    if not (all(bases) and all(hasattr(caching, n) for n in needed)):
        return  # another numba: its own locators, stamped by each file alone
    stamp = _sources_stamp()
    caching.CacheImpl._locator_classes[:0] = [
        _version_locator(caching, stamp),
        *(_stamped(b, stamp, core=True) for b in bases[1:]),
        *(_stamped(b, stamp, core=False) for b in bases),
    ]


_install_cache_locators()


def njit(fn):
    """fn compiled by numba in nopython mode (no fastmath), cached on disk."""
    return numba.njit(cache=True)(fn)

"""`njit`: numba's compiler with its on-disk cache, for every compiled function of the core.

numba keys a cached function by the source of its own file only, while a compiled function
inlines what it calls from the other modules of this package (and freezes their constants).
So that an edit anywhere in the core recompiles everything that depends on it, the cache
stamp of every function compiled here is the hash of all the core's sources.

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
_SOURCES = sorted(_PACKAGE.glob("*.py"))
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


def _install_cache_locators() -> None:
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    stamp = _sources_stamp()
    core = _core_dir(stamp)
    marked: list[bool] = []  # once a process

    def ours(py_file: str) -> bool:
        return Path(py_file).resolve().parent == _PACKAGE

    class VersionLocator(caching._SourceFileBackedLocatorMixin, caching._CacheLocator):
        """The compiled core by the hash of its sources (see the module's docstring)."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno

        def get_cache_path(self):
            return str(core)

        def get_source_stamp(self):
            return stamp

        @classmethod
        def from_function(cls, py_func, py_file):
            if not ours(py_file):
                return None
            new = not core.is_dir()
            found = super().from_function(py_func, py_file)  # None if it cannot be written
            if found is not None and not marked:
                marked.append(True)
                _used(core, new)
            return found

    def fallback(base: type) -> type:
        class Locator(base):
            def get_source_stamp(self):
                return stamp

            @classmethod
            def from_function(cls, py_func, py_file):
                return super().from_function(py_func, py_file) if ours(py_file) else None

        Locator.__name__ = f"Dockctl{base.__name__}"
        return Locator

    names = ("InTreeCacheLocator", "UserWideCacheLocator")
    bases = [getattr(caching, n, None) for n in names]
    needed = ("CacheImpl", "_CacheLocator", "_SourceFileBackedLocatorMixin")
    if all(bases) and all(hasattr(caching, n) for n in needed):
        caching.CacheImpl._locator_classes[:0] = [VersionLocator] + [fallback(b) for b in bases]


_install_cache_locators()


def njit(fn):
    """fn compiled by numba in nopython mode (no fastmath), cached on disk."""
    return numba.njit(cache=True)(fn)

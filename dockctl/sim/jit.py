"""`njit`: numba's compiler with its on-disk cache, for every compiled function of the core.

numba keys a cached function by the source of its own file only, while a compiled function
inlines what it calls from the other modules of this package (and freezes their constants).
So that an edit anywhere in the core recompiles everything that depends on it, the cache
stamp of every function compiled here is the hash of all the core's sources. The cache
files live where numba would put them: NUMBA_CACHE_DIR if set, else the package's
__pycache__, else (not writable) the user's cache directory.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent
_SOURCES = sorted(_PACKAGE.glob("*.py")) + [_PACKAGE.parent / "vehicle.py"]


def _sources_stamp() -> str:
    h = hashlib.sha256()
    for p in _SOURCES:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def _install_cache_locators() -> None:
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba is a dependency
        return
    stamp = _sources_stamp()

    def _ours(base: type) -> type:
        class Locator(base):
            def get_source_stamp(self):
                return stamp

            @classmethod
            def from_function(cls, py_func, py_file):
                if Path(py_file).resolve().parent != _PACKAGE:
                    return None
                return super().from_function(py_func, py_file)

        Locator.__name__ = f"Dockctl{base.__name__}"
        return Locator

    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    bases = [getattr(caching, n, None) for n in names]
    if all(bases) and hasattr(caching, "CacheImpl"):
        caching.CacheImpl._locator_classes[:0] = [_ours(b) for b in bases]


_install_cache_locators()


def njit(fn):
    """fn compiled by numba in nopython mode (no fastmath), cached on disk."""
    return numba.njit(cache=True)(fn)

"""A plugin controller where its cases run (docs/controllers.md): its hooks loaded once a
process, compiled (numba cfuncs) or plain Python (behind ctypes callbacks, at Python's
speed). Its constants are packed by sim.nominal.pack_plugin."""

from __future__ import annotations

import contextlib
import ctypes
import functools
import importlib
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dockctl.campaign import controllers
from dockctl.sim.core.hooks import LAW, NO_HOOKS, RULE, Hooks, PluginError, addresses
from dockctl.sim.core.layout import MAX_PARAMS, MAX_STATE, N_NOMINAL, N_OBS

HOOK_NAMES = ("step1", "step2", "switch", "abort")


class PythonController:
    """A plain-Python controller: override the hooks it provides. Each is given numpy views
    of obs (sim.core.hooks.OBS), params (its model's fields in order), nominal
    (sim.core.hooks.NOMINAL) and state (its own, zero at a case's start: keep every state
    there, never in self, so that a case depends on its inputs alone). A law returns the
    demand (tau_u, tau_w, tau_p, tau_r); a rule returns a bool (an abort rule may return a
    reason, sim.core.hooks.ABORT_CODES)."""

    def step1(self, obs, params, nominal, state):
        return (0.0, 0.0, 0.0, 0.0)

    def step2(self, obs, params, nominal, state):
        return (0.0, 0.0, 0.0, 0.0)

    def switch(self, obs, params, nominal, state) -> bool:
        return True

    def abort(self, obs, params, nominal, state) -> bool:
        return False


class LoadError(Exception):
    """A controller whose hooks cannot be used: the message says which and where."""


@dataclass
class Loaded:
    """A controller's hooks as the core takes them, and (plain Python) the last failure."""

    fns: tuple  # each with its C address, and .ctypes to call it from Python
    python: bool = False
    failure: list[str] = field(default_factory=list)
    interrupted: bool = False  # a Ctrl-C in a plain-Python hook, which a callback cannot raise

    @functools.cached_property
    def addresses(self) -> np.ndarray:
        """The hooks as the loop takes them, made once a process."""
        return addresses(self.fns)


@functools.cache
def load(name: str) -> Loaded:
    """The hooks of the controller of that name, once a process."""
    c = controllers.get(name)
    module, _, attr = c.hooks.partition(":")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - its own problem (sys.exit too), named
        why = f"{type(exc).__name__}: {exc}" if isinstance(exc, SystemExit) else str(exc)
        raise LoadError(f"controller {name!r}: cannot load its hooks {c.hooks}: {why}") from exc
    if isinstance(obj, Hooks):
        return Loaded(tuple(_compiled(name, obj, i) for i in range(4)))
    if isinstance(obj, type) and issubclass(obj, PythonController):
        return _python(obj())
    raise LoadError(
        f"controller {name!r}: {c.hooks} is a {type(obj).__name__}, not a Hooks of cfuncs "
        "or a PythonController subclass"
    )


def _compiled(name: str, hooks: Hooks, i: int) -> Any:
    fn = getattr(hooks, HOOK_NAMES[i])
    if fn is None:
        return NO_HOOKS[i]
    want = LAW if i < 2 else RULE
    sig = getattr(fn, "_sig", None)
    if sig is None or not hasattr(fn, "address"):
        raise LoadError(f"controller {name!r}: its {HOOK_NAMES[i]} is not a numba cfunc")
    if sig != want:
        raise LoadError(f"controller {name!r}: its {HOOK_NAMES[i]} is a cfunc of {sig}, not {want}")
    return fn


_P = ctypes.POINTER(ctypes.c_double)
_LAW_C = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P, _P, _P, _P)
_RULE_C = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P, _P, _P)
_SIZES = (N_OBS, MAX_PARAMS, N_NOMINAL, MAX_STATE)


class _Callback:
    """A ctypes callback with the address the loop calls it by (as a cfunc has)."""

    def __init__(self, callback: Any):
        self.callback = callback
        self.address = ctypes.cast(callback, ctypes.c_void_p).value

    def ctypes(self, *ptrs: Any) -> int:
        return self.callback(*ptrs)


def _python(ctl: PythonController) -> Loaded:
    """A plain-Python controller's methods behind ctypes callbacks: each gets numpy views of
    the core's arrays (one a pointer, kept while its case runs); an exception or a demand of
    another shape is the hook's failure (-1), its message kept for the case's error row."""
    loaded = Loaded((), python=True)
    views: dict[int, np.ndarray] = {}

    def arrays(*ptrs: Any) -> list[np.ndarray]:
        out = []
        for ptr, n in zip(ptrs, _SIZES, strict=False):
            addr = ctypes.addressof(ptr.contents)
            v = views.get(addr)
            if v is None or len(v) != n:
                if len(views) > 64:
                    views.clear()  # the arrays of earlier cases
                v = views[addr] = np.ctypeslib.as_array(ptr, shape=(n,))
            out.append(v)
        return out

    def guarded(hook: Callable[..., int]) -> Callable[..., int]:
        def call(*ptrs: Any) -> int:
            try:
                return hook(*ptrs)
            except KeyboardInterrupt:  # ends the case, and reported raises it again
                loaded.interrupted = True
                return -1
            except Exception:  # noqa: BLE001 - the case is the error, not the process
                loaded.failure[:] = [traceback.format_exc(limit=-1).strip().splitlines()[-1]]
                return -1

        return call

    def law(method: Callable) -> Any:
        def call(obs, params, nominal, state, tau) -> int:
            out = np.asarray(method(*arrays(obs, params, nominal, state)), dtype=float)
            if out.shape != (4,):
                raise ValueError(
                    f"returned shape {out.shape}, not (4,) (tau_u, tau_w, tau_p, tau_r)"
                )
            np.ctypeslib.as_array(tau, shape=(4,))[:] = out
            return 0

        return _LAW_C(guarded(call))

    def rule(method: Callable, reasons: bool = False) -> Any:
        def call(*ptrs: Any) -> int:
            answer = method(*arrays(*ptrs))
            return answer if reasons and type(answer) is int else 1 if answer else 0

        return _RULE_C(guarded(call))

    callbacks = [law(ctl.step1), law(ctl.step2), rule(ctl.switch), rule(ctl.abort, True)]
    loaded.fns = tuple(_Callback(cb) for cb in callbacks)
    return loaded


@contextlib.contextmanager
def reported(loaded: Loaded) -> Iterator[None]:
    """A PluginError raised inside, with the plain-Python hook's own exception, if any; the
    KeyboardInterrupt a plain-Python hook was given, as itself (an interruption, not the
    case's error)."""
    loaded.failure.clear()
    loaded.interrupted = False
    try:
        yield
    except PluginError as exc:
        if loaded.interrupted:
            raise KeyboardInterrupt from None
        if loaded.failure:
            raise PluginError(exc.hook, exc.status, exc.t, loaded.failure[0]) from None
        raise

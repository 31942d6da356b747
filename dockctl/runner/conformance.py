"""A controller plugin's conformance (docs/controllers.md): what `dockctl check-controller`
checks, and the part of it (`preflight`) that `dockctl run` checks before any case runs.

1. its declaration loads, with parameters of numbers and a state within the core's arrays;
2. its hooks load: numba cfuncs of sim.core.hooks.LAW and RULE, or a PythonController;
3. its sources read nothing they are not given: no import of dockctl beyond
   dockctl.controller, nor of what reaches into other objects (gc, inspect, ctypes, frames);
4. each hook, on a probe observation, returns what the interface says (a finite demand of
   four, a rule 0 or 1, an abort rule's reason up to 4) without raising;
5. determinism: the smoke cases twice give the same bits;
6. the smoke cases' outcomes, and the time per step against the paper's laws.
"""

from __future__ import annotations

import ast
import contextlib
import ctypes
import functools
import importlib
import importlib.util
import inspect
import math
import multiprocessing as mp
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dockctl.campaign import controllers
from dockctl.campaign.scenario import Scenario

LAW_CALLS = 3  # calls of each law law_time takes the best of
PROBE_S = 30.0  # a plugin's probe (checks 1 to 4, and the time of its laws) ends by then [s]
ALLOWED = ("dockctl.controller",)  # the only part of dockctl a plugin's sources may import
UNITS = "(tau_u [N], tau_w [N], tau_p [N m], tau_r [N m])"
REACHING = {"gc", "inspect", "ctypes", "sys._getframe", "traceback.walk_stack"}
SMOKE = [  # smoke.yaml's cases: step 2 alone, from four offsets under pixel noise
    {"steps": "docking", "start": {"x": x, "y": y, "heading_deg": 0.0}}
    for x in (-0.4, 0.4)
    for y in (-0.3, 0.3)
]


@dataclass
class Check:
    name: str
    ok: bool
    said: str


def preflight(name: str) -> list[str]:
    """The problems that refuse a plugin before any case runs (checks 1 to 4), each located
    in the plugin's sources where it can be."""
    return [k.said for k in _probed(name)[0] if not k.ok]


def law_time(name: str) -> float:
    """A plugin's slower law's time a call [s], measured on the probe (the best of
    LAW_CALLS, after a first call that may compile or warm a cache); 0 for a built-in,
    whose hooks are not called (that would load the core in the process that runs the
    campaign)."""
    ctl = controllers.controllers().get(name)
    return 0.0 if ctl is None or ctl.builtin else _probed(name)[1]


@functools.cache
def _probed(name: str) -> tuple[tuple[Check, ...], float]:
    """Checks 1 to 4 and law_time's measure; a plugin's in a child process forked for them,
    so that a hook that loops or crashes its process is the plugin's failed check, said,
    rather than a dockctl that hangs (a compiled loop ignores Ctrl-C) or dies with it."""
    ctl = controllers.controllers().get(name)
    if ctl is None or ctl.builtin or "fork" not in mp.get_all_start_methods():
        return _measured(name)
    ctx = mp.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_probe_child, args=(name, send, os.getpid()), daemon=True)
    child.start()
    send.close()
    deadline = time.monotonic() + PROBE_S
    try:
        while time.monotonic() < deadline:
            if receive.poll(0.05):
                with contextlib.suppress(EOFError):  # EOF: it died before it answered
                    return receive.recv()
                child.join(PROBE_S)
            if not child.is_alive():
                code = child.exitcode or 0
                how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
                why = f"its hooks ended the probe's process ({how}): a crash in a hook?"
                return (Check("probe", False, why),), 0.0
        why = f"its hooks did not return within {PROBE_S:g} s on the probe (a loop?)"
        return (Check("probe", False, why),), 0.0
    finally:
        if child.is_alive():
            child.kill()
        child.join()


def _probe_child(name: str, send: Any, parent: int) -> None:
    from dockctl.child import as_child

    as_child(parent)  # the parent stops it
    send.send(_measured(name))


def _measured(name: str) -> tuple[tuple[Check, ...], float]:
    """Checks 1 to 4 in this process, and, when they pass, a plugin's law time."""
    checks = tuple(_static(name))
    ctl = controllers.controllers().get(name)
    passed = all(k.ok for k in checks) and ctl is not None and not ctl.builtin
    return checks, _timed(ctl) if passed else 0.0


def _timed(ctl: controllers.Controller) -> float:
    from dockctl.sim import plugins

    loaded = plugins.load(ctl.name)
    slowest = 0.0
    for i in (0, 1):
        arrays = probe_arrays(ctl)
        ptrs = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (*arrays, np.zeros(4))]
        best = math.inf
        for _ in range(LAW_CALLS + 1):
            t0 = time.perf_counter()
            loaded.fns[i].ctypes(*ptrs)
            best = min(best, time.perf_counter() - t0)
        slowest = max(slowest, best)
    return slowest


def check(name: str, smoke_time_limit_s: float = 40.0) -> list[Check]:
    """Every check, in order; the dynamic ones only when the static ones pass."""
    out = list(_probed(name)[0])
    if all(k.ok for k in out):
        out += _dynamic(name, smoke_time_limit_s)
    return out


def _static(name: str) -> list[Check]:
    from dockctl.sim import plugins

    ctl = controllers.controllers().get(name)
    if ctl is None:
        return [Check("declaration", False, controllers.variant_problem(name))]
    if ctl.problem:
        return [Check("declaration", False, f"{name} of {ctl.package}: {ctl.problem}")]
    out = [
        Check("declaration", True, f"{name} of {ctl.package} {ctl.version}: {_params_said(ctl)}")
    ]
    try:
        loaded = plugins.load(name)
    except plugins.LoadError as exc:
        return [*out, Check("hooks", False, str(exc))]
    kind = "plain Python" if loaded.python else "compiled (numba cfuncs)"
    out.append(Check("hooks", True, f"{ctl.hooks}: {kind}"))
    reads = [] if ctl.builtin else _reads_beyond(ctl)
    imported = "its sources import only dockctl.controller of dockctl"
    if ctl.builtin:  # its sources are the core's own laws
        imported = (
            "its hooks read records over their four arrays only (dockctl/sim/core/builtin.py)"
        )
    out.append(Check("no truth", not reads, "; ".join(reads) or imported))
    out += _probe(ctl)
    return out


def _params_said(ctl: controllers.Controller) -> str:
    if ctl.builtin:
        return "its parameters: the scenario's control, predock and docking sections"
    if ctl.params is None:
        return "no parameters"
    n, fields = len(controllers.flat(ctl.params())), ", ".join(ctl.params.model_fields)
    return f"{n} parameters ({fields}), state of {ctl.state_size}"


def _sources(ctl: controllers.Controller) -> list[Path]:
    """The files of the hooks' module and of the modules of its package it imports, in turn."""
    module = ctl.hooks.partition(":")[0]
    root = module.split(".")[0]
    todo, seen, files = [module], set(), []
    while todo:
        name = todo.pop()
        spec = importlib.util.find_spec(name) if name not in seen else None
        seen.add(name)
        if spec is None or not spec.origin or not spec.origin.endswith(".py"):
            continue
        files.append(Path(spec.origin))
        for node in ast.walk(ast.parse(Path(spec.origin).read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(root):
                todo += [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                todo += [a.name for a in node.names if a.name.startswith(root)]
    return files


def _reads_beyond(ctl: controllers.Controller) -> list[str]:
    """Each import, in the plugin's sources, of what could reach beyond the hooks' arrays."""
    out = []
    for f in _sources(ctl):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                names = [f"{node.value.id}.{node.attr}"] if node.attr == "_getframe" else []
            for n in names:
                if _reaching(n):
                    out.append(f"{f}:{node.lineno}: {n}: a controller is given its arrays only")
                    break
    return out


def _reaching(name: str) -> bool:
    if name == "dockctl" or name.startswith("dockctl."):
        return not any(name == a or name.startswith(a + ".") for a in ALLOWED)
    return name.split(".")[0] in {"gc", "inspect", "ctypes"} or name in REACHING


def probe_arrays(ctl: controllers.Controller) -> list[np.ndarray]:
    """obs, params, nominal, state of a probe: 10 m short of the DP point, level, in a
    0.2 m/s current, the platform seen 1 m below; its defaults; the nominal HOME-I."""
    from dockctl.sim.core.hooks import OBS
    from dockctl.sim.core.layout import MAX_STATE
    from dockctl.sim.pack import pack

    rec = pack([Scenario(control={"variant": ctl.name})])[0]
    values = {"t": 0.0, "dt": 0.1, "phase": 1.0, "first": 1.0, "x": -10.0, "z": 20.0}
    values |= {"x_dp": 0.0, "y_dp": 0.0, "z_dp": 20.0, "z_platform": 21.0, "v_wx": 0.2}
    values |= {"eps": 10.0, "seen": 1.0, "e_w": 0.0}
    obs = np.array([values.get(n, 0.0) for n, _, _ in OBS])
    return [obs, rec["ctl_params"].copy(), rec["ctl_nominal"].copy(), np.zeros(MAX_STATE)]


def _probe(ctl: controllers.Controller) -> list[Check]:
    """Each hook on the probe, called as the core calls it."""
    from dockctl.sim import plugins
    from dockctl.sim.core.hooks import ABORT_CODES

    loaded = plugins.load(ctl.name)
    out = []
    for i, hook in enumerate(plugins.HOOK_NAMES):
        arrays = probe_arrays(ctl)
        tau = np.full(4, np.nan)
        ptrs = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (*arrays, tau)]
        call = loaded.fns[i].ctypes
        loaded.failure.clear()
        status = call(*ptrs) if i < 2 else call(*ptrs[:4])
        where = _where(ctl, loaded, i)
        if status < 0 or status > (1, 1, 1, len(ABORT_CODES) - 1)[i]:
            why = loaded.failure[0] if loaded.failure else f"returned {status}"
            out.append(Check(hook, False, f"{where}{hook}: {why}"))
        elif i < 2 and not np.isfinite(tau).all():
            out.append(
                Check(
                    hook,
                    False,
                    f"{where}{hook}: a demand of {tau}, not four finite numbers {UNITS}",
                )
            )
        else:
            said = f"tau = {np.array2string(tau, precision=3)}" if i < 2 else f"answers {status}"
            out.append(Check(hook, True, f"{hook} on the probe: {said}"))
    return out


def _where(ctl: controllers.Controller, loaded: Any, i: int) -> str:
    """The hook's source file and line, for a message ("" where it has none)."""
    from dockctl.sim import plugins

    module, _, attr = ctl.hooks.partition(":")
    obj = getattr(sys.modules.get(module), attr, None)
    name = plugins.HOOK_NAMES[i]
    fn = getattr(obj, name, None)
    fn = getattr(fn, "_pyfunc", fn)
    try:
        return f"{inspect.getsourcefile(fn)}:{inspect.getsourcelines(fn)[1]}: "
    except (TypeError, OSError):
        return ""


def _dynamic(name: str, time_limit_s: float) -> list[Check]:
    from dockctl.sim.mission import simulate

    scenarios = [
        Scenario(
            **case,
            control={"variant": name},
            time_limit_s=time_limit_s,
            camera={"pixel_noise_px": 0.5},
        )
        for case in SMOKE
    ]
    seeds = list(range(7, 7 + len(scenarios)))
    out = []
    try:
        first, second = simulate(scenarios, seeds), simulate(scenarios, seeds)
    except Exception as exc:  # noqa: BLE001 - the plugin's failure, reported as a check
        return [Check("smoke", False, f"a smoke case raised {type(exc).__name__}: {exc}")]
    same = all(_bits(a) == _bits(b) for a, b in zip(first, second, strict=True))
    out.append(
        Check(
            "determinism",
            same,
            "the smoke cases twice: the same bits"
            if same
            else "the smoke cases twice gave different numbers",
        )
    )
    outcomes = [r.outcome for r in first]
    docked = sum(r.success for r in first)
    out.append(
        Check("smoke", True, f"{docked} of {len(first)} smoke cases docked ({', '.join(outcomes)})")
    )
    out.append(Check("time per step", True, _time_per_step(name)))
    return out


def _bits(r: Any) -> bytes:
    return (
        np.asarray([r.end_time_s, r.energy_j, *r.final_state], dtype=float).tobytes()
        + r.outcome.encode()
    )


def _time_per_step(name: str) -> str:
    from dockctl.sim.mission import simulate

    def per_step(variant: str) -> float:
        s = Scenario(control={"variant": variant}, time_limit_s=30.0)
        simulate([s], [1])  # compiled or loaded once
        t0 = time.perf_counter()
        results = simulate([s] * 3, [1, 2, 3])
        steps = sum(round(r.end_time_s / s.dt) for r in results)
        return (time.perf_counter() - t0) / max(steps, 1)

    own, paper = per_step(name), per_step("paper")
    return f"{1e6 * own:.1f} us a step ({own / paper:.1f} x the paper's laws' {1e6 * paper:.1f} us)"

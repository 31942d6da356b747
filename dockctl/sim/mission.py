"""The two-step mission (model.md sec. 7) from Python: the core's entry points, one case at a time.

`simulate(scenarios, seeds, record)` is the entry point: it packs each scenario's constants
once (sim.pack), then runs each case on its own through the compiled loop (sim.core.loop)
with its controller's hooks (sim.plugins), so that a case's result depends only on its
scenario and its seed. Measurement noise is drawn in chunks of NOISE_CHUNK steps between
calls of the loop (sim.navigation); a case without noise runs in one call. With record, each
step due at the record rate writes one row of CHANNELS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dockctl.campaign.scenario import Scenario
from dockctl.limits import THRUSTER_NAMES
from dockctl.sim import plugins, waves
from dockctl.sim.core import loop
from dockctl.sim.core.channels import CHANNEL_NAMES, CHANNELS
from dockctl.sim.core.hooks import CAMERA_HOOK, HOOKS, PluginError
from dockctl.sim.core.layout import (
    DOCKING,
    DONE,
    NOISE_CHUNK,
    SIGNALS,
    STATE,
    VARIANTS,
)
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.navigation import Noise
from dockctl.sim.pack import pack
from dockctl.sim.result import (
    OUTCOMES,
    SUCCESS_OUTCOMES,
    CaseResult,
    Saturation,
    margins,
)

N_CHANNELS = len(CHANNELS)
BUILTIN = {code: name for name, code in VARIANTS.items()}


def simulate(
    scenarios: Sequence[Scenario], seeds: Sequence[int] | None = None, record: bool = False
) -> list[CaseResult]:
    """Simulate missions, one CaseResult per scenario, in order.

    seeds drive the measurement noise (default: the case index). With record, every channel
    of CHANNELS is kept at each scenario's record rate.
    """
    seeds = range(len(scenarios)) if seeds is None else seeds
    consts = pack(scenarios)
    return [
        simulate_variant(c, seed, record, s.control.variant)
        for c, seed, s in zip(consts, seeds, scenarios, strict=True)
    ]


def simulate_packed(consts: np.ndarray, seeds: Sequence[int], record: bool) -> list[CaseResult]:
    """simulate() for constants already packed (sim.pack)."""
    return [simulate_case(c, seed, record) for c, seed in zip(consts, seeds, strict=True)]


def simulate_case(
    c: np.void, seed: int, record: bool = False, hooks: np.ndarray | None = None
) -> CaseResult:
    """One mission from its packed constants c and its seed; hooks: its controller's
    addresses (sim.core.hooks, sim.plugins.Loaded), those of its built-in variant by default."""
    if hooks is None:
        hooks = plugins.load(BUILTIN[int(c["variant"])]).addresses
    cs, ss, sigs = np.array([c]), np.zeros(1, STATE), np.zeros(1, SIGNALS)
    frames: list = []
    rows = fly(cs, ss, sigs, seed, record, hooks, frames=frames)
    r = _result(cs, ss, rows)
    r.frames = frames if record and c["cam_rendered"] else None
    return r


def fly(
    cs: np.ndarray,
    ss: np.ndarray,
    sigs: np.ndarray,
    seed: int,
    record: bool,
    hooks: np.ndarray,
    plan: tuple | None = None,
    frames: list | None = None,
) -> np.ndarray | None:
    """One mission on one-record arrays (a case's constants, a zero state and signals: views
    into a batch's arrays will do), its end in ss[0]; its recorded rows, with record; plan:
    its noise plan (sim.navigation.noise_plans), where a batch made them at once; frames:
    where a rendered camera's kept frames go (vision.frames.Frame), with record. A hook
    that fails raises PluginError."""
    c, s = cs[0], ss[0]
    noise = Noise(c, seed, plan)
    s["heading_bias"] = noise.heading_bias()
    s["first_fix"] = noise.first_fix()
    s["cur_dev"] = noise.current_start()
    s["occluded"] = noise.occluded()
    if c["wave_n"]:
        s["wave"] = waves.components(c, seed)
    camera = None
    if c["cam_rendered"]:
        from dockctl.vision.frames import CameraHook  # OpenCV only where a case renders

        camera = CameraHook(c, seed, record and frames is not None, s["occluded"])
        hooks = np.append(hooks, camera.address)
    loop.start(cs, ss)
    n_rows = int(c["n_steps"]) // int(c["record_every"]) + 2 if record else 0
    rec = np.zeros((n_rows, N_CHANNELS))
    n_steps = int(c["n_steps"])
    if not noise.any:
        none = noise.NONE_NAV
        loop.steps(cs, ss, sigs, none, noise.NONE_PIXELS, none, none, n_steps, rec, hooks)
    while s["phase"] != DONE:
        chunk = int(s["k"]) // NOISE_CHUNK
        k_end = min((chunk + 1) * NOISE_CHUNK, n_steps)
        rows = k_end - chunk * NOISE_CHUNK  # the steps of the chunk the mission can reach
        sees = s["phase"] == DOCKING or loop.may_switch_within(cs, ss, k_end - int(s["k"]))
        pixels = noise.pixels(chunk, rows) if sees else noise.NONE_PIXELS
        nav, current = noise.navigation(chunk, rows), noise.current(chunk, rows)
        fails = noise.fails(chunk, rows)
        loop.steps(cs, ss, sigs, nav, pixels, current, fails, k_end, rec, hooks)
    if camera is not None and frames is not None:
        frames += camera.frames
    if s["ctl_error"]:
        why = camera.failure if camera is not None and s["ctl_hook"] == CAMERA_HOOK else ""
        raise PluginError(HOOKS[s["ctl_hook"] - 1], int(s["ctl_error"]), float(s["end_t"]), why)
    return rec[: s["n_rec"]] if record else None


def simulate_variant(c: np.void, seed: int, record: bool, variant: str) -> CaseResult:
    """One case of that controller (simulate_case with its hooks); a hook that fails raises
    PluginError, with a plain-Python hook's own exception."""
    loaded = plugins.load(variant)
    with plugins.reported(loaded):
        return simulate_case(c, seed, record, loaded.addresses)


def fly_variant(
    cs: np.ndarray,
    ss: np.ndarray,
    sigs: np.ndarray,
    seed: int,
    variant: str,
    plan: tuple | None = None,
) -> None:
    """One case of that controller, unrecorded, on one-record arrays (fly, plan its noise
    plan): its end state in ss[0]; a hook that fails raises PluginError as simulate's does."""
    loaded = plugins.load(variant)
    with plugins.reported(loaded):
        fly(cs, ss, sigs, seed, False, loaded.addresses, plan)


def _result(cs: np.ndarray, ss: np.ndarray, rows: np.ndarray | None) -> CaseResult:
    """The result of the case whose constants and end state are the records of cs and ss."""
    c, s = cs[0], ss[0]
    name = OUTCOMES[s["outcome"]]
    r = CaseResult(
        outcome=name,
        success=name in SUCCESS_OUTCOMES,
        end_time_s=float(s["end_t"]),
        switch_time_s=_opt(s["switch_t"]),
        time_to_dock_s=_opt(s["td_t"]) if name == "docked" else None,
        landing_offset_m=_opt(s["td_offset"]),
        touchdown_speed_mps=_opt(s["td_speed"]),
        max_roll_rad=float(s["max_roll"]),
        max_pitch_rad=float(s["max_pitch"]),
        max_lateral_deviation_m=float(s["max_lat"]),
        energy_j=float(s["energy"]),
        attempts=int(s["attempts"]),
        saturation=_saturation(c, s),
        diverged_step=None if s["diverged_step"] < 0 else int(s["diverged_step"]),
        theta_true=c["theta_true"].copy(),
        theta_v_true=c["theta_v_true"].copy(),
        current_n=c["v_c_n"][:2].copy(),
        final_state=s["x"].copy(),
        trajectory=None
        if rows is None
        else {ch: rows[:, j].copy() for j, ch in enumerate(CHANNEL_NAMES)},
    )
    r.margins = {m: _opt(v[0]) for m, v in margins(cs, ss).items()}
    return r


def _saturation(c: np.void, s: np.void) -> dict[str, Saturation]:
    """Each axis's saturation and, with thrusters (model.md sec. 2.2), each thruster's."""
    n_ctl, dt = max(float(s["ctl_steps"]), 1.0), c["dt"]
    steps = [(a, s["sat_steps"][j], s["peak"][j]) for j, a in enumerate(ACTUATORS)]
    if c["thr_on"]:
        n = int(c["n_thr"])
        steps += [(THRUSTER_NAMES[j], s["thr_sat_steps"][j], s["thr_peak"][j]) for j in range(n)]
    return {
        name: Saturation(fraction=float(k / n_ctl), duration_s=float(k * dt), peak_command=float(p))
        for name, k, p in steps
    }


def _opt(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def warm() -> None:
    """Compile the core (or load it from numba's cache): a short mission of each kind."""
    s = Scenario(time_limit_s=0.05, camera={"pixel_noise_px": 0.5}, noise={"position_m": 0.01})
    simulate([s, s.model_copy(update={"steps": "docking"})], record=True)

"""The example controller's own tests, run with the package installed (pip install
examples/dockctl-los-pid): its laws on hand-made observations, the compiled hooks against
the plain functions, and one mission each way."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from dockctl_los_pid import COMPILED, PYTHON, Params, laws

from dockctl.controller import MAX_PARAMS, MAX_STATE, N_NOMINAL, N_OBS, index


def _arrays(**obs):
    o = np.zeros(N_OBS)
    for k, v in obs.items():
        o[index(k)] = v
    p = np.zeros(MAX_PARAMS)
    values = [float(getattr(Params(), f)) for f in Params.model_fields]
    p[: len(values)] = values
    n = np.ones(N_NOMINAL)  # unit masses and damping: the demand reads as accelerations
    return o, p, n, np.zeros(MAX_STATE)


def test_step1_heads_for_the_dp_point_and_surges_towards_it():
    o, p, n, x = _arrays(dt=0.1, first=1, x=-10.0, y=-10.0, z=20.0, z_dp=20.0, eps=14.1)
    tau = [0.0] * 4
    laws.step1(o, p, n, x, tau)
    assert tau[3] > 0  # the DP point is at 45 degrees, to starboard of north: turn right
    assert tau[0] > 0  # ahead of the beam: speed up
    assert tau[1] == 0.0 and tau[2] == 0.0  # at depth, level


def test_step2_descends_faster_when_higher_and_surges_the_platform_under_the_camera():
    tau_low, tau_high = [0.0] * 4, [0.0] * 4
    o, p, n, x = _arrays(z_dp=20.0, z_platform=21.0, e_u=-0.2, e_w=0.8)  # 0.2 m up
    laws.step2(o, p, n, x, tau_low)
    o[index("e_w")] = 0.0  # 1 m up
    laws.step2(o, p, n, x, tau_high)
    assert tau_high[1] > tau_low[1] > 0
    assert tau_low[0] > 0  # the platform is ahead (e_u < 0): forward


def test_the_switch_waits_for_the_heading_to_settle():
    o, p, n, x = _arrays(r=0.2)
    assert laws.switch(o, p, n, x) == 0
    o[index("r")] = 0.0
    assert laws.switch(o, p, n, x) == 1


def test_the_compiled_hooks_compute_the_plain_functions_numbers():
    rng = np.random.default_rng(1)
    P = ctypes.POINTER(ctypes.c_double)
    for _ in range(50):
        o, p, n, x = _arrays()
        o[:] = rng.normal(size=N_OBS)
        o[index("dt")] = 0.1
        for step, hook in ((laws.step1, laws.step1_hook), (laws.step2, laws.step2_hook)):
            x_py, x_c = np.zeros(MAX_STATE), np.zeros(MAX_STATE)
            tau_py, tau_c = [0.0] * 4, np.zeros(4)
            step(o, p, n, x_py, tau_py)
            args = [a.ctypes.data_as(P) for a in (o, p, n, x_c, tau_c)]
            assert hook.ctypes(*args) == 0
            assert list(tau_c) == tau_py and list(x_c) == list(x_py)  # the same bits


@pytest.mark.parametrize("declared", [COMPILED, PYTHON])
def test_a_mission_docks_in_a_current(declared):
    from dockctl.campaign.scenario import Scenario
    from dockctl.sim.mission import simulate

    s = Scenario(control={"variant": declared.name}, current={"speed": 0.2, "direction_deg": 150})
    [r] = simulate([s], [3])
    assert r.outcome == "docked"
    assert r.landing_offset_m < 0.05 and math.isfinite(r.energy_j)

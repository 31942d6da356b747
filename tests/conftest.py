"""Shared, expensive simulation runs (each simulated once per test session)."""

from __future__ import annotations

import os

# as the dockctl command does (dockctl/__main__.py), before numpy loads: the command line runs
# in this process in most tests, its worker processes forked from it
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dockctl.campaign.paths import with_overrides  # noqa: E402
from dockctl.campaign.scenario import Scenario  # noqa: E402
from dockctl.sim.mission import CaseResult, simulate  # noqa: E402

PAPER_PREDOCK = Scenario(
    steps="predock",
    predock_hold=True,
    time_limit_s=60.0,
    current={"speed": 0.4, "direction_deg": 150.0},
)
PAPER_DOCKING = Scenario(steps="docking", start={"x": 0.5, "y": 0.5, "heading_deg": 0.0})


def at(traj: dict[str, np.ndarray], name: str, t: float) -> float:
    """Value of a recorded channel at the first record at or after time t."""
    return float(traj[name][np.searchsorted(traj["t"], t - 1e-9)])


@pytest.fixture(scope="session")
def predock_run() -> CaseResult:
    [r] = simulate([PAPER_PREDOCK], record=True)
    return r


@pytest.fixture(scope="session")
def docking_ideal() -> CaseResult:
    [r] = simulate([with_overrides(PAPER_DOCKING, {"camera.enabled": False})], record=True)
    return r


@pytest.fixture(scope="session")
def docking_camera_runs() -> dict[str, CaseResult]:
    """The paper's step-2 run with the camera in the loop: noise-free, 0.5 px, 1 px, outer grid."""
    cams = {
        "clean": {},
        "noise_0.5": {"camera.pixel_noise_px": 0.5},
        "noise_1.0": {"camera.pixel_noise_px": 1.0},
        "outer_grid_no_dr": {"camera.pattern.nested_side_m": 0.0, "camera.dead_reckoning": False},
    }
    scenarios = [with_overrides(PAPER_DOCKING, c) for c in cams.values()]
    return dict(zip(cams, simulate(scenarios, seeds=[11, 12, 13, 14], record=True), strict=True))


WHOLE_MISSIONS = [
    Scenario(current={"speed": V, "direction_deg": d}, time_limit_s=120.0)
    for V in (0.0, 0.2, 0.4)
    for d in (30.0, -30.0, 150.0, -150.0, 90.0)
]


@pytest.fixture(scope="session")
def whole_missions() -> list[CaseResult]:
    return simulate(WHOLE_MISSIONS)

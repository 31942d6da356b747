"""Record the golden outputs that the simulation core is held to (tests/test_golden.py).

    .venv/bin/python tests/golden/record.py

Writes, for every shipped scenario, the case rows of the compiled core without the safety
envelope (the numpy core the goldens came from had none; tests/test_golden.py compares the
same way) to `<scenario>.json`, with the fields the goldens keep, and the trajectories of a
few cases at 5 Hz to `trajectories.npz`. Re-record only in a commit that says why the numbers
moved; tests/test_golden.py re-records two scenarios and checks that they reproduce.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT))  # run as a script from a checkout

from dockctl.campaign import Cases, load  # noqa: E402
from dockctl.campaign.paths import with_overrides  # noqa: E402
from dockctl.sim.mission import simulate  # noqa: E402
from dockctl.sim.row import case_row  # noqa: E402

SCENARIOS = ("current_sweep", "paper_predock", "paper_docking", "smoke", "monte_carlo")
NO_ENVELOPE = {"success.max_attitude_rad": None}  # the numpy core had none
# the fields of a case row that the goldens keep (they predate max_pitch_rad and log_error)
KEPT = (
    "diverged_step",
    "end_time_s",
    "error",
    "id",
    "landing_offset_m",
    "max_lateral_deviation_m",
    "max_roll_rad",
    "outcome",
    "params",
    "saturation",
    "seed",
    "success",
    "switch_time_s",
    "time_to_dock_s",
    "touchdown_speed_mps",
)
# (scenario, case index): a whole mission, both paper runs, a noisy landing, a Monte-Carlo
# mission with pixel noise and dispersed estimates
TRAJECTORIES = (
    ("current_sweep", 14),
    ("paper_predock", 6),
    ("paper_docking", 0),
    ("smoke", 1),
    ("monte_carlo", 3),
)
TRAJECTORY_RATE_HZ = 5.0


def simulated(
    name: str, change: dict = NO_ENVELOPE, indices: tuple[int, ...] | None = None
) -> tuple[list[dict], list, list]:
    """The case rows, results and scenarios of a shipped scenario's cases (those of indices
    if given), each with change."""
    cases = Cases(load(ROOT / "scenarios" / f"{name}.yaml").campaign)
    specs = list(cases) if indices is None else [cases[i] for i in indices]
    scenarios = [with_overrides(cases.scenario(c), change) for c in specs]
    results = simulate(scenarios, [c.seed for c in specs])
    rows = [
        case_row(c.id, cases.params(c, s), c.seed, r, None)
        for c, s, r in zip(specs, scenarios, results, strict=True)
    ]
    return rows, results, scenarios


def record(name: str, directory: Path = HERE) -> Path:
    """The golden file of one scenario, written to directory."""
    rows = [{k: r[k] for k in KEPT} for r in simulated(name)[0]]
    path = directory / f"{name}.json"
    path.write_text(json.dumps({"scenario": name, "cases": rows}, indent=0, sort_keys=True) + "\n")
    return path


def trajectory(name: str, index: int) -> dict[str, np.ndarray]:
    cases = Cases(load(ROOT / "scenarios" / f"{name}.yaml").campaign)
    c = cases[index]
    change = {"record_rate_hz": TRAJECTORY_RATE_HZ, **NO_ENVELOPE}
    [r] = simulate([with_overrides(cases.scenario(c), change)], [c.seed], record=True)
    return {f"{name}/{index}/{ch}": v for ch, v in r.trajectory.items()}


def main() -> None:
    for name in SCENARIOS:
        print(f"{name}: {len(json.loads(record(name).read_text())['cases'])} cases")
    arrays: dict[str, np.ndarray] = {}
    for name, index in TRAJECTORIES:
        arrays.update(trajectory(name, index))
    np.savez_compressed(HERE / "trajectories.npz", **arrays)
    print(f"trajectories: {len(TRAJECTORIES)} cases")


if __name__ == "__main__":
    main()

"""Record the golden outputs that the simulation core is held to (tests/test_golden.py).

    .venv/bin/python tests/golden/record.py

Writes, for every shipped scenario, the case rows of a default `dockctl run` (summary
numbers, as users get them) to `<scenario>.json`, and the trajectories of a few cases at
5 Hz to `trajectories.npz`. Re-record only in a commit that says why the numbers moved.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from dockctl.campaign import Cases, load
from dockctl.scenario import with_overrides
from dockctl.sim.mission import simulate

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SCENARIOS = ("current_sweep", "paper_predock", "paper_docking", "smoke", "monte_carlo")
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


def case_rows(name: str, out: Path) -> list[dict]:
    cmd = [sys.executable, "-m", "dockctl", "run", str(ROOT / "scenarios" / f"{name}.yaml")]
    subprocess.run([*cmd, "-o", str(out), "-j", "2"], stdout=subprocess.DEVNULL, check=False)
    rows = json.loads((out / "summary.json").read_text())["cases"]
    return [{k: v for k, v in r.items() if k != "log"} for r in rows]


def trajectory(name: str, index: int) -> dict[str, np.ndarray]:
    cases = Cases(load(ROOT / "scenarios" / f"{name}.yaml").campaign)
    c = cases[index]
    s = with_overrides(cases.scenario(c), {"record_rate_hz": TRAJECTORY_RATE_HZ})
    [r] = simulate([s], [c.seed], record=True)
    return {f"{name}/{index}/{ch}": v for ch, v in r.trajectory.items()}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENARIOS:
            rows = case_rows(name, Path(tmp) / name)
            text = json.dumps({"scenario": name, "cases": rows}, indent=0, sort_keys=True)
            (HERE / f"{name}.json").write_text(text + "\n")
            print(f"{name}: {len(rows)} cases")
    arrays: dict[str, np.ndarray] = {}
    for name, index in TRAJECTORIES:
        arrays.update(trajectory(name, index))
    np.savez_compressed(HERE / "trajectories.npz", **arrays)
    print(f"trajectories: {len(TRAJECTORIES)} cases")


if __name__ == "__main__":
    main()

"""The compiled core against the golden outputs of the numpy core it replaced (tests/golden/).

The numpy core had no safety envelope, so the comparison runs without it (a test below checks
what the envelope changes). Same outcomes, and numbers within 1e-6 relative, with two named
exceptions:
- the old core's running maxima (max roll, max lateral deviation) missed a case's final
  state unless another case of its batch was still running; the new value is then the final
  state's, which the recorded trajectory shows;
- cases that tumble in step 1 (the old core's `diverged`, or `missed_platform` after a roll
  past 90 degrees) are
  chaotic: past the tumble their trajectories depend on round-off, so they may end
  `diverged` or `missed_platform` on either core and their numbers are not compared. In
  monte_carlo.yaml 88 cases tumble; the numbers of 6 of them moved (c0116, c0325, c0629,
  c0733, c0771, c0890, all `missed_platform` on both cores).
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from golden.record import NO_ENVELOPE, record, simulated

from dockctl.campaign import Cases, load
from dockctl.campaign.paths import with_overrides
from dockctl.sim.core.channels import NAVIGATION_CHANNELS, SAMPLE_CHANNELS
from dockctl.sim.mission import simulate

THRUST_CHANNELS = [f"thrust_{j + 1}" for j in range(8)]

GOLDEN = Path(__file__).parent / "golden"
ROOT = GOLDEN.parent.parent
RTOL = 1e-6
ATOL = 1e-9  # for numbers that are zero up to round-off (landing offsets of 1e-4 m, ...)
SCENARIOS = ("current_sweep", "paper_predock", "paper_docking", "smoke", "monte_carlo")
MAXIMA = ("max_roll_rad", "max_lateral_deviation_m")
TUMBLE_OUTCOMES = {"diverged", "missed_platform"}


@functools.cache
def rows_now(name: str) -> tuple[list[dict], list, list]:
    """The recorder's own rows (so that re-recording reproduces the goldens), without the
    envelope; simulated once a session."""
    return simulated(name)


def _numbers(row: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in row.items():
        if isinstance(v, dict):
            out.update(_numbers(v, f"{prefix}{k}."))
        elif k not in ("log", "error"):
            out[f"{prefix}{k}"] = v
    return out


def _close(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL)
    return a == b


def differences(name: str, rows_of: dict | None = None) -> list[str]:
    """How the core's rows of a scenario differ from its golden file (beyond RTOL and the
    named exceptions); rows_of: the rows of a re-recorded file instead of the core's own."""
    golden = json.loads((GOLDEN / f"{name}.json").read_text())["cases"]
    rows, results, scenarios = rows_now(name)
    if rows_of is not None:
        rows = rows_of["cases"]
    assert len(rows) == len(golden)
    problems = []
    for old, new, r, s in zip(golden, rows, results, scenarios, strict=True):
        if tumbled(old):
            if new["outcome"] not in TUMBLE_OUTCOMES:
                problems.append(f"{new['id']}: tumbled, now {new['outcome']}")
            continue
        a, b = _numbers(old), _numbers(new)
        for key in a:
            if _close(a[key], b[key]):
                continue
            if key in MAXIMA and b[key] > a[key] and _is_final_maximum(key, r, s):
                continue
            problems.append(f"{new['id']}: {key} {a[key]!r} -> {b[key]!r}")
    return problems


def tumbled(row: dict) -> bool:
    """A step-1 tumble: diverged, or rolled over and fell onto the platform plane (a roll past
    90 degrees at touchdown in step 2 lands tilted, not missed)."""
    return row["outcome"] == "diverged" or (
        row["outcome"] == "missed_platform" and row["max_roll_rad"] > 0.5 * math.pi
    )


def _is_final_maximum(key: str, r, s) -> bool:
    """The new maximum is the final state's (which the old core missed)."""
    if key == "max_roll_rad":
        final = abs(r.final_state[3])
    else:  # the distance from the line from the start to the platform
        start = np.array([s.platform.x + s.start.x, s.platform.y + s.start.y])
        line = np.array([s.platform.x, s.platform.y]) - start
        rel = r.final_state[:2] - start
        final = abs(np.cross(rel, line / np.linalg.norm(line)))
    return math.isclose(getattr(r, key), final, rel_tol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
def test_case_rows_match_the_golden_outputs(name):
    assert differences(name) == []


@pytest.mark.parametrize("name", ["smoke", "paper_docking"])
def test_the_recorder_reproduces_the_goldens(name, tmp_path):
    again = json.loads(record(name, tmp_path).read_text())
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    assert [sorted(r) for r in again["cases"]] == [sorted(r) for r in golden["cases"]]
    assert differences(name, again) == []


def test_monte_carlo_has_the_named_tumbles():
    golden = json.loads((GOLDEN / "monte_carlo.json").read_text())["cases"]
    assert sum(tumbled(r) for r in golden) == 88


TRAJECTORIES = np.load(GOLDEN / "trajectories.npz")


@pytest.mark.parametrize(
    "name, index", sorted({tuple(k.split("/")[:2]) for k in TRAJECTORIES.files})
)
def test_trajectories_match_the_golden_outputs(name, index):
    cases = Cases(load(ROOT / "scenarios" / f"{name}.yaml").campaign)
    c = cases[int(index)]
    s = with_overrides(cases.scenario(c), {"record_rate_hz": 5.0, **NO_ENVELOPE})
    [r] = simulate([s], [c.seed], record=True)
    kept = [k.split("/")[2] for k in TRAJECTORIES.files if k.startswith(f"{name}/{index}/")]
    since = {"v_cx", "v_cy", "attempt", "abort_reason", *NAVIGATION_CHANNELS, *SAMPLE_CHANNELS}
    since |= set(THRUST_CHANNELS)
    assert set(r.trajectory) - set(kept) == since  # channels added since the goldens
    for ch in kept:
        new, old = r.trajectory[ch], TRAJECTORIES[f"{name}/{index}/{ch}"]
        assert new.shape == old.shape, ch
        scale = max(np.abs(old).max(), 1e-3)  # relative to the channel's range
        np.testing.assert_allclose(new, old, rtol=RTOL, atol=RTOL * scale, err_msg=ch)


@pytest.mark.slow
def test_the_envelope_ends_exactly_the_cases_that_leave_it():
    """With the default envelope (45 degrees), a case ends `tumbled` exactly when its roll or
    pitch would pass 45 degrees; every other case is unchanged. Every case that leaves is run
    again with the envelope, and every fourth of the others (what they would show is the
    same for each, and they are the most of the campaign's cost)."""
    free, _, _ = rows_now("monte_carlo")
    left = [max(a["max_roll_rad"], a["max_pitch_rad"]) > 0.785 for a in free]
    chosen = tuple(i for i, gone in enumerate(left) if gone or i % 4 == 0)
    enveloped, _, _ = simulated("monte_carlo", {}, chosen)
    tumbled = 0
    for i, b in zip(chosen, enveloped, strict=True):
        a = free[i]
        assert (b["outcome"] == "tumbled") == left[i], a["id"]
        if left[i]:
            tumbled += 1
            assert b["end_time_s"] <= a["end_time_s"] and not b["success"]
            assert max(b["max_roll_rad"], b["max_pitch_rad"]) > 0.785
        else:  # the same case; only a case under an envelope has the envelope's margin
            assert {**a, "margin": None, "margins": None} == {**b, "margin": None, "margins": None}
            assert {**a["margins"], "envelope": None} == {**b["margins"], "envelope": None}
            assert a["margins"]["envelope"] is None and b["margins"]["envelope"] > 0
    assert tumbled == 184  # the step-1 tumbles and the landings that rolled past 45 degrees

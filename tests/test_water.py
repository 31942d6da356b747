"""Murky water and a robust fit (model.md secs. 6.1, 6.2): detection by contrast, pixel noise
that grows as the contrast falls, RANSAC that rejects outlying points and says when it cannot
estimate, the water's presets, and rough_sea.yaml against the bars of its campaign."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from commands import cases, dockctl

from dockctl.campaign.camera import WATER_PRESETS, Water
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core import camera, detection
from dockctl.sim.core.frames import rot_zyx
from dockctl.sim.core.layout import FRAME_FAIL, N_DRAWS, PMAX, POINT_OUTLIER, SIGNALS, STATE
from dockctl.sim.core.phases import reference_image
from dockctl.sim.pack import pack

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
rng = np.random.default_rng(11)

NO_CAMERA = np.zeros(4, np.int64)  # the hooks of a case without a rendered camera


def constants(water: float = 0.0, **camera_fields) -> np.void:
    return pack([Scenario(water={"attenuation_per_m": water}, camera=camera_fields)])[0]


def shoot(c, h: float, u=None, noise=None, x_off=(0.0, 0.0)):
    """One frame from h above the platform, level, at the reference heading: (seen, e, s, sig)."""
    s, sig = np.zeros(1, STATE)[0], np.zeros(1, SIGNALS)[0]
    reference_image(c, s)
    x = np.zeros(12)
    x[0], x[1] = x_off
    x[2] = c["platform"][2] - h
    s["x"] = x
    rot_zyx(0.0, 0.0, 0.0, sig["R_true"])
    u = np.zeros(0) if u is None else u
    noise = np.zeros((0, 2)) if noise is None else noise
    seen = camera.frame(c, s, sig, noise, u, True, NO_CAMERA)
    return seen, s["e"].copy(), s, sig


def expected_detections(c, h: float) -> float:
    """The sum over the points in view of their detection probability (sec. 6.1)."""
    pos = np.array([0.0, 0.0, c["platform"][2] - h])
    _, _, s, _ = shoot(c, h)
    out = 0.0
    for i in range(int(c["n_points"])):
        if s["ref_vis"][i]:
            out += detection.detection_probability(c, detection.contrast(c, pos, i))
    return out


def test_detection_probability_falls_with_range_and_with_attenuation():
    """P(detect) = Phi((C_0 exp(-c r) - C_t) / sigma_C) never rises with the range r or the
    attenuation c; over 400 frames per height the detected count follows it (binomial 4 sd)."""
    ranges = np.linspace(0.2, 8.0, 60)
    table = []
    for water in (0.05, *WATER_PRESETS.values(), 3.0):
        c = constants(water)
        pos = np.array([0.0, 0.0, c["platform"][2]])
        row = []
        for r in ranges:
            pos[2] = c["platform"][2] - r  # the centre's nested points are ~r away
            row.append(detection.detection_probability(c, detection.contrast(c, pos, 9)))
        table.append(row)
    table = np.array(table)
    assert (np.diff(table, axis=1) <= 0).all() and (np.diff(table, axis=0) <= 0).all()
    assert table[0, 0] > 0.999 and table[-1, -1] < 1e-4  # Phi(-4): C_t is 4 sigma_C
    counts = {}
    for water in (0.4, 1.2, 2.19):
        c = constants(water)
        for h in (1.0, 2.0, 3.0):
            n = []
            for _ in range(400):
                u = rng.random(N_DRAWS)
                u[FRAME_FAIL] = 0.5
                _, _, _, sig = shoot(c, h, u)
                n.append(sig["n_vis"])
            mean, p = np.mean(n), expected_detections(c, h)
            assert abs(mean - p) < 4 * math.sqrt(max(p, 0.25) / 400) + 1e-9
            counts[water, h] = mean
    for water in (0.4, 1.2, 2.19):
        assert counts[water, 1.0] >= counts[water, 2.0] >= counts[water, 3.0]
    for h in (1.0, 2.0, 3.0):
        assert counts[0.4, h] >= counts[1.2, h] >= counts[2.19, h]
    assert counts[2.19, 3.0] == 0 and counts[0.4, 3.0] == 13


def test_pixel_noise_grows_as_the_contrast_falls_and_weighs_the_fit():
    """Each point's noise is the configured noise times C_0 / C, its weight (C / C_0)^2."""
    c = constants(1.0, pixel_noise_px=1.0)
    noise = rng.standard_normal((PMAX, 2))
    _, _, _, clean = shoot(c, 2.0, np.full(N_DRAWS, 0.0))
    _, _, _, noisy = shoot(c, 2.0, np.full(N_DRAWS, 0.0), noise)
    pos = np.array([0.0, 0.0, c["platform"][2] - 2.0])
    for i in range(int(c["n_points"])):
        C = detection.contrast(c, pos, i)
        gain = c["det_contrast"] / C
        np.testing.assert_allclose(noisy["uv"][i] - clean["uv"][i], gain * noise[i], rtol=1e-9)
        assert noisy["weight"][i] == pytest.approx(1.0 / gain**2, rel=1e-12)
    assert 7.0 < c["det_contrast"] / detection.contrast(c, pos, 0) < 8.0  # e^2.05 from 2.05 m


def _outlier_draws(k: int) -> np.ndarray:
    """A frame's draws with k of the 13 points outliers (in random directions), none hidden."""
    u = rng.random(N_DRAWS)
    u[FRAME_FAIL] = rng.uniform(0.01, 0.99)
    u[FRAME_FAIL + 1 : POINT_OUTLIER] = 1.0
    u[POINT_OUTLIER : POINT_OUTLIER + PMAX] = 1.0
    u[POINT_OUTLIER + rng.choice(13, k, replace=False)] = 0.0
    return u


def test_ransac_rejects_outlying_points_that_pull_the_plain_fit_off():
    """From 1 m with 0.5 px of noise and 40 px outliers on 2 of the 13 points: RANSAC's e stays
    within 1 cm of the outlier-free e and rejects the outliers (and under 1% of the others);
    the plain DLT's error is several centimetres."""
    ransac = constants(pixel_noise_px=0.5, fit="ransac", outliers={"probability": 0.5})
    plain = constants(pixel_noise_px=0.5, outliers={"probability": 0.5})
    worst = {"ransac": 0.0, "dlt": 0.0}
    rejected = planted = 0
    for _ in range(200):
        u = _outlier_draws(2)
        noise = 0.5 * rng.standard_normal((PMAX, 2))
        off = tuple(rng.uniform(-0.1, 0.1, 2))
        u_clean = u.copy()
        u_clean[POINT_OUTLIER : POINT_OUTLIER + PMAX] = 1.0
        _, e_clean, _, _ = shoot(plain, 1.0, u_clean, noise, off)
        for name, c in (("ransac", ransac), ("dlt", plain)):
            seen, e, _, sig = shoot(c, 1.0, u, noise, off)
            assert seen
            worst[name] = max(worst[name], float(np.abs(e - e_clean).max()))
        planted += int((u[POINT_OUTLIER : POINT_OUTLIER + 13] == 0.0).sum())
        assert sig["n_rejected"] == 0  # the plain fit rejects none
        rejected += int(shoot(ransac, 1.0, u, noise, off)[3]["n_rejected"])
    assert worst["ransac"] < 0.01 < 0.03 < worst["dlt"]
    assert planted == 400 <= rejected <= planted + 0.01 * (13 * 200 - planted)


def test_ransac_says_when_it_cannot_estimate():
    """With every point displaced, no homography maps half of them: the frame sees nothing,
    and the log's frame block says so (seen 0, the points rejected)."""
    c = constants(fit="ransac", outliers={"probability": 1.0, "magnitude_px": 40.0})
    for _ in range(20):
        seen, _, _, sig = shoot(c, 1.5, _outlier_draws(13))
        assert not seen and sig["n_rejected"] >= 13 - 6


def test_water_presets_are_petzold_s_and_an_attenuation_overrides_them(tmp_path):
    assert Water().c == 0.0
    assert Water(preset="coastal_ocean").c == 0.398
    assert Water(preset="turbid_harbor", attenuation_per_m=0.7).c == 0.7
    f = tmp_path / "murky.yaml"
    f.write_text("name: murky\nbase:\n  water: {preset: muddy}\n")
    r = dockctl("validate", str(f))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith(f"{f}:3:19: base.water.preset: Input should be 'none'")


def test_a_mission_s_record_carries_the_points_rejected():
    """A mission in coastal water with 10% of the detections outliers: it docks, and the frame
    channels count the points used and rejected, about the share planted rejected."""
    from dockctl.sim.mission import simulate

    s = Scenario(
        time_limit_s=200.0,
        current={"speed": 0.2, "direction_deg": 150},
        water={"preset": "coastal_ocean"},
        camera={"fit": "ransac", "outliers": {"probability": 0.1}, "pixel_noise_px": 0.5},
    )
    [r] = simulate([s], [5], record=True)
    T = r.trajectory
    assert r.outcome == "docked"
    used, rejected = T["frame_points"], T["frame_rejected"]
    assert 0.08 < rejected.sum() / (used + rejected).sum() < 0.12


@pytest.mark.slow
def test_rough_sea_docks_within_its_attempts(tmp_path):
    """60 cases of rough_sea.yaml (the full campaign is the tables script's): none tumbles,
    nearly all dock, most on the first descent."""
    out = tmp_path / "run"
    only = ",".join(f"c{i:04d}" for i in range(60))
    r = dockctl("run", str(SCENARIOS / "rough_sea.yaml"), "-o", str(out), "--only", only,
                "--logs", "none", "--no-report", "-q")  # fmt: skip
    outcomes = [c["outcome"] for c in cases(out)]
    first = sum(c["success"] and c["attempts"] == 1 for c in cases(out))
    assert len(outcomes) == 60 and r.returncode in (0, 1)
    assert "tumbled" not in outcomes and outcomes.count("docked") >= 58 and first >= 55

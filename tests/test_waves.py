"""Waves (model.md sec. 2.3): the spectrum, the dispersion relation's limits, the kinematics at
a fixed point against the surface spectrum's transfer to depth, and no waves as before."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from commands import dockctl
from scipy import signal, stats

from dockctl.campaign.cases import Cases
from dockctl.campaign.control import TouchdownGate
from dockctl.campaign.load import load
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.waves import SEA_STATES, Site
from dockctl.limits import G
from dockctl.report.metrics import wilson_interval
from dockctl.report.window import heatmap_figure
from dockctl.sim.core import waves as core_waves
from dockctl.sim.core.layout import STATE
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack
from dockctl.sim.waves import BAND, components, jonswap, wavenumber

ROOT = Path(__file__).resolve().parent.parent
H = 30.0  # the water's depth of the spectral tests [m]
SAMPLE_S, SAMPLES = 0.5, 4096  # 34 minutes of the flow at a fixed point
SEEDS = range(10)


def _integral(f, lo: float, hi: float, n: int = 20001) -> float:
    w = np.linspace(lo, hi, n)
    y = f(w)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(w)))


def test_the_spectrum_holds_the_significant_height_and_peaks_at_the_peak_period():
    for hs, tp, gamma in ((0.875, 7.5, 3.3), (1.875, 8.8, 1.0), (3.25, 9.7, 5.0)):
        wp = 2 * math.pi / tp
        m0 = _integral(lambda w, hs=hs, tp=tp, g=gamma: jonswap(w, hs, tp, g), 0.2 * wp, 20 * wp)
        assert 4 * math.sqrt(m0) == pytest.approx(hs, rel=1e-4)
        w = np.linspace(0.5 * wp, 2 * wp, 30001)
        assert w[np.argmax(jonswap(w, hs, tp, gamma))] == pytest.approx(wp, rel=1e-3)


def test_the_dispersion_relation_has_its_deep_and_shallow_water_limits():
    omega = np.linspace(0.2, 3.0, 57)
    for h in (2.0, 15.0, 80.0):  # the relation itself, to the last digits
        k = wavenumber(omega, h)
        assert np.allclose(G * k * np.tanh(k * h), omega**2, rtol=1e-12, atol=0)
    deep = wavenumber(omega, 5000.0)  # k h > 20: tanh is 1 to the double
    assert np.allclose(deep, omega**2 / G, rtol=1e-12)
    shallow = wavenumber(np.array([0.01, 0.02]), 1.0)  # k h < 0.007: k = omega / sqrt(g h)
    assert np.allclose(shallow, np.array([0.01, 0.02]) / math.sqrt(G), rtol=1e-5)
    assert not np.allclose(wavenumber(omega, 15.0), omega**2 / G, rtol=1e-2)  # between: neither


def _case(sea_state: int, seed: int, spreading: float = 1000.0):
    """A packed case at sea_state over water H deep, its state record holding its sea."""
    s = Scenario(waves={"sea_state": sea_state, "spreading_s": spreading}, site={"depth_m": H})
    c = pack([s])[0]
    st = np.zeros(1, STATE)[0]
    st["wave"] = components(c, seed)
    return c, st


def _flow_at(c, st, z: float) -> np.ndarray:
    """The core's velocity of the water (NED) at (0, 0, z), sampled every SAMPLE_S: (n, 3)."""
    st["x"][:3] = (0.0, 0.0, z)
    out = np.empty((SAMPLES, 3))
    for j in range(SAMPLES):
        core_waves.evaluate(c, st, j * SAMPLE_S)
        out[j] = st["wave_now"][:3]
    return out


def _transfer(sea_state: int, z: float):
    """The horizontal velocity's spectrum at depth z, S(omega) (omega Fc)^2, over the band."""
    hs, tp = SEA_STATES[sea_state]

    def s_u(w):
        k = wavenumber(w, H)
        return jonswap(w, hs, tp, 3.3) * (w * np.cosh(k * (H - z)) / np.sinh(k * H)) ** 2

    return s_u, 2 * math.pi / tp


@pytest.mark.slow
@pytest.mark.parametrize("sea_state", [3, 4])
@pytest.mark.parametrize("z", [10.0, 20.0])
def test_the_flow_at_a_fixed_point_has_the_surface_spectrum_transferred_to_its_depth(sea_state, z):
    s_u, wp = _transfer(sea_state, z)
    lo, hi = BAND[0] * wp, BAND[1] * wp
    bands = np.linspace(lo, 1.8 * wp, 5)  # four bands that hold the flow's energy at depth
    variance, energy = [], []
    for seed in SEEDS:
        c, st = _case(sea_state, seed)
        u = _flow_at(c, st, z)[:, 0]  # long-crested, travelling north
        variance.append(u.var())
        f, p = signal.welch(u, fs=1 / SAMPLE_S, nperseg=1024)
        w, p = 2 * math.pi * f, p / (2 * math.pi)  # one-sided, per rad/s
        energy.append([p[(w >= a) & (w < b)].sum() * (w[1] - w[0]) for a, b in pairs(bands)])
    # the significant value: 2 sqrt(m0), m0 its integral over the band, in a 99% interval
    m0 = _integral(s_u, lo, hi)
    assert _holds(np.array(variance), m0), (np.mean(variance), m0)
    for j, (a, b) in enumerate(pairs(bands)):  # and the shape, band by band
        expected = _integral(s_u, a, b)
        assert _holds(np.array(energy)[:, j], expected, spread=0.1 * expected), (j, expected)
    u_s = 2 * math.sqrt(m0)
    assert {(3, 10.0): 0.168, (4, 10.0): 0.403, (3, 20.0): 0.093, (4, 20.0): 0.265}[
        (sea_state, z)
    ] == pytest.approx(u_s, abs=0.001)  # what docs/guide/waves.md says of 30 m of water


def pairs(edges: np.ndarray):
    return list(zip(edges[:-1], edges[1:], strict=True))


def _holds(x: np.ndarray, truth: float, spread: float = 0.0) -> bool:
    """Whether truth lies in the 99% t-interval of x's mean, widened by spread (what a
    periodogram's bins leave at a band's edges)."""
    half = stats.t.ppf(0.995, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return abs(x.mean() - truth) <= half + spread


def test_the_pressure_head_and_the_vertical_flow_follow_the_surface():
    c, st = _case(3, 0)
    st["x"][:3] = (0.0, 0.0, 0.0)  # at the mean surface the head is the elevation itself
    w = st["wave"]
    n = int(c["wave_n"])
    for t in (0.0, 3.7, 40.0):
        core_waves.evaluate(c, st, t)
        zeta = np.sum(w[2, :n] * np.cos(w[5, :n] - w[0, :n] * t))
        assert st["wave_now"][6] == pytest.approx(zeta, rel=1e-9)
        # at the surface the water rises as the elevation does: w = -d zeta / dt (NED, down)
        dzeta = np.sum(w[2, :n] * w[0, :n] * np.sin(w[5, :n] - w[0, :n] * t))
        assert st["wave_now"][2] == pytest.approx(-dzeta, rel=1e-9)
    st["x"][2] = H  # at the seabed the water moves along it only
    core_waves.evaluate(c, st, 5.0)
    assert abs(st["wave_now"][2]) < 1e-12


def test_a_case_draws_its_sea_from_its_seed_and_a_mission_flies_in_it():
    c, _ = _case(4, 0, spreading=10.0)
    a, b = components(c, 7), components(c, 7)
    assert np.array_equal(a, b) and not np.array_equal(a, components(c, 8))
    s = Scenario(waves={"sea_state": 4}, site={"depth_m": 15.0}, time_limit_s=20.0)
    r = simulate([s], seeds=[3], record=True)[0]
    v = np.hypot(r.trajectory["v_cx"], r.trajectory["v_cy"])
    assert v.std() > 0.05  # the flow at the vehicle swings with the waves
    calm = simulate([Scenario(time_limit_s=20.0)], seeds=[3], record=True)[0]
    assert np.all(calm.trajectory["v_cx"] == 0.0)


def test_no_waves_and_sea_state_0_pack_no_components_and_dump_as_before():
    for s in (Scenario(), Scenario(waves={"sea_state": 0}), Scenario(site={"depth_m": 20.5})):
        assert pack([s])[0]["wave_n"] == 0
    assert "waves" not in Scenario().model_dump() and "site" not in Scenario().model_dump()
    on_seabed = pack([Scenario(site={"depth_m": 20.5})])[0]
    assert tuple(on_seabed["platform"]) == tuple(pack([Scenario()])[0]["platform"])


def _refused(f: Path, text: str) -> list[str]:
    """`dockctl validate` of a campaign file of text: exit 2, nothing on stdout, its lines."""
    f.write_text(text)
    r = dockctl("validate", f)
    assert (r.returncode, r.stdout) == (2, "")
    return r.stderr.splitlines()


def test_a_site_too_shallow_and_a_height_without_a_period_are_located_errors(tmp_path):
    f = tmp_path / "c.yaml"
    assert _refused(f, "name: shallow\nbase:\n  site: {depth_m: 4}\n") == [
        f"{f}:3:19: base.site.depth_m: 4 m puts the DP plane 0.50 m below the surface; at "
        "least 1 m below (a deeper site or a lower platform.z_r)"
    ]
    drawn = (  # a drawn depth: its range's ends are checked
        "name: drawn\nmonte_carlo:\n  cases: 2\n  params:\n"
        "    site.depth_m: {dist: uniform, low: 2, high: 20}\n"
    )
    assert _refused(f, drawn) == [
        f"{f}:5:19: monte_carlo.params.site.depth_m: its low end, 2, fails a check: "
        "site.depth_m: 2 m puts the DP plane 1.50 m above the surface; at least 1 m below (a "
        "deeper site or a lower platform.z_r)"
    ]
    no_period = "name: no_period\nbase:\n  waves:\n    significant_height_m: 1.0\n"
    assert _refused(f, no_period) == [
        f"{f}:4:27: base.waves.significant_height_m: a height needs peak_period_s (or a "
        "sea_state to take it from)"
    ]


def _wavy_sea_at(n: int, control: dict, **sections) -> tuple[list[Scenario], list[int]]:
    """wavy_sea.yaml's first n draws in sea state 3 over 20 m of water, with these control
    fields and sections' fields changed: the scenarios and their seeds."""
    cases = Cases(load(ROOT / "scenarios" / "wavy_sea.yaml", [f"monte_carlo.cases={n}"]).campaign)
    sections = {"waves": {"sea_state": 3}, "control": control, **sections}
    scenarios = []
    for case in cases:
        s = cases.scenario(case)
        update = {k: getattr(s, k).model_copy(update=v) for k, v in sections.items()}
        scenarios.append(s.model_copy(update={**update, "site": Site(depth_m=20.0)}))
    return scenarios, [c.seed for c in cases]


@pytest.mark.slow
def test_the_touchdown_gate_lands_more_of_a_wavy_sea_on_the_platform():
    """R15 on sea state 3 at 20 m: the same draws with and without the gate; with it fewer
    cases miss, and a descent that meets no lull holds at the gate's height until one."""
    runs = {}
    for gate in (None, 0.15):
        gated = _wavy_sea_at(40, {"touchdown_gate": TouchdownGate(height_m=gate)})
        runs[gate] = simulate(*gated, record=gate is not None)
    docked = {g: sum(r.outcome == "docked" for r in rs) for g, rs in runs.items()}
    missed = {g: sum(r.outcome == "missed_platform" for r in rs) for g, rs in runs.items()}
    assert docked[0.15] >= docked[None] + 4 and missed[0.15] < missed[None], (docked, missed)
    held = []
    for r in runs[0.15]:
        if r.outcome != "docked":
            continue
        tr = r.trajectory
        h = (20.0 - 0.5) - tr["z"]
        at_gate = (tr["phase"] == 2) & (np.abs(h - 0.15) < 0.02)
        held.append(at_gate.sum() / 50.0)  # seconds at 50 Hz
        assert r.landing_offset_m <= 0.1
    # most find a lull as they arrive and pass; some wait at the gate for seconds
    assert sum(h > 2.0 for h in held) >= 2 and np.median(held) < 1.0


def test_a_two_axis_heat_map_gives_each_cells_interval_and_draws_the_window_contours():
    rate = {(0, 10): 1.0, (0, 30): 1.0, (3, 10): 0.2, (3, 30): 0.7, (5, 10): 0.0, (5, 30): 0.3}
    rows = [
        {
            "params": {"waves.sea_state": s, "site.depth_m": d},
            "success": i < 10 * p,
            "time_to_dock_s": 80.0 if i < 10 * p else None,
        }
        for (s, d), p in rate.items()
        for i in range(10)
    ]
    fig = heatmap_figure(rows, ["waves.sea_state", "site.depth_m"])
    success = fig.axes[0]
    texts = {t.get_text() for t in success.texts}
    for p in rate.values():
        lo, hi = wilson_interval(round(10 * p), 10)
        assert f"{p:.2f}\n[{lo:.2f}, {hi:.2f}]" in texts
    assert {"50%", "90%"} <= texts  # the contours' labels, where success crosses them
    calm = [{**r, "success": True} for r in rows]
    assert not {"50%", "90%"} & {
        t.get_text()
        for t in heatmap_figure(calm, ["waves.sea_state", "site.depth_m"]).axes[0].texts
    }


@pytest.mark.slow
def test_under_a_weak_current_the_heading_does_not_spin_after_the_waves():
    """R16 on sea state 3 at 20 m under a current of 1 cm/s, the same 20 draws with and
    without it: without, the heading turns at its rate bound for about half of step 1 after
    the orbital flow's direction, and a case in three times out; with, a tenth and fewer."""
    spin, timeouts = {}, {}
    for tau in (0.0, 8.0):
        control = {"weak_current_smoothing_s": tau}
        rs = simulate(*_wavy_sea_at(20, control, current={"speed": 0.01}), record=True)
        at_bound = [np.abs(r.trajectory["r"][r.trajectory["phase"] == 1]) > 0.28 for r in rs]
        spin[tau] = np.mean([a.mean() for a in at_bound])
        timeouts[tau] = sum(r.outcome == "timeout" for r in rs)
    assert spin[0.0] > 0.3 and spin[8.0] < 0.5 * spin[0.0], spin
    assert timeouts[8.0] < timeouts[0.0], timeouts

"""One case's figures from its log alone, in the style of the paper's figures 7 to 12.

Step 1 (pre-docking): fig07 position related variables (eps, gamma, x, y), fig08 velocity
related variables (u_r, v_r, r and the current observer), fig09 the force tau_u and the torque
tau_r with their bounds, and the step-1 parameter estimates against the truth. Step 2
(visual-servo docking): fig10 visual errors, position errors and roll, fig11 translational
and angular velocities, fig12 forces and torques with their bounds, roll and height above the
platform, and the step-2 estimates against the truth. Each step's figures cover the time the
mission spent in that step; a log of one step draws that step's figures.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dockctl.campaign.vehicle import DEFAULT, vehicle_model
from dockctl.errors import ScenarioError
from dockctl.fsutil import atomic_write
from dockctl.limits import DOCKING_PARAMS, PREDOCK_PARAMS
from dockctl.logs.read import read_series
from dockctl.report.figures import DPI, figure
from dockctl.sim.core.vehicle import ACTUATORS

Series = dict[str, dict[str, np.ndarray]]


def plot_log(log: Path, out_dir: Path, fmt: str = "png") -> list[Path]:
    """Draw every figure the log has data for into out_dir; the files written."""
    written = []
    for name, data in drawn(log, fmt):
        path = out_dir / f"{name}.{fmt}"
        atomic_write(path, data)
        written.append(path)
    return written


def drawn(log: Path, fmt: str, dpi: int = 100) -> list[tuple[str, bytes]]:
    series, scenario = read_series(log)
    return [
        (name, image(draw, series, scenario, fmt, dpi))
        for name, draw in figures_for(series).items()
    ]


def image(
    draw: Callable[[Series, dict], Any],
    series: Series,
    scenario: dict,
    fmt: str = "png",
    dpi: int = DPI,
) -> bytes:
    """One figure of a case, encoded."""
    buf = io.BytesIO()
    draw(series, scenario).savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def figures_for(series: Series) -> dict[str, Callable[[Series, dict], Any]]:
    """The figures a log's data allow: step 1's if it has step-1 data, step 2's likewise."""
    out: dict[str, Callable[[Series, dict], Any]] = {}
    if len(series["/predock"].get("t", [])):
        out |= {
            "fig07_position": fig07_position,
            "fig08_velocities": fig08_velocities,
            "fig09_forces": fig09_forces,
            "step1_estimates": step1_estimates,
        }
    if len(series["/docking"].get("t", [])):
        out |= {
            "fig10_visual_errors": fig10_visual_errors,
            "fig11_velocities": fig11_velocities,
            "fig12_forces": fig12_forces,
            "step2_roll_and_height": step2_roll_and_height,
            "step2_estimates": step2_estimates,
        }
    return out


def _during(series: Series, topic: str, step_topic: str) -> dict[str, np.ndarray]:
    """The samples of topic within the time a step's own topic was published."""
    t_step = series[step_topic]["t"]
    data = series[topic]
    keep = (data["t"] >= t_step[0] - 1e-9) & (data["t"] <= t_step[-1] + 1e-9)
    return {k: v[keep] for k, v in data.items()}


def _panels(title: str, panels: list[tuple[str, list[tuple[str, Any, Any]], float | None]]):
    """A column of panels: (y label, [(legend, t, values)], symmetric bound or None)."""
    fig, axes = figure(7.5, 1.9 * len(panels) + 0.6, len(panels), 1, sharex=True, squeeze=False)
    for ax, (ylabel, lines, bound) in zip(axes[:, 0], panels, strict=True):
        for label, t, v in lines:
            ax.plot(t, v, lw=1.2, label=label)
        if bound is not None:
            for b in (bound, -bound):
                ax.axhline(b, color="#c0392b", ls="--", lw=0.9)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if len(lines) > 1 or bound is not None:
            ax.legend(fontsize=8, frameon=False, loc="best")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title, x=0.02, ha="left", fontsize=11)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.08, top=0.93, hspace=0.15)
    return fig


def fig07_position(s: Series, scenario: dict) -> Any:
    p = s["/predock"]
    st = _during(s, "/vehicle/state", "/predock")
    return _panels(
        "Position related variables (step 1)",
        [
            ("eps [m]", [("eps", p["t"], p["eps"])], None),
            ("gamma [rad]", [("gamma", p["t"], p["gamma"])], None),
            ("x [m]", [("x", st["t"], st["x"])], None),
            ("y [m]", [("y", st["t"], st["y"])], None),
        ],
    )


def fig08_velocities(s: Series, scenario: dict) -> Any:
    st = _during(s, "/vehicle/state", "/predock")
    ob = _during(s, "/observer", "/predock")
    return _panels(
        "Velocity related variables (step 1)",
        [
            ("u_r [m/s]", [("u_r", st["t"], st["u_r"])], None),
            ("v_r [m/s]", [("v_r", st["t"], st["v_r"])], None),
            ("r [rad/s]", [("r", st["t"], st["r"])], None),
            (
                "current [m/s]",
                [
                    ("v_wx estimate", ob["t"], ob["v_wx_hat"]),
                    ("v_wy estimate", ob["t"], ob["v_wy_hat"]),
                    ("v_wx true", ob["t"], ob["v_wx"]),
                    ("v_wy true", ob["t"], ob["v_wy"]),
                ],
                None,
            ),
        ],
    )


def _bounds(scenario: dict) -> dict[str, float] | None:
    """The generalised bounds of the log's vehicle, or None when its file is not here."""
    vehicle = scenario.get("vehicle")
    ref = vehicle.get("file", DEFAULT) if isinstance(vehicle, dict) else DEFAULT
    try:
        b = vehicle_model(ref if isinstance(ref, str) else DEFAULT).bounds
    except ScenarioError:
        return None
    return {a: getattr(b, a) for a in ACTUATORS}


def _forces(
    s: Series, scenario: dict, step_topic: str, actuators: tuple[str, ...], title: str
) -> Any:
    bound = _bounds(scenario)
    f = _during(s, "/control/forces", step_topic)
    return _panels(
        title,
        [
            (
                f"{a} [{'N' if a in ('tau_u', 'tau_w') else 'N m'}]",
                [("commanded", f["t"], f[f"{a}_cmd"]), ("applied", f["t"], f[a])],
                bound and bound[a],
            )
            for a in actuators
        ],
    )


def fig09_forces(s: Series, scenario: dict) -> Any:
    title = "Force tau_u and torque tau_r (step 1)"
    return _forces(s, scenario, "/predock", ("tau_u", "tau_r"), title)


def fig10_visual_errors(s: Series, scenario: dict) -> Any:
    d = s["/docking"]
    st = _during(s, "/vehicle/state", "/docking")
    pf = scenario.get("platform", {})
    return _panels(
        "Visual errors, position errors and roll angle (step 2)",
        [
            ("e [m]", [("e_u", d["t"], d["e_u"]), ("e_v", d["t"], d["e_v"])], None),
            ("e_w [m]", [("e_w", d["t"], d["e_w"])], None),
            (
                "offset [m]",
                [
                    ("north x - x_c", st["t"], st["x"] - pf.get("x", 0.0)),
                    ("east y - y_c", st["t"], st["y"] - pf.get("y", 0.0)),
                ],
                None,
            ),
            ("phi [rad]", [("phi", st["t"], st["phi"])], None),
        ],
    )


def fig11_velocities(s: Series, scenario: dict) -> Any:
    st = _during(s, "/vehicle/state", "/docking")
    return _panels(
        "Translational and angular velocities (step 2)",
        [
            ("[m/s]", [(k, st["t"], st[k]) for k in ("u_r", "v_r", "w")], None),
            ("[rad/s]", [(k, st["t"], st[k]) for k in ("p", "q", "r")], None),
        ],
    )


def fig12_forces(s: Series, scenario: dict) -> Any:
    return _forces(s, scenario, "/docking", ACTUATORS, "Forces and torques (step 2)")


def step2_roll_and_height(s: Series, scenario: dict) -> Any:
    st = _during(s, "/vehicle/state", "/docking")
    depth = scenario.get("platform", {}).get("depth_m", 20.0)
    return _panels(
        "Roll and height above the platform (step 2)",
        [
            ("phi [rad]", [("phi", st["t"], st["phi"])], None),
            ("height [m]", [("platform depth - z", st["t"], depth - st["z"])], None),
        ],
    )


def _estimates(s: Series, step_topic: str, prefix: str, params: tuple[str, ...], title: str):
    e = _during(s, "/estimates", step_topic)
    true = "theta_true_" if prefix == "theta_hat_" else "theta_v_true_"
    cols = 2
    rows = -(-len(params) // cols)
    fig, axes = figure(8.0, 1.7 * rows + 0.6, rows, cols, sharex=True, squeeze=False)
    for ax, p in zip(axes.flat, params, strict=False):
        ax.plot(e["t"], e[prefix + p], lw=1.2, label="estimate")
        ax.plot(e["t"], e[true + p], "--", lw=1.0, label="truth")
        ax.set_ylabel(p)
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(params) :]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=8, frameon=False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title, x=0.02, ha="left", fontsize=11)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.92, hspace=0.2, wspace=0.3)
    return fig


def step1_estimates(s: Series, scenario: dict) -> Any:
    return _estimates(s, "/predock", "theta_hat_", PREDOCK_PARAMS, "Parameter estimates (step 1)")


def step2_estimates(s: Series, scenario: dict) -> Any:
    return _estimates(s, "/docking", "theta_v_hat_", DOCKING_PARAMS, "Parameter estimates (step 2)")

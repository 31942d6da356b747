"""The report's figures, drawn with matplotlib's object API on the Agg canvas (no display, no
pyplot state), each returned as PNG bytes.

Campaign figures read the summary (and the plan-view tracks of the logged cases); the case
figures of `dockctl plot` live in caseplots.py.
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np

from dockctl.report.metrics import axis_label
from dockctl.sim.core.vehicle import ACTUATORS

DPI = 90
SUCCESS = ("docked", "positioned")
COLOURS = {
    "docked": "#2a9d55",
    "positioned": "#2a9d55",
    "timeout": "#e69f00",
    "target_lost": "#8e6bbf",
    "diverged": "#222222",
    "missed_platform": "#a0522d",
    "hard_landing": "#d45f9a",
    "tilted_landing": "#8c8c1e",
    "tumbled": "#c0392b",
    "error": "#888888",
}


def preload() -> None:
    """Import matplotlib (about a third of a second) while the workers simulate."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    from matplotlib.figure import Figure  # noqa: F401


def figure(width: float, height: float, rows: int = 1, cols: int = 1, **kw: Any):
    """A figure and its axes (as matplotlib's subplots gives them)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    return fig, fig.subplots(rows, cols, **kw)


def png(fig: Any) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    buf = io.BytesIO()
    FigureCanvasAgg(fig).print_png(buf)
    return buf.getvalue()


def tidy(ax: Any) -> None:
    ax.grid(True, alpha=0.3)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


# --- outcomes and distributions ------------------------------------------------------------


def outcomes(agg: dict[str, Any]) -> bytes:
    counts = agg["outcomes"]
    fig, ax = figure(6.0, 2.6)
    names = list(counts)
    ax.barh(names, [counts[k] for k in names], color=[COLOURS.get(k, "#555") for k in names])
    for i, k in enumerate(names):
        ax.text(counts[k], i, f" {counts[k]}", va="center", fontsize=9)
    ax.invert_yaxis()
    ax.set_xlabel("cases")
    ax.set_title("Outcomes", loc="left", fontsize=10)
    tidy(ax)
    fig.subplots_adjust(left=0.22, right=0.95, bottom=0.2, top=0.86)
    return png(fig)


def distributions(rows: list[dict[str, Any]]) -> bytes:
    """Time to dock (ECDF) and landing offset (histogram) when cases docked; the least
    margin (model.md sec. 7.2), docked and failed; the saturated fraction per actuator."""
    ttd = np.sort([r["time_to_dock_s"] for r in rows if r["time_to_dock_s"] is not None])
    off = [1000 * r["landing_offset_m"] for r in rows if r["outcome"] == "docked"]
    margin = np.array([r["margin"] for r in rows if r["margin"] is not None])
    n = (3 if len(ttd) else 1) + (len(margin) > 0)
    fig, ax = figure(3.2 * n, 2.9, 1, n, squeeze=False)
    ax = ax[0]
    if len(ttd):
        ax[0].step(ttd, np.arange(1, len(ttd) + 1) / len(rows), where="post", color="#2a9d55")
        ax[0].set(xlabel="time to dock [s]", ylabel="share of all cases", ylim=(0, 1.02))
        ax[0].set_title("Time to dock (ECDF)", loc="left", fontsize=10)
        ax[1].hist(off, bins=min(30, max(5, len(off) // 5)), color="#4c72b0")
        ax[1].set(xlabel="landing offset [mm]", ylabel="docked cases")
        ax[1].set_title("Landing offset", loc="left", fontsize=10)
    if len(margin):
        _margins(ax[-2], margin)
    sat = [
        [100 * (r["saturation"][a]["fraction"] or 0) for r in rows if r["saturation"][a]]
        for a in ACTUATORS
    ]
    ax[-1].boxplot(sat, tick_labels=list(ACTUATORS), showfliers=True, flierprops={"ms": 3})
    ax[-1].set(ylabel="time saturated [%]")
    ax[-1].set_title("Saturation per actuator", loc="left", fontsize=10)
    for a in ax:
        tidy(a)
    fig.subplots_adjust(left=0.22 / n, right=0.98, bottom=0.18, top=0.88, wspace=0.35)
    return png(fig)


def _margins(ax: Any, margin: np.ndarray) -> None:
    """The least margin's histogram, the failed cases (below 0) apart from the others."""
    edges = np.histogram_bin_edges(margin, bins=min(30, max(5, len(margin) // 5)))
    ok = margin >= 0
    ax.hist([margin[ok], margin[~ok]], bins=edges, stacked=True, color=["#2a9d55", "#c0392b"])
    ax.axvline(0.0, color="#555", lw=0.8, ls="--")
    ax.set(xlabel="least margin (below 0: failed)", ylabel="cases")
    ax.set_title("Least margin to a limit", loc="left", fontsize=10)


def sobol_bars(metrics: dict[str, Any]) -> bytes:
    """Each metric's first- and total-order indices per parameter, with their intervals."""
    shown = {m: e for m, e in metrics.items() if e.get("params")}
    n = len(shown)
    rows = max(len(e["params"]) for e in shown.values())
    fig, axes = figure(4.4 * n, 0.9 + 0.32 * rows, 1, n, squeeze=False)
    for ax, (metric, entry) in zip(axes[0], shown.items(), strict=True):
        params = sorted(entry["params"], key=lambda r: r["ST"] or 0.0)
        y = np.arange(len(params))
        for key, colour, dy in (("S1", "#4c72b0", -0.18), ("ST", "#c0392b", 0.18)):
            v = np.array([r[key] or 0.0 for r in params])
            ci = [r[f"{key}_ci95"] or [r[key] or 0.0] * 2 for r in params]
            err = np.abs(np.array([[c[0] for c in ci], [c[1] for c in ci]]) - v)
            ax.barh(y + dy, v, height=0.34, xerr=err, color=colour, label=key, capsize=2)
        ax.set_yticks(y, [r["param"] for r in params], fontsize=7)
        ax.set(xlabel="Sobol index", xlim=(min(0.0, ax.get_xlim()[0]), None))
        ax.set_title(metric, loc="left", fontsize=10)
        ax.legend(fontsize=7, loc="lower right")
        tidy(ax)
    fig.tight_layout()
    return png(fig)


def boundary(doc: dict[str, Any]) -> bytes:
    """Each level's crossing with its interval at each point of the other axis: a polar plot
    of the axis's value by direction when the other axis is current.direction_deg."""
    points = doc["points"]
    names = list(points[0]["at"]) if points else []
    polar = names == ["current.direction_deg"]
    fig = figure(4.6, 4.2)[0] if polar else figure(5.4, 3.2)[0]
    fig.clf()
    ax = fig.add_subplot(projection="polar") if polar else fig.add_subplot()
    x = [p["at"][names[0]] if len(names) == 1 else k for k, p in enumerate(points)]
    order = np.argsort(x)
    for j, level in enumerate(doc["levels"]):
        cross = [points[k]["crossings"][j] for k in order]
        v = np.array([c["value"] for c in cross])
        lo, hi = (np.array([c["ci95"][i] for c in cross]) for i in (0, 1))
        xs = np.radians(np.array(x, float)[order]) if polar else np.array(x, float)[order]
        if polar:  # north up, clockwise like the plan view; the curve closes
            xs, v, lo, hi = (np.append(a, a[0]) for a in (xs, v, lo, hi))
        ax.plot(xs, v, "o-", ms=3, label=f"p = {level:g}")
        ax.fill_between(xs, lo, hi, alpha=0.25)
    if polar:
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        ax.set_title(
            f"{doc['axis']} where success crosses each level, by current direction", fontsize=9
        )
    else:
        ax.set(xlabel=names[0] if len(names) == 1 else "point", ylabel=doc["axis"])
        tidy(ax)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return png(fig)


# --- sweeps ----------------------------------------------------------------------------------


def _axis_values(by_value: dict[str, Any]) -> tuple[list[str], np.ndarray | None]:
    labels = list(by_value)
    try:
        x = np.array([float(v) for v in labels])
        order = np.argsort(x)
        return [labels[i] for i in order], x[order]
    except ValueError:
        return labels, None


def sweep_lines(by_axis: dict[str, dict[str, Any]]) -> bytes:
    """Success rate (Wilson 95% interval) and time to dock along each swept axis."""
    axes_ = list(by_axis)
    docked = any(
        a["time_to_dock_s"]["p50"] is not None for g in by_axis.values() for a in g.values()
    )
    nrows = 2 if docked else 1
    fig, ax = figure(4.2 * len(axes_), 2.6 * nrows, nrows, len(axes_), squeeze=False)
    for j, path in enumerate(axes_):
        labels, x = _axis_values(by_axis[path])
        pos = x if x is not None else np.arange(len(labels))
        aggs = [by_axis[path][v] for v in labels]
        rate = np.array([a["success_rate"] or 0.0 for a in aggs])
        lo = np.array([a["success_rate_ci95"][0] for a in aggs])
        hi = np.array([a["success_rate_ci95"][1] for a in aggs])
        ax[0, j].errorbar(pos, rate, yerr=_bars(rate, lo, hi), marker="o", capsize=3)
        ax[0, j].set(ylim=(-0.03, 1.03), ylabel="success rate", xlabel=path)
        for key, style in (("p50", "o-"), ("max", "^--")) if docked else ():
            ttd = [a["time_to_dock_s"][key] for a in aggs]
            ttd = [np.nan if v is None else v for v in ttd]
            ax[1, j].plot(pos, ttd, style, label=key)
        if docked:
            ax[1, j].set(xlabel=path, ylabel="time to dock [s]")
            ax[1, j].legend(fontsize=8, frameon=False)
        for a in ax[:, j]:
            if x is None:
                a.set_xticks(pos, labels)
            tidy(a)
    fig.subplots_adjust(
        left=0.08, right=0.98, bottom=0.22 / nrows, top=0.96, hspace=0.35, wspace=0.3
    )
    return png(fig)


def _bars(rate: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Error bar lengths below and above (never negative: the bounds are rounded)."""
    return np.maximum(0.0, [rate - lo, hi - rate])


def label_order(label: str) -> tuple[int, float, str]:
    """The sort key of an axis label: numbers by value, before the others by name."""
    try:
        return (0, float(label), "")
    except ValueError:
        return (1, 0.0, label)


# --- failure drivers -------------------------------------------------------------------------


def driver_bins(drivers: list[dict[str, Any]], top: int = 6) -> bytes:
    """Failure rate per quantile bin (or per value) of the top drivers, Wilson 95% bars."""
    shown = drivers[:top]
    cols = min(3, len(shown))
    rows_ = math.ceil(len(shown) / cols)
    fig, ax = figure(3.6 * cols, 2.7 * rows_, rows_, cols, squeeze=False)
    for k, a in enumerate(ax.flat):
        if k >= len(shown):
            a.set_visible(False)
            continue
        d = shown[k]
        b = d["bins"]
        rate = np.array([x["failure_rate"] or 0.0 for x in b])
        lo = np.array([x["ci95"][0] for x in b])
        hi = np.array([x["ci95"][1] for x in b])
        if d["measure"] == "ks":
            labels = [f"{x['low']:.3g}..{x['high']:.3g}" for x in b]
        else:
            labels = [axis_label(x["value"]) for x in b]
        a.bar(range(len(b)), rate, yerr=_bars(rate, lo, hi), capsize=3, color="#c0392b")
        a.set_xticks(range(len(b)), labels, fontsize=7, rotation=30, ha="right")
        a.set(ylim=(0, 1), ylabel="failure rate")
        a.set_title(f"{d['param']}  (D = {d['distance']:.2f})", loc="left", fontsize=9)
        tidy(a)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.2, top=0.9, hspace=0.7, wspace=0.35)
    return png(fig)


def driver_scatter(rows: list[dict[str, Any]], drivers: list[dict[str, Any]]) -> bytes:
    """The two strongest drivers against each other, each case coloured by its outcome."""
    p, q = drivers[0]["param"], drivers[1]["param"]
    fig, ax = figure(6.5, 4.6)
    for outcome in sorted({r["outcome"] for r in rows}, key=lambda o: (o not in SUCCESS, o)):
        pts = [r for r in rows if r["outcome"] == outcome]
        x = [_numeric(r["params"].get(p)) for r in pts]
        y = [_numeric(r["params"].get(q)) for r in pts]
        ax.scatter(x, y, s=9, alpha=0.75, color=COLOURS.get(outcome), label=outcome)
    ax.set(xlabel=p, ylabel=q)
    ax.legend(
        fontsize=8, markerscale=1.6, frameon=False, loc="center left", bbox_to_anchor=(1, 0.5)
    )
    ax.set_title("The two strongest drivers", loc="left", fontsize=10)
    tidy(ax)
    fig.subplots_adjust(left=0.12, right=0.74, bottom=0.12, top=0.92)
    return png(fig)


def _numeric(v: Any) -> float:
    if isinstance(v, bool):
        return float(v)
    return float(v) if isinstance(v, int | float) else float("nan")


# --- plan view ---------------------------------------------------------------------------------


def plan_view(tracks: list[dict[str, Any]], outcome: dict[str, str]) -> bytes:
    """The x-y paths (north up, east right) with heading arrows every 5 s, the platform and
    the current, as in the paper's figures 5 and 6."""
    fig, ax = figure(7.5, 6.5)
    for tr in tracks:
        colour = COLOURS.get(outcome.get(tr["id"], ""), "#4c72b0")
        x, y, psi, t = (np.asarray(tr[k]) for k in ("x", "y", "psi", "t"))
        ax.plot(y, x, lw=1.0, color=colour, alpha=0.8)
        arrows = np.searchsorted(t, np.arange(0, t[-1] + 1e-9, 5.0)) if len(t) else []
        arrows = np.unique(np.clip(arrows, 0, len(t) - 1))
        ax.quiver(
            y[arrows],
            x[arrows],
            np.sin(psi[arrows]),
            np.cos(psi[arrows]),
            color=colour,
            angles="xy",
            scale=28,
            width=0.003,
            alpha=0.8,
        )
    _platform_and_currents(ax, tracks)
    ax.set(xlabel="east y [m]", ylabel="north x [m]", aspect="equal")
    ax.set_title(
        f"Plan view of {len(tracks)} logged cases (arrows: heading every 5 s)",
        loc="left",
        fontsize=10,
    )
    tidy(ax)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.09, top=0.93)
    return png(fig)


def _platform_and_currents(ax: Any, tracks: list[dict[str, Any]]) -> None:
    from matplotlib.patches import Rectangle

    for px, py in {tuple(tr["platform"]) for tr in tracks}:
        ax.add_patch(Rectangle((py - 0.6, px - 0.6), 1.2, 1.2, fc="#bbbbbb", ec="#444", zorder=3))
    currents = {tuple(tr["current"]) for tr in tracks if math.hypot(*tr["current"]) > 1e-9}
    if not currents:
        return
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    span = max(x1 - x0, y1 - y0)
    corner = (x1 - 0.12 * span, y0 + 0.12 * span)  # lower right, in (east, north)
    for vx, vy in currents:
        speed = math.hypot(vx, vy)
        k = 0.1 * span / 0.4  # 0.4 m/s draws a tenth of the view
        ax.annotate(
            "",
            xy=(corner[0] + k * vy, corner[1] + k * vx),
            xytext=corner,
            arrowprops={"arrowstyle": "->", "color": "#1f77b4", "lw": 1.2 + 2 * speed},
        )
    ax.text(corner[0], corner[1] - 0.05 * span, "current", ha="center", fontsize=8, color="#1f77b4")

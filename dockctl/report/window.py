"""A two-axis sweep as a window: success in each cell of the grid with its Wilson 95% interval,
the 90% and 50% contours, and the mean time to dock (report.html's heat maps)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dockctl.report.figures import figure, label_order, png
from dockctl.report.metrics import axis_label, wilson_interval


def sweep_heatmaps(rows: list[dict[str, Any]], axes_: list[str]) -> bytes:
    """Success rate (with its Wilson 95% interval in each cell, and the 90% and 50%
    contours: a window of the two axes) and mean time to dock over the grid of two swept
    axes."""
    return png(heatmap_figure(rows, axes_))


def heatmap_figure(rows: list[dict[str, Any]], axes_: list[str]):
    """sweep_heatmaps' figure."""
    a0, a1 = axes_
    v0 = sorted({axis_label(r["params"][a0]) for r in rows}, key=label_order)
    v1 = sorted({axis_label(r["params"][a1]) for r in rows}, key=label_order)
    ok = np.full((len(v0), len(v1)), np.nan)
    ttd, ci = np.full_like(ok, np.nan), {}
    for i, p in enumerate(v0):
        for j, q in enumerate(v1):
            cell = [
                r
                for r in rows
                if axis_label(r["params"][a0]) == p and axis_label(r["params"][a1]) == q
            ]
            if cell:
                ok[i, j] = np.mean([r["success"] for r in cell])
                ci[i, j] = wilson_interval(sum(bool(r["success"]) for r in cell), len(cell))
                t = [r["time_to_dock_s"] for r in cell if r["time_to_dock_s"] is not None]
                ttd[i, j] = np.mean(t) if t else np.nan
    maps = [(ok, "success rate [95% interval]", "RdYlGn", "{:.2f}")]
    if not np.isnan(ttd).all():
        maps.append((ttd, "mean time to dock [s]", "viridis", "{:.1f}"))
    fig, ax = figure(5.5 * len(maps), 0.9 + 0.55 * len(v0) + 1.2, 1, len(maps), squeeze=False)
    ax = ax[0]
    for k, (data, title, cmap, fmt) in enumerate(maps):
        im = ax[k].imshow(data, cmap=cmap, aspect="auto", vmin=0 if k == 0 else None)
        if k == 0:
            im.set_clim(0, 1)
            _contours(ax[k], data)
        ax[k].set_xticks(range(len(v1)), v1, fontsize=8)
        ax[k].set_yticks(range(len(v0)), v0, fontsize=8)
        ax[k].set(xlabel=a1, ylabel=a0)
        ax[k].set_title(title, loc="left", fontsize=10)
        lo, hi = im.get_clim()
        for (i, j), v in np.ndenumerate(data):
            text = "-" if math.isnan(v) else fmt.format(v)
            if k == 0 and (i, j) in ci:
                text += "\n[{:.2f}, {:.2f}]".format(*ci[i, j])
            light = not math.isnan(v) and (v - lo) / ((hi - lo) or 1) > 0.6 and k == 1
            colour = "black" if light else "white"
            ax[k].text(j, i, text, ha="center", va="center", fontsize=7, color=colour)
        fig.colorbar(im, ax=ax[k], fraction=0.05)
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.2, top=0.88, wspace=0.3)
    return fig


def _contours(ax, ok: np.ndarray) -> None:
    """The 90% and 50% success contours over the cells (drawn where the grid has two rows
    and two columns at least, and a value in each cell)."""
    if min(ok.shape) < 2 or np.isnan(ok).any() or ok.min() >= 0.9 or ok.max() < 0.5:
        return
    cs = ax.contour(ok, levels=[0.5, 0.9], colors=["black", "navy"], linewidths=1.5)
    ax.clabel(cs, fmt={0.5: "50%", 0.9: "90%"}, fontsize=8)

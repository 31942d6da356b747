"""The camera's parts of a case's constants record (sim.parts): the pattern and the camera of
model.md sec. 6, the fiducial markers and rendered optics of secs. 6.3 and 6.4, and the outage
windows a camera shares with the sensors."""

from __future__ import annotations

import functools
import math

import numpy as np

from dockctl.campaign import faults, markers
from dockctl.campaign.camera import focal_length, pattern_points
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.layout import PMAX
from dockctl.sim.core.vehicle import stacked
from dockctl.sim.timing import every


@functools.lru_cache(maxsize=64)
def _pattern(grid: int, span: float, nested_side: float) -> np.ndarray:
    return pattern_points(grid, span, nested_side)


def outages(out: np.ndarray, windows: list, s: Scenario, kind: str | None) -> int:
    """A sensor's or the camera's outage windows into out, the fault of that kind (sec. 7.1)
    after its own; how many."""
    fault = faults.window(s.faults, kind) if kind else None
    windows = [*windows, *([fault] if fault else [])]
    out[...] = 0.0  # beyond the windows: a record copied from another case's may hold its
    for j, window in enumerate(windows):
        out[..., j, :] = stacked(*window)
    return len(windows)


def camera(c: np.void, s: Scenario) -> None:
    cam = s.camera
    c["n_markers"], c["cam_rendered"], c["det_calibrated"] = 0, False, False
    if cam.pattern.markers is None:
        pts = _pattern(cam.pattern.grid, cam.pattern.span_m, cam.pattern.nested_side_m)
    else:
        pts = cam.pattern.points()
        _markers(c, s)
    if len(pts) > PMAX:
        raise ValueError(f"a pattern of {len(pts)} points: at most {PMAX}")
    c["cam_enabled"], c["dead_reckoning"] = cam.enabled, cam.dead_reckoning
    c["f"] = focal_length(cam.width_px, cam.hfov_deg)
    c["size"] = (cam.width_px, cam.height_px)
    c["centre"] = (0.5 * cam.width_px, 0.5 * cam.height_px)
    c["n_points"] = len(pts)
    c["pattern"] = 0.0
    c["pattern"][: len(pts)] = pts
    c["frame_loss"], c["hide_p"] = cam.frame_loss, cam.occlusion.per_frame
    c["water_c"] = s.water.c
    det, out = cam.detection, cam.outliers
    c["det_contrast"], c["det_threshold"] = det.contrast, det.threshold
    c["det_noise"] = det.contrast_noise
    c["point_outlier_p"], c["point_outlier_px"] = out.probability, out.magnitude_px
    c["ransac"], c["inlier_px"] = cam.fit == "ransac", cam.inlier_px
    c["cam_fails_on"] = (
        cam.frame_loss > 0
        or cam.occlusion.per_frame > 0
        or s.water.c > 0
        or c["ransac"]
        or bool(c["det_calibrated"])
    )
    c["occlusion_fraction"] = cam.occlusion.fixed_fraction
    c["frame_every"] = every(cam.frame_rate_hz or math.inf, s.dt)
    c["n_cam_outages"] = outages(c["cam_outages"], cam.outages_s, s, "camera")


def _markers(c: np.void, s: Scenario) -> None:
    """The fiducial pattern (sec. 6.3) and, for the rendered camera, its optics (sec. 6.4)."""
    cam = s.camera
    lay = markers.layout(cam.pattern.markers)
    table = lay.table()
    c["markers"] = 0.0
    c["markers"][: len(table)] = table
    c["n_markers"], c["marker_family"] = len(table), markers.FAMILIES.index(lay.family)
    c["cam_rendered"] = cam.model == "rendered"
    cal = lay.calibration
    if cal is not None and cam.detection.calibration == "pattern":
        c["det_calibrated"] = True
        c["det_sides"], c["det_contrasts"] = cal.side_edges_px, cal.contrast_edges
        c["det_found"], c["det_pixel_noise"] = cal.found, cal.pixel_noise_px
    r = cam.render
    c["optics"] = r.optics(s.water.c, lay)
    c["frame_log_every"] = r.log_every

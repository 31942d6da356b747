"""The markers found in a frame by OpenCV's ArUco detector (model.md sec. 6.4), never by code
of ours: its corners, refined to sub-pixel, become the pattern points they are by id. An id
the pattern does not hold is dropped (a real system knows its board); a wrong id that it
does hold is what it is, an outlier for the fit; a marker found twice counts once."""

from __future__ import annotations

import cv2
import numpy as np


class Detector:
    """The detector of a pattern of that family, whose ids are ids (marker i's corners are
    points 4 i .. 4 i + 3)."""

    def __init__(self, family: str, ids: np.ndarray) -> None:
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        # a window of most of a module (a bit's cell), up to 7 px: the default's 0.3 of one
        # leaves a small marker's corners unrefined (1-2 px off), and a 5 px window lets a
        # dim corner's start, a few pixels off, drift (sec. 6.4's calibration)
        params.cornerRefinementWinSize, params.relativeCornerRefinmentWinSize = 7, 0.8
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, family))
        self.detector = cv2.aruco.ArucoDetector(d, params)
        self.index = {int(m): i for i, m in enumerate(ids)}
        self.P = 4 * len(ids)

    def points(self, image: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
        """uv (P, 2) in dockctl's image coordinates (x_cv + 1/2), found (P,) bool, and the
        detections as found: (id, corners (4, 2) in OpenCV's coordinates) each."""
        corners, ids, _ = self.detector.detectMarkers(image)
        uv = np.zeros((self.P, 2))
        found = np.zeros(self.P, bool)
        seen = []
        ids = np.empty(0, int) if ids is None else np.asarray(ids).ravel()
        for k, mid in enumerate(ids.tolist()):
            quad = np.asarray(corners[k], float).reshape(4, 2)
            seen.append((mid, quad))
            i = self.index.get(mid)
            if i is None or found[4 * i]:
                continue
            uv[4 * i : 4 * i + 4] = quad + 0.5
            found[4 * i : 4 * i + 4] = True
        return uv, found, seen

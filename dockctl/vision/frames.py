"""The rendered camera's hook (model.md sec. 6.4): a ctypes callback the compiled loop calls at
each frame of a case, as it calls a plain-Python controller's hooks. It is given the true
pose (it is the camera: the plant's side) and returns what OpenCV's detector finds in the
frame it draws, never the pose. Each frame's sensor noise is drawn from its own seed of the
case's FRAMES stream, so that a case's frames depend on its seed and its frame count alone.
A logged case keeps every frame_log_every-th frame's image (JPEG) and detections."""

from __future__ import annotations

import ctypes
import traceback
from dataclasses import dataclass

import cv2
import numpy as np

from dockctl.campaign.markers import FAMILIES
from dockctl.limits import PMAX
from dockctl.sim.core.detection import N_POSE
from dockctl.vision.detect import Detector
from dockctl.vision.render import Camera, Optics, Renderer

cv2.setNumThreads(1)  # a campaign runs a worker a core: OpenCV's own threads would fight them
FRAMES = 11  # the noise stream of the frames' sensor noise (sim.navigation's streams are 0-10)
JPEG_QUALITY = 90
_P = ctypes.POINTER(ctypes.c_double)
_CAMERA_C = ctypes.CFUNCTYPE(ctypes.c_int64, _P, _P)


@dataclass(frozen=True)
class Frame:
    """A kept frame: its time [s], its JPEG and the markers found (id, corners (4, 2) in
    OpenCV's pixel coordinates)."""

    t: float
    jpeg: bytes
    found: list


def renderer(c: np.void, hidden: np.ndarray | None = None) -> tuple[Renderer, Detector]:
    """A case's renderer and detector from its packed constants; hidden: the pattern points
    (m, 2) [m] silt hides for the whole case."""
    cam = Camera(int(c["size"][0]), int(c["size"][1]), float(c["f"]))
    table = np.asarray(c["markers"][: int(c["n_markers"])])
    family = FAMILIES[int(c["marker_family"])]
    return Renderer(cam, Optics.from_array(c["optics"]), table, family, hidden), Detector(
        family, table[:, 0]
    )


def frame_seed(seed: int, n: int) -> int:
    """The sensor noise seed of a case's n-th frame (OpenCV's generator is seeded by an int)."""
    return int(np.random.SeedSequence([seed, FRAMES, n]).generate_state(1)[0]) & 0x7FFFFFFF


class CameraHook:
    """One case's camera: its address is the loop's fifth hook (core.detection.rendered)."""

    def __init__(self, c: np.void, seed: int, keep: bool, occluded: np.ndarray) -> None:
        P = int(c["n_points"])
        hidden = np.asarray(c["pattern"][:P])[np.asarray(occluded[:P]) == 1]
        self.renderer, self.detector = renderer(c, hidden)
        self.platform = np.array(c["platform"], float)
        self.seed, self.n, self.P = seed, 0, P
        self.keep_every = int(c["frame_log_every"]) if keep else 0
        self.frames: list[Frame] = []
        self.failure = ""
        self._callback = _CAMERA_C(self._call)
        self.address = ctypes.cast(self._callback, ctypes.c_void_p).value

    def _call(self, pose_p, found_p) -> int:
        try:
            return self._frame(
                np.ctypeslib.as_array(pose_p, shape=(N_POSE,)),
                np.ctypeslib.as_array(found_p, shape=(3 * PMAX,)),
            )
        except Exception:  # noqa: BLE001 - the case is the error, not the process
            self.failure = traceback.format_exc(limit=-1).strip().splitlines()[-1]
            return -1

    def _frame(self, pose: np.ndarray, out: np.ndarray) -> int:
        R = pose[4:13].reshape(3, 3)
        image = self.renderer.frame(
            R, self.platform - pose[1:4], pose[13:16], pose[16:19], frame_seed(self.seed, self.n)
        )
        uv, found, seen = self.detector.points(image)
        P = self.P
        out[: 2 * P] = uv.ravel()
        out[2 * PMAX : 2 * PMAX + P] = found
        if self.keep_every and self.n % self.keep_every == 0:
            ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
            self.frames.append(Frame(float(pose[0]), jpeg.tobytes(), seen))
        self.n += 1
        return len(seen)

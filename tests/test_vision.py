"""The rendered camera (model.md secs. 6.3, 6.4): frames of the nested ArUco pattern drawn
through water and read by OpenCV's detector, against the point model, in the loop and in
the logs."""

import base64
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from commands import dockctl, refused, write
from test_mcaplog import decoded

from dockctl.campaign.camera import Detection
from dockctl.campaign.markers import layout
from dockctl.campaign.scenario import Scenario
from dockctl.sim.mission import simulate
from dockctl.sim.pack import pack
from dockctl.vision.frames import renderer

PATTERN = layout("aruco_nested")
CLEAR = 0.1514  # Petzold's clear ocean [1/m] (camera.WATER_PRESETS)


def _case(c_water: float = CLEAR, **camera) -> Scenario:
    """The paper's docking (paper_docking.yaml) with the rendered camera and that water."""
    cam = {"model": "rendered", "pattern": {"markers": "aruco_nested"}, **camera}
    return Scenario(
        steps="docking",
        start={"x": 0.5, "y": 0.5, "heading_deg": 0},
        current={"speed": 0.0},
        camera=cam,
        water={"attenuation_per_m": c_water},
    )


def _frames(c_water: float, height: float, n: int, offset=(0.0, 0.0)):
    """n frames straight down from height above the platform's centre (offset north, east),
    each with its own noise; the detector's points and the pattern's projections."""
    rend, det = renderer(pack([_case(c_water)])[0])
    d = np.array([-offset[0], -offset[1], height])  # the platform's centre from the camera
    cam, still = rend.cam, np.zeros(3)
    uv = (PATTERN.corners() - offset) * cam.f / height + [cam.width / 2, cam.height / 2]
    return [det.points(rend.frame(np.eye(3), d, still, still, k)) for k in range(n)], uv


def test_one_metre_straight_down_in_clear_water_every_marker_and_its_corners():
    found, uv = _frames(CLEAR, 1.0, 5)
    for got, seen, markers in found:
        assert seen.all(), f"markers found: {sorted(m for m, _ in markers)}"
        assert np.linalg.norm(got - uv, axis=1).mean() < 0.5  # [px]


def test_from_the_dp_plane_turbid_water_hides_what_the_point_model_sees():
    """From the 3 m DP plane in water of 1.0 /m the detector finds (almost) no marker, while
    the point model of the default detection (sec. 6.1: C_0 = 1, C_t = 0.02) detects every
    point: its contrast exp(-3) = 0.05 clears the threshold by six of its noise's sigma."""
    clear, _ = _frames(CLEAR, 3.0, 10)
    turbid, _ = _frames(1.0, 3.0, 10)
    rate = lambda frames: np.mean([seen.mean() for _, seen, _ in frames])  # noqa: E731
    d = Detection()
    C = d.contrast * math.exp(-1.0 * 3.0)
    points = 0.5 * math.erfc((d.threshold - C) / (d.contrast_noise * math.sqrt(2)))
    assert rate(clear) == pytest.approx(0.5, abs=0.05)  # the four large markers, not the small
    assert rate(turbid) < 0.05
    assert points > 0.999  # the uncalibrated point model: by 0.95 and more it is wrong there


def test_a_rendered_docking_lands_on_the_markers_and_is_its_seed_s():
    s = _case(frame_rate_hz=15)
    a, b = simulate([s, s], seeds=[3, 3], record=True)
    assert a.outcome == "docked" and a.landing_offset_m < 0.02
    assert a.frames and len(a.frames) == len(b.frames)
    assert a.trajectory["visible_points"].max() == 32
    for x, y in zip(a.frames, b.frames, strict=True):
        assert x.jpeg == y.jpeg
    assert np.array_equal(a.trajectory["x"], b.trajectory["x"])


RENDERED = """\
name: rendered
seed: 4
base:
  steps: docking
  start: {x: 0.5, y: 0.5, heading_deg: 0}
  current: {speed: 0.0}
  water: {preset: clear_ocean}
  camera: {model: rendered, pattern: {markers: aruco_nested}, frame_rate_hz: 10,
           render: {log_every: 5}}
"""


def test_a_logged_rendered_case_shows_its_frames_and_what_was_found(tmp_path):
    r = dockctl("run", write(tmp_path, RENDERED), "-o", tmp_path / "run", "--logs", "all", "-q")
    assert r.returncode == 0, r.stdout + r.stderr
    (log,) = (tmp_path / "run" / "logs").glob("*.mcap")
    msgs = decoded(log)  # every message against its official schema
    images = [d for topic, name, _, d in msgs if topic == "/camera/image"]
    notes = [d for topic, name, _, d in msgs if topic == "/camera/annotations"]
    names = {topic: name for topic, name, _, _ in msgs}
    assert names["/camera/image"] == "foxglove.CompressedImage"
    assert names["/camera/annotations"] == "foxglove.ImageAnnotations"
    assert len(images) == len(notes) > 10
    img = cv2.imdecode(np.frombuffer(base64.b64decode(images[0]["data"]), np.uint8), 0)
    assert img.shape == (480, 640) and images[0]["format"] == "jpeg"
    first = notes[0]
    assert {t["text"] for t in first["texts"]} <= {str(i) for i in range(8)}
    assert len(first["texts"]) >= 4  # the large markers from the DP plane


def test_the_ros2_form_carries_the_frames_that_rosbags_reads(tmp_path):
    rosbags = pytest.importorskip("rosbags.highlevel")
    r = dockctl(
        "run",
        write(tmp_path, RENDERED),
        "-o",
        tmp_path / "run",
        "--logs",
        "all",
        "-q",
        "--log-format",
        "ros2",
    )
    assert r.returncode == 0, r.stdout + r.stderr
    (log,) = (tmp_path / "run" / "logs").glob("*.mcap")
    names = {topic: name for topic, name, _, _ in decoded(log)}  # against Foxglove's schemas
    assert names["/camera/image"] == "foxglove_msgs/msg/CompressedImage"
    assert names["/camera/annotations"] == "foxglove_msgs/msg/ImageAnnotations"
    with rosbags.AnyReader([log]) as reader:
        [(c, _, raw)] = [m for m in reader.messages() if m[0].topic == "/camera/image"][:1]
        image = reader.deserialize(raw, c.msgtype)
        notes = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/camera/annotations"
        ]
    img = cv2.imdecode(np.frombuffer(bytes(image.data), np.uint8), 0)
    assert img.shape == (480, 640) and image.format == "jpeg"
    assert len(notes[0].texts) >= 4 and notes[0].points[0].type == 2


@pytest.mark.parametrize(
    "camera, says",
    [
        ("{model: rendered}", "name camera.pattern.markers"),
        ("{pattern: {markers: checkerboard}}", "no such pattern 'checkerboard'"),
    ],
)
def test_a_camera_it_cannot_render_is_located(tmp_path, camera, says):
    f = write(tmp_path, f"name: bad\nbase:\n  camera: {camera}\n")
    out = refused(f)
    assert says in out and "c.yaml:3:" in out, out


def test_a_camera_that_fails_ends_its_case_with_what_it_said(monkeypatch):
    from dockctl.sim.core.hooks import PluginError
    from dockctl.vision import render

    def broken(self, *args):
        raise RuntimeError("no frame")

    monkeypatch.setattr(render.Renderer, "frame", broken)
    with pytest.raises(
        PluginError, match="the rendered camera failed at t = 0 s: RuntimeError: no frame"
    ):
        simulate([_case(frame_rate_hz=15)])


def _point_frames(calibration: str, c_water: float, h: float, n: int = 200) -> float:
    """The share of the pattern's points the point model finds from h straight down, each
    frame with its own failure draws."""
    from test_water import shoot

    from dockctl.sim.core.layout import N_DRAWS

    c = pack([_case(c_water, model="points", detection={"calibration": calibration})])[0]
    rng = np.random.default_rng(5)
    return float(np.mean([shoot(c, h, u=rng.random(N_DRAWS))[3]["n_vis"] for _ in range(n)])) / 32


def test_the_calibrated_point_model_reads_the_pattern_as_the_pixels_do():
    """From the DP plane in clear water the detector finds the four large markers (half the
    points) and the calibrated point model about as many; in water of 1.0 /m none, and the
    calibrated model none, where the uncalibrated one finds every point."""
    cal = PATTERN.calibration
    assert cal is not None and "calibrate-camera" in cal.fitted
    clear, turbid = _point_frames("pattern", CLEAR, 3.0), _point_frames("pattern", 1.0, 3.0)
    assert clear == pytest.approx(0.5, abs=0.15)
    assert turbid < 0.02
    assert _point_frames("none", 1.0, 3.0) == 1.0


def test_a_calibrated_pattern_gives_its_corners_its_own_pixel_noise():
    from dockctl.sim.navigation import noise_plans

    plans = noise_plans(
        pack(
            [
                _case(model="points", pixel_noise_px=1.5),
                _case(model="points", pixel_noise_px=1.5, detection={"calibration": "none"}),
                _case(pixel_noise_px=1.5),
            ]
        )
    )
    assert [p[1] for p in plans] == [PATTERN.calibration.pixel_noise_px, 1.5, 0.0]


@pytest.mark.slow
def test_calibrate_camera_fits_what_the_detector_finds(tmp_path):
    from dockctl.campaign.markers import Calibration

    r = dockctl("calibrate-camera", "--frames", "1", "-o", tmp_path / "cal.yaml")
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "height  water  in view  pixels  calibrated  uncalibrated"
    rows = [line.split() for line in lines[1:41]]
    assert len(rows) == 40 and all(row[1] == "m" for row in rows)
    pixels, calibrated, plain = (np.array([float(r[k]) for r in rows]) for k in (4, 5, 6))
    # the fit is of these frames' shares: close in every cell; the contrast model is far off
    assert np.abs(calibrated - pixels).max() < 0.2
    assert np.abs(plain - pixels).max() > 0.9
    cal = Calibration.model_validate(
        __import__("yaml").safe_load((tmp_path / "cal.yaml").read_text())["calibration"]
    )
    assert 0.1 < cal.pixel_noise_px < 0.5


def test_calibrate_camera_names_the_patterns_it_has():
    r = dockctl("calibrate-camera", "checkerboard")
    assert r.returncode == 2
    assert "calibrate-camera: no such pattern 'checkerboard' (shipped: aruco_nested)" in r.stderr


def test_a_rendered_campaigns_batches_have_the_time_of_their_frames():
    """A batch's deadline counts a rendered case's frames at ten times a frame's cost: the
    most it draws, its longest time limit at its frame rate (every step where none is set),
    none where no case renders (a batch of rendered rough_sea.yaml cases ran past the
    deadline of the core's steps alone and failed)."""
    from dockctl.campaign.load import load
    from dockctl.runner.local import FRAME_S, rendered_frames

    rendered = ("camera.model=rendered", "camera.pattern.markers=aruco_nested")
    rough = Path(__file__).resolve().parent.parent / "scenarios" / "rough_sea.yaml"
    paper = rough.with_name("paper_docking.yaml")
    assert rendered_frames(load(rough).campaign) == 0.0
    assert rendered_frames(load(rough, rendered).campaign) == 200 * 15
    assert rendered_frames(load(paper, rendered).campaign) == 300 / 0.01
    assert FRAME_S >= 10 * 0.005  # ten times the bench's frame

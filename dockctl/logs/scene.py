"""The 3D scene of a case's log (/scene, foxglove.SceneUpdate): the platform with its pattern,
the vehicle, the current, the DP target and the trajectory so far, in NED under an ENU
display frame."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from dockctl.campaign.camera import pattern_points
from dockctl.campaign.scenario import Scenario
from dockctl.logs import cdr, ros2
from dockctl.logs.channels import cdr_channel, json_channel
from dockctl.logs.mcap import McapFile

SCENE_RATE_HZ = 2.0  # the scene carries the growing trajectory line: a few Hz is enough
TRAIL_RATE_HZ = 5.0  # points per second of the trajectory line
# at most this many points in one scene's line (a longer line is thinned evenly): each scene
# carries the line so far, so without a bound a long mission's log grows as its square
MAX_TRAIL_POINTS = 500
_POINT = '{"x":%.9g,"y":%.9g,"z":%.9g}'


def _pose(p: Iterable[float], q: Iterable[float] = (0.0, 0.0, 0.0, 1.0)) -> dict[str, Any]:
    x, y, z = p
    qx, qy, qz, qw = q
    return {
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
    }


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _entity(ts: dict, frame: str, eid: str, locked: bool = False, **prims) -> dict[str, Any]:
    e = {
        "timestamp": ts,
        "frame_id": frame,
        "id": eid,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": locked,
        "metadata": [],
    }
    for kind in (
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ):
        e[kind] = prims.get(kind, [])
    return e


# NED below an ENU display frame: the 3D panel shows the seabed down and the vehicle upright.
_NED_IN_WORLD = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)


_TS, _TRAIL, _ARROWS = "__timestamp__", "__trail__", "__arrows__"


def scene_template(s: Scenario, current: np.ndarray | None) -> str:
    """The /scene message with placeholders for its timestamp, the trajectory's points and,
    with current None (a current that varies), the current's arrow.

    Everything else is the same in every update, so it is serialised once per case.
    """
    arrows = _ARROWS if current is None else current
    doc = json.dumps(_scene(_TS, s, arrows, _TRAIL), allow_nan=False, separators=(",", ":"))
    doc = doc.replace(f'"{_TS}"', "%(ts)s").replace(f'"{_TRAIL}"', "[%(trail)s]")
    return doc.replace(f'"{_ARROWS}"', "%(arrows)s")


def _dp(s: Scenario) -> tuple[float, float, float]:
    pf = s.platform
    return (pf.x, pf.y, pf.depth_m - pf.z_r)


def _scene(ts: Any, s: Scenario, current: Any, trail: Any) -> dict[str, Any]:
    return {"deletions": [], "entities": _fixed(ts, s) + _moving(ts, s, current, trail)}


def _fixed(ts: Any, s: Scenario) -> list[dict[str, Any]]:
    """The scene's entities that only their timestamp changes: the platform and the vehicle
    (which its frame moves)."""
    return [_platform(ts, s), _vehicle(ts)]


def _moving(ts: Any, s: Scenario, current: Any, trail: Any) -> list[dict[str, Any]]:
    """The rest: the current's arrow, the DP target and the trajectory so far."""
    dp = _dp(s)
    arrows = current if isinstance(current, str) else _current_arrow(dp, current)
    return [
        _entity(ts, "ned", "current", arrows=arrows),
        _entity(ts, "ned", "dp_target", spheres=[_sphere(dp, 0.1, _color(0.1, 0.9, 0.3))]),
        _trajectory(ts, trail),
    ]


def _cylinder(pose: dict, x: float, y: float, z: float, color: dict) -> dict[str, Any]:
    size = {"x": x, "y": y, "z": z}
    return {"pose": pose, "size": size, "bottom_scale": 1.0, "top_scale": 1.0, "color": color}


def _sphere(at: Iterable[float], d: float, color: dict) -> dict[str, Any]:
    return {"pose": _pose(at), "size": {"x": d, "y": d, "z": d}, "color": color}


def _arrow(pose: dict, shaft: tuple[float, float], head: tuple[float, float], color: dict) -> dict:
    """An arrow: shaft (length, diameter), head (length, diameter)."""
    return {
        "pose": pose,
        "shaft_length": shaft[0],
        "shaft_diameter": shaft[1],
        "head_length": head[0],
        "head_diameter": head[1],
        "color": color,
    }


def _platform(ts: Any, s: Scenario) -> dict[str, Any]:
    """The charging platform: a disc with the camera pattern's points on it."""
    pf, pat = s.platform, s.camera.pattern
    radius = max(0.6, 0.75 * pat.span_m)
    disc = _cylinder(
        _pose((pf.x, pf.y, pf.depth_m + 0.025)),
        2 * radius,
        2 * radius,
        0.05,
        _color(0.55, 0.55, 0.6),
    )
    dots = [
        _sphere((pf.x + a, pf.y + b, pf.depth_m - 0.01), 0.04, _color(0.05, 0.05, 0.05))
        for a, b in pattern_points(pat.grid, pat.span_m, pat.nested_side_m)
    ]
    return _entity(ts, "ned", "platform", cylinders=[disc], spheres=dots)


def _vehicle(ts: Any) -> dict[str, Any]:
    """The hull along x_b (a cylinder's axis is its z) and the camera's optical axis, +z_b."""
    half = math.sqrt(0.5)
    hull = _cylinder(
        _pose((0.0, 0.0, 0.0), (0.0, half, 0.0, half)), 0.22, 0.22, 0.9, _color(0.95, 0.75, 0.1)
    )
    axis = _arrow(
        _pose((0.0, 0.0, 0.1), (0.0, -half, 0.0, half)),
        (0.3, 0.02),
        (0.08, 0.05),
        _color(0.2, 0.8, 1.0),
    )
    return _entity(ts, "vehicle", "vehicle", locked=True, cylinders=[hull], arrows=[axis])


def _current_arrow(dp: tuple[float, float, float], current: np.ndarray) -> list[dict]:
    """The current, an arrow 1 m above the hold point, 4 m long per m/s (none if still)."""
    speed = float(np.hypot(*current))
    if speed <= 0:
        return []
    heading = math.atan2(current[1], current[0])
    pose = _pose(
        (dp[0], dp[1], dp[2] - 1.0), (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
    )
    return [_arrow(pose, (4.0 * speed, 0.05), (0.25, 0.15), _color(0.1, 0.4, 1.0))]


def _trajectory(ts: Any, trail: Any) -> dict[str, Any]:
    line = {
        "type": 0,
        "pose": _pose((0.0, 0.0, 0.0)),
        "thickness": 0.03,
        "scale_invariant": False,
        "points": trail,
        "color": _color(1.0, 0.3, 0.2),
        "colors": [],
        "indices": [],
    }
    return _entity(ts, "ned", "trajectory", lines=[line])


def scene_channel(
    w: McapFile,
    tf: int,
    log: np.ndarray,
    xyz: np.ndarray,
    s: Scenario,
    current: np.ndarray,
    dt_rec: float,
    ros: bool = False,
) -> None:
    """/scene at SCENE_RATE_HZ (and the last record), each with the trajectory line so far
    and the current at the vehicle (T, 2), and the world to ned transform on /tf at the same
    times (in the ROS 2 form, foxglove_msgs/msg/SceneUpdate and tf2_msgs/msg/TFMessage)."""
    T = len(log)
    steps = np.arange(T)
    scene_every = max(1, round(1.0 / (SCENE_RATE_HZ * dt_rec)))
    trail_every = max(1, round(1.0 / (TRAIL_RATE_HZ * dt_rec)))
    varies = T > 0 and bool((current != current[0]).any())
    at = np.flatnonzero((steps % scene_every == 0) | (steps == T - 1))
    x, y, z, qw = _NED_IN_WORLD
    ned = np.tile([[x, y, z, qw]], (len(at), 1))
    if ros:
        scenes = _ros_scenes(s, log[at], at, xyz, current, varies, trail_every)
        meta = ros2.CHANNEL_METADATA
        w.messages(cdr_channel(w, "/scene", ros2.SCENE_UPDATE, meta), log[at], scenes)
        origin = ros2.tf_messages(log[at], "world", "ned", 0 * ned[:, :3], ned)
        w.fixed_messages(tf, log[at], origin)
        return
    pos = xyz.tolist()
    sec_nsec = [divmod(t, 1_000_000_000) for t in log.tolist()]
    trail_points = [_POINT % tuple(q) for q in pos[::trail_every]]  # each formatted once
    scene_tmpl = scene_template(s, None if varies else current[0] if T else np.zeros(2))
    scene = []
    for k in at.tolist():
        points = ",".join(thinned(trail_points[: k // trail_every + 1]))
        if k % trail_every:
            points += "," + _POINT % tuple(pos[k])
        stamp = '{"sec":%d,"nsec":%d}' % sec_nsec[k]
        fill = {"ts": stamp, "trail": points}
        if varies:
            arrow = _current_arrow(_dp(s), current[k])
            fill["arrows"] = json.dumps(arrow, allow_nan=False, separators=(",", ":"))
        scene.append((scene_tmpl % fill).encode())
    w.messages(json_channel(w, "/scene", "foxglove.SceneUpdate"), log[at], scene)
    w.fixed_messages(
        tf, log[at], cdr.frame_transforms(log[at], "world", "ned", 0 * ned[:, :3], ned)
    )


def _ros_scenes(
    s: Scenario,
    log: np.ndarray,
    at: np.ndarray,
    xyz: np.ndarray,
    current: np.ndarray,
    varies: bool,
    trail_every: int,
) -> list[bytes]:
    """The scenes of the default form (the same entities and trajectory line) in CDR; the
    entities that only their timestamps change are encoded once."""
    trail = xyz[::trail_every]
    zero = {"sec": 0, "nanosec": 0}
    scene = ros2.SceneUpdates(_ros_times(_fixed(zero, s)))
    out = []
    for t, k in zip(log.tolist(), at.tolist(), strict=True):
        kept = thinned(list(range(k // trail_every + 1)))
        line = trail[kept] if k % trail_every == 0 else np.vstack([trail[kept], xyz[k]])
        stamp = dict(zip(("sec", "nanosec"), divmod(t, 1_000_000_000), strict=True))
        out.append(scene.message(stamp, _ros_times(_moving(stamp, s, current[k], line))))
    return out


def _ros_times(entities: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """builtin_interfaces/Duration says nanosec where Foxglove's JSON says nsec."""
    for e in entities:
        e["lifetime"] = {"sec": 0, "nanosec": 0}
    return entities


def thinned(points: list) -> list:
    """The trajectory line's points, at most about MAX_TRAIL_POINTS of them, the last kept."""
    if len(points) <= MAX_TRAIL_POINTS:
        return points
    stride = -(-len(points) // MAX_TRAIL_POINTS)
    kept = points[::stride]
    return kept if (len(points) - 1) % stride == 0 else [*kept, points[-1]]

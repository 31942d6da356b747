"""One MCAP file per case, ready for Foxglove: 3D scene, every signal, events and the scenario.

Every channel is built for all its messages at once: the pose channels in the ROS 2 form of
Foxglove's FrameTransform and PoseInFrame and the plot channels as flat ROS 2 messages (CDR,
numpy arrays, cdr.py), the scene and the events as JSON under Foxglove's official JSON Schemas
(embedded from @foxglove/schemas). Numbers are finite. mcapfile.py assembles the file, which
appears under its name only when complete (fsutil.atomic_write). Log times are EPOCH_NS plus
the time since the mission's start.
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.reader import make_reader

from dockctl import __version__, cdr, mcapfile
from dockctl.errors import LogError
from dockctl.fsutil import RefusedError, atomic_write, open_regular
from dockctl.mcapfile import McapFile
from dockctl.metrics import failure_reason
from dockctl.scenario import DOCKING_PARAMS, PREDOCK_PARAMS, Scenario
from dockctl.sim.pack import pattern_points
from dockctl.sim.result import CHANNELS, CaseResult
from dockctl.vehicle import ACTUATORS

FOXGLOVE = json.loads(
    resources.files("dockctl").joinpath("data/foxglove_schemas.json").read_text("utf-8")
)["schemas"]
SCENE_RATE_HZ = 2.0  # the scene carries the growing trajectory line: a few Hz is enough
TRAIL_RATE_HZ = 5.0  # points per second of the trajectory line
# at most this many points in one scene's line (a longer line is thinned evenly): each scene
# carries the line so far, so without a bound a long mission's log grows as its square
MAX_TRAIL_POINTS = 500
LOG_BYTES_PER_SAMPLE = 330  # a recorded sample's share of a log, measured (3600 s at 50 Hz)
ATTACHMENT = "scenario.yaml"
# Log times are the time since the mission's start from this epoch, 2024-01-01T00:00:00Z, so
# that Foxglove shows a plausible date and the mission clock in its seconds.
EPOCH_NS = 1_704_067_200 * 1_000_000_000
# Slowly varying signals are published at a lower rate (Hz); /mission also at every change.
SLOW_TOPICS = {"/observer": 10.0, "/estimates": 10.0, "/mission": 1.0}
# A step's own signals are published while the mission is in that step (they are zero outside).
PHASE_TOPICS = {"/predock": 1, "/docking": 2}
_UNITS = dict(CHANNELS)
_PHASES = {1: "pre-docking (step 1)", 2: "visual-servo docking (step 2)", 3: "done"}

# Custom topics: (schema name, description, fields). A field is (name in the message, recorded
# channel or None for a per-case constant, JSON type, description).
_F = tuple[str, str | None, str, str]


def _fields(names: Iterable[str], kind: str = "number") -> list[_F]:
    return [(n, n, kind, _UNITS[n]) for n in names]


CUSTOM: dict[str, tuple[str, str, list[_F]]] = {
    "/vehicle/state": (
        "dockctl/msg/VehicleState",
        "Pose eta (NED, ZYX Euler), velocity relative to the water nu_r, ground velocity (body).",
        _fields(("x", "y", "z", "phi", "theta", "psi", "u_r", "v_r", "w", "p", "q", "r"))
        + _fields(("u_g", "v_g", "w_g")),
    ),
    "/control/forces": (
        "dockctl/msg/Forces",
        "Commanded and applied (saturated) thrust; saturated flags are 1 while |command| > bound.",
        _fields(f"{a}_cmd" for a in ACTUATORS)
        + _fields(ACTUATORS)
        + _fields((f"{a}_saturated" for a in ACTUATORS), "integer"),
    ),
    "/predock": (
        "dockctl/msg/Predock",
        "Step 1: distance and bearing errors, virtual controls and tracking errors.",
        _fields(("eps", "gamma", "alpha_u", "alpha_r", "z_u", "z_r")),
    ),
    "/observer": (
        "dockctl/msg/Observer",
        "Current observer (19) and the true current beside it.",
        _fields(("x_hat", "y_hat", "v_wx_hat", "v_wy_hat"))
        # ROS 2 field names are lower case: V_w is v_w in the log
        + [("v_w_hat", "V_w_hat", "number", _UNITS["V_w_hat"])]
        + _fields(("psi_w_hat",))
        + [
            ("v_wx", None, "number", "true current, north [m/s]"),
            ("v_wy", None, "number", "true current, east [m/s]"),
            ("v_w", None, "number", "true current speed [m/s]"),
            ("psi_w", None, "number", "true current direction [rad]"),
        ],
    ),
    "/estimates": (
        "dockctl/msg/Estimates",
        "Adaptive parameter estimates theta^ (step 1) and theta^_v (step 2) with the truth.",
        [(f"theta_hat_{p}", f"theta_hat_{p}", "number", "step-1 estimate") for p in PREDOCK_PARAMS]
        + [(f"theta_true_{p}", None, "number", "step-1 truth") for p in PREDOCK_PARAMS]
        + [
            (f"theta_v_hat_{p}", f"theta_v_hat_{p}", "number", "step-2 estimate")
            for p in DOCKING_PARAMS
        ]
        + [(f"theta_v_true_{p}", None, "number", "step-2 truth") for p in DOCKING_PARAMS],
    ),
    "/docking": (
        "dockctl/msg/Docking",
        "Step 2: visual error e = P_r - P, virtual controls, tracking errors and the camera fit.",
        _fields(("e_u", "e_v", "e_w", "alpha_u2", "alpha_p", "alpha_w", "z_u2", "z_p", "z_w"))
        + _fields(("target_seen", "visible_points"), "integer")
        + _fields(("residual_px",)),
    ),
    "/mission": (
        "dockctl/msg/Mission",
        "Mission phase: 1 pre-docking, 2 visual-servo docking, 3 done.",
        _fields(("phase",), "integer"),
    ),
}


def custom_msgdef(topic: str) -> str:
    """The channel's ros2msg definition: a flat message of numbers, one line a field."""
    _, description, fields = CUSTOM[topic]
    lines = [f"# {description}", "float64 t  # time since the mission's start [s]"]
    lines += [f"{_ROS[kind]} {f}  # {desc}" for f, _, kind, desc in fields]
    return "\n".join(lines) + "\n"


# float32: seven digits are far below what a plot shows, and half the bytes of float64 (which
# zstd barely compresses); t stays float64
_ROS = {"number": "float32", "integer": "int32"}
_NUMPY = {"number": "<f4", "integer": "<i4"}


def cdr_dtype(topic: str) -> np.dtype:
    """The CDR layout of the channel's messages (cdr.layout): t, then each field."""
    fields = CUSTOM[topic][2]
    return cdr.layout([("t", "<f8")] + [(f, _NUMPY[kind]) for f, _, kind, _ in fields])


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _finite(a: np.ndarray) -> np.ndarray:
    """Signals of a diverged case can be huge or non-finite; JSON carries finite numbers only."""
    return np.nan_to_num(np.clip(a, -1e300, 1e300), nan=0.0)


def _quaternions(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of R_zyx(phi, theta, psi), (T, 4)."""
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cp, sp = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
            cf * ct * cp + sf * st * sp,
        ],
        axis=1,
    )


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


_TS, _TRAIL = "__timestamp__", "__trail__"


def scene_template(s: Scenario, current: np.ndarray) -> str:
    """The /scene message with placeholders for its timestamp and the trajectory's points.

    Everything but the growing trajectory line is the same in every update, so it is
    serialised once per case.
    """
    doc = json.dumps(_scene(_TS, s, current, _TRAIL), allow_nan=False, separators=(",", ":"))
    return doc.replace(f'"{_TS}"', "%(ts)s").replace(f'"{_TRAIL}"', "[%(trail)s]")


def _scene(ts: Any, s: Scenario, current: np.ndarray, trail: Any) -> dict[str, Any]:
    pf = s.platform
    dp = (pf.x, pf.y, pf.depth_m - pf.z_r)
    entities = [
        _platform(ts, s),
        _vehicle(ts),
        _entity(ts, "ned", "current", arrows=_current_arrow(dp, current)),
        _entity(ts, "ned", "dp_target", spheres=[_sphere(dp, 0.1, _color(0.1, 0.9, 0.3))]),
        _trajectory(ts, trail),
    ]
    return {"deletions": [], "entities": entities}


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


def _events(
    tr: dict[str, np.ndarray], r: CaseResult, row: dict[str, Any], ns: np.ndarray
) -> list[tuple[int, int, str]]:
    """(log time [ns], level, message) of the case's events."""
    out = [(0, 2, "start")]
    if r.switch_time_s is not None:
        out.append((round(r.switch_time_s * 1e9), 2, "switch to step 2 (visual-servo docking)"))
    in2 = tr["phase"] == 2
    seen = (tr["target_seen"] > 0) & in2
    for k in np.flatnonzero(in2[1:] & (seen[1:] != seen[:-1]) & in2[:-1]) + 1:
        out.append(
            (
                int(ns[k]),
                3 if not seen[k] else 2,
                "target seen" if seen[k] else "target lost from view",
            )
        )
    for a in ACTUATORS:
        sat = tr[f"{a}_saturated"] > 0
        edges = np.flatnonzero(np.diff(sat.astype(int))) + 1
        if sat[0]:
            edges = np.concatenate([[0], edges])
        for k in edges:
            begin = bool(sat[k])
            msg = f"{a} saturation {'begins' if begin else 'ends'}"
            out.append((int(ns[k]), 3 if begin else 2, msg))
    end = round(r.end_time_s * 1e9)
    if r.outcome in ("docked", "missed_platform", "hard_landing", "tilted_landing"):
        out.append(
            (
                end,
                2,
                f"touchdown: offset {r.landing_offset_m:.4f} m, vertical speed "
                f"{r.touchdown_speed_mps:.3f} m/s",
            )
        )
    level = 2 if r.success else 4
    why = "" if r.success else f" ({failure_reason(row)})"
    out.append((end, level, f"outcome: {r.outcome}{why}"))
    return sorted(out, key=lambda e: e[0])


def reproduction_yaml(case_id: str, seed: int, scenario: Scenario) -> str:
    """A campaign of this one case with its own seed: `dockctl run` on it reproduces the case."""
    doc = {"name": case_id, "case_seeds": [seed], "base": scenario.model_dump(mode="json")}
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml: the same text, faster
    return "# dockctl reproduction of one case\n" + yaml.dump(doc, Dumper=dumper, sort_keys=False)


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, str]:
    out: dict[str, str] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = json.dumps(v)
    return out


@dataclass(frozen=True)
class LoggedCase:
    """Who a log belongs to: the case, its seed, its campaign and the scenario it ran."""

    id: str
    seed: int
    campaign: str
    params: dict[str, Any]  # swept and drawn values, by dotted path
    scenario: Scenario


class CaseLog:
    """One case's MCAP log, a context manager: the file appears under its name (atomically,
    fsynced) only when the with block ends without an exception, and never half-written.

        with CaseLog(path, case) as log:
            log.write(result, row)
    """

    def __init__(self, path: Path | None, case: LoggedCase):
        self.path, self.case = path, case  # path None: the bytes stay in .data
        self._file: McapFile | None = None
        self.data: bytes | None = None

    def __enter__(self) -> CaseLog:
        self._file = McapFile(profile="", library=f"dockctl {__version__}")
        return self

    def __exit__(self, kind: type | None, exc: BaseException | None, tb: Any) -> None:
        data, self._file = (self._file.bytes() if kind is None else None), None
        if data is None:
            return
        if self.path is None:
            self.data = data
            return
        try:
            atomic_write(self.path, data)
        except OSError as e:
            raise LogError(f"{self.path}: cannot write the log ({e.strerror})") from None

    def write(self, r: CaseResult, row: dict[str, Any]) -> None:
        """The case's messages, metadata and reproduction attachment."""
        w, case = self._file, self.case
        assert w is not None, "CaseLog.write outside its with block"
        tr = {k: _finite(v) for k, v in r.trajectory.items()}
        ns = np.round(tr["t"] * 1e9).astype(np.int64)
        _write_messages(w, tr, ns, case.scenario, r, row)
        w.add_metadata("scenario", _flat(case.scenario.model_dump(mode="json")))
        w.add_metadata(
            "case",
            {
                "id": case.id,
                "seed": str(case.seed),
                "campaign": case.campaign,
                "params": json.dumps(case.params),
            },
        )
        w.add_metadata("dockctl", {"version": __version__, "epoch_ns": str(EPOCH_NS)})
        w.add_metadata("outcome", _flat({k: v for k, v in row.items() if k not in _NOT_OUTCOME}))
        data = reproduction_yaml(case.id, case.seed, case.scenario).encode()
        w.add_attachment(ATTACHMENT, "application/yaml", data, log_time=EPOCH_NS)


_NOT_OUTCOME = ("log", "log_error")  # where the log is, not how the case ended
_POINT = '{"x":%.9g,"y":%.9g,"z":%.9g}'


def _write_messages(
    w: McapFile, tr: dict, ns: np.ndarray, s: Scenario, r: CaseResult, row: dict[str, Any]
) -> None:
    """Every channel's messages at once: the plot channels as CDR arrays, the Foxglove ones
    as JSON. Log times are EPOCH_NS plus the time since the mission's start."""
    log = ns + EPOCH_NS
    steps = np.arange(len(ns))
    dt_rec = float(np.median(np.diff(tr["t"]))) if len(ns) > 1 else 1.0
    _plot_channels(w, tr, log, r, steps, dt_rec)
    xyz = np.stack([tr["x"], tr["y"], tr["z"]], axis=1)
    tf = _pose_channels(w, tr, log, xyz)
    _scene_channel(w, tf, log, xyz, s, r, dt_rec)
    _event_channel(w, tr, r, row, ns)


def _json_channel(w: McapFile, topic: str, schema_name: str) -> int:
    schema = _FOXGLOVE_TEXT[schema_name]
    return w.channel(topic, "json", w.schema(schema_name, "jsonschema", schema))


def _cdr_channel(w: McapFile, topic: str, msgdef: tuple[str, str]) -> int:
    return w.channel(topic, "cdr", w.schema(msgdef[0], "ros2msg", msgdef[1].encode()))


def _pose_channels(w: McapFile, tr: dict, log: np.ndarray, xyz: np.ndarray) -> int:
    """/tf (ned to vehicle) and /vehicle/pose at every record; the /tf channel's id."""
    quat = _quaternions(tr["phi"], tr["theta"], tr["psi"])
    tf = _cdr_channel(w, "/tf", cdr.FRAME_TRANSFORM)
    w.fixed_messages(tf, log, cdr.frame_transforms(log, "ned", "vehicle", xyz, quat))
    pose = _cdr_channel(w, "/vehicle/pose", cdr.POSE_IN_FRAME)
    w.fixed_messages(pose, log, cdr.poses_in_frame(log, "ned", xyz, quat))
    return tf


def _scene_channel(
    w: McapFile,
    tf: int,
    log: np.ndarray,
    xyz: np.ndarray,
    s: Scenario,
    r: CaseResult,
    dt_rec: float,
) -> None:
    """/scene at SCENE_RATE_HZ (and the last record), each with the trajectory line so far,
    and the world to ned transform on /tf at the same times."""
    T = len(log)
    steps = np.arange(T)
    pos = xyz.tolist()
    sec_nsec = [divmod(t, 1_000_000_000) for t in log.tolist()]
    scene_every = max(1, round(1.0 / (SCENE_RATE_HZ * dt_rec)))
    trail_every = max(1, round(1.0 / (TRAIL_RATE_HZ * dt_rec)))
    trail_points = [_POINT % tuple(q) for q in pos[::trail_every]]  # each formatted once
    scene_tmpl = scene_template(s, r.current_n)
    at = np.flatnonzero((steps % scene_every == 0) | (steps == T - 1))
    scene = []
    for k in at.tolist():
        points = ",".join(_thinned(trail_points[: k // trail_every + 1]))
        if k % trail_every:
            points += "," + _POINT % tuple(pos[k])
        stamp = '{"sec":%d,"nsec":%d}' % sec_nsec[k]
        scene.append((scene_tmpl % {"ts": stamp, "trail": points}).encode())
    w.messages(_json_channel(w, "/scene", "foxglove.SceneUpdate"), log[at], scene)
    x, y, z, qw = _NED_IN_WORLD
    ned = np.tile([[x, y, z, qw]], (len(at), 1))
    w.fixed_messages(
        tf, log[at], cdr.frame_transforms(log[at], "world", "ned", 0 * ned[:, :3], ned)
    )


def _event_channel(
    w: McapFile, tr: dict, r: CaseResult, row: dict[str, Any], ns: np.ndarray
) -> None:
    """/events: the case's events as foxglove.Log messages."""
    events = _events(tr, r, row, ns)
    times = np.array([t for t, _, _ in events], dtype=np.int64) + EPOCH_NS
    logs = [
        _json(
            {
                "timestamp": _time(int(t)),
                "level": level,
                "message": msg,
                "name": "dockctl",
                "file": "",
                "line": 0,
            }
        )
        for t, (_, level, msg) in zip(times.tolist(), events, strict=True)
    ]
    w.messages(_json_channel(w, "/events", "foxglove.Log"), times, logs)


_FOXGLOVE_TEXT = {name: json.dumps(schema).encode() for name, schema in FOXGLOVE.items()}


def _thinned(points: list[str]) -> list[str]:
    """The trajectory line's points, at most about MAX_TRAIL_POINTS of them, the last kept."""
    if len(points) <= MAX_TRAIL_POINTS:
        return points
    stride = -(-len(points) // MAX_TRAIL_POINTS)
    kept = points[::stride]
    return kept if (len(points) - 1) % stride == 0 else [*kept, points[-1]]


def _json(msg: dict) -> bytes:
    return json.dumps(msg, allow_nan=False, separators=(",", ":")).encode()


def _plot_channels(
    w: McapFile, tr: dict, log: np.ndarray, r: CaseResult, steps: np.ndarray, dt_rec: float
) -> None:
    """The plot channels (CUSTOM): each built for all its messages at once with numpy."""
    T = len(log)
    constants = {"v_wx": r.current_n[0], "v_wy": r.current_n[1]}
    constants["v_w"] = float(np.hypot(*r.current_n))
    constants["psi_w"] = float(math.atan2(r.current_n[1], r.current_n[0]))
    constants.update(
        {f"theta_true_{p}": v for p, v in zip(PREDOCK_PARAMS, r.theta_true, strict=True)}
    )
    constants.update(
        {f"theta_v_true_{p}": v for p, v in zip(DOCKING_PARAMS, r.theta_v_true, strict=True)}
    )
    phase = tr["phase"].astype(int)
    changed = np.concatenate([[True], phase[1:] != phase[:-1]])
    for topic, (name, _, fields) in CUSTOM.items():
        stride = max(1, round(1.0 / (SLOW_TOPICS.get(topic, math.inf) * dt_rec)))
        due = (steps % stride == 0) | (steps == T - 1)
        if topic == "/mission":
            due |= changed
        if topic in PHASE_TOPICS:
            due &= phase == PHASE_TOPICS[topic]
        msgs = np.zeros(int(due.sum()), cdr_dtype(topic))
        msgs["cdr_header"] = cdr.HEADER
        msgs["t"] = tr["t"][due]
        for f, ch, _, _ in fields:
            msgs[f] = constants[f] if ch is None else tr[ch][due]
        sid = w.schema(name, "ros2msg", custom_msgdef(topic).encode())
        w.fixed_messages(w.channel(topic, "cdr", sid), log[due], msgs)


# --- reading -------------------------------------------------------------------------------


MCAP_MAGIC = b"\x89MCAP0\r\n"


@contextlib.contextmanager
def _reading(path: Path) -> Iterator[Any]:
    """An MCAP reader of path, checked whole first (mcapfile.verify: CRCs, bounds); every way
    the file can be bad becomes a LogError naming it."""
    try:
        with open_regular(path) as f:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise LogError(f"{path}: not an MCAP file (it does not begin with MCAP's magic)")
            try:
                mcapfile.verify(f)
            except ValueError as exc:
                raise LogError(f"{path}: damaged MCAP file ({exc})") from None
            f.seek(0)
            yield make_reader(f, validate_crcs=True)
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except RefusedError as exc:
        raise LogError(str(exc)) from None
    except LogError:
        raise
    except Exception as exc:  # noqa: BLE001 - any decoding problem means a bad file
        raise LogError(f"{path}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None


def inspect(path: Path) -> dict[str, Any]:
    """Channels (topic, schema, message count, first and last time), metadata and attachments."""
    with _reading(path) as reader:
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise LogError(f"{path}: no summary section (an unfinished file?)")
        stats = summary.statistics
        first: dict[int, int] = {}
        last: dict[int, int] = {}
        for _, channel, message in reader.iter_messages():
            first.setdefault(channel.id, message.log_time)
            last[channel.id] = message.log_time
        channels = [
            {
                "topic": c.topic,
                "schema": summary.schemas[c.schema_id].name,
                "messages": stats.channel_message_counts.get(c.id, 0),
                "start_s": (first.get(c.id, EPOCH_NS) - EPOCH_NS) / 1e9,
                "end_s": (last.get(c.id, EPOCH_NS) - EPOCH_NS) / 1e9,
            }
            for c in sorted(summary.channels.values(), key=lambda c: c.topic)
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    return {
        "messages": stats.message_count,
        "channels": channels,
        "metadata": metadata,
        "attachments": attachments,
    }


def read_series(path: Path) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, Any]]:
    """The custom channels of a log as arrays ({topic: {field: values}}, with "t") and its
    scenario (from the metadata), for plotting a case from its log alone."""
    with _reading(path) as reader:
        data: dict[str, list[bytes]] = {t: [] for t in CUSTOM}
        for _, channel, message in reader.iter_messages(topics=list(CUSTOM)):
            data[channel.topic].append(message.data)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    series = {}
    for topic, messages in data.items():
        a = np.frombuffer(b"".join(messages), dtype=cdr_dtype(topic))
        series[topic] = {k: a[k].astype(float) for k in a.dtype.names if k != "cdr_header"}
    scenario = _unflat({k: json.loads(v) for k, v in metadata.get("scenario", {}).items()})
    return series, scenario


def _unflat(flat: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, v in flat.items():
        *parents, leaf = key.split(".")
        node = out
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = v
    return out

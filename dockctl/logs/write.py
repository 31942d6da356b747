"""One MCAP file per case, ready for Foxglove: 3D scene, every signal, events and the scenario.

Every channel is built for all its messages at once: the pose channels in the ROS 2 form of
Foxglove's FrameTransform and PoseInFrame and the plot channels as flat ROS 2 messages (CDR,
numpy arrays, logs.cdr, fields in logs.channels), the scene (logs.scene) and the events as
JSON under Foxglove's official JSON Schemas (embedded from @foxglove/schemas). Numbers are
finite. logs.mcap assembles the file, which appears under its name only when complete
(fsutil.atomic_write). Log times are EPOCH_NS plus the time since the mission's start.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dockctl import __version__
from dockctl.campaign import faults
from dockctl.campaign.controllers import version_of
from dockctl.campaign.scenario import Scenario
from dockctl.errors import LogError
from dockctl.fsutil import atomic_write
from dockctl.limits import ABORT_REASONS, DOCKING_PARAMS, PREDOCK_PARAMS
from dockctl.logs import cdr, ros2
from dockctl.logs.camera import camera_channels
from dockctl.logs.channels import (
    CUSTOM,
    EPOCH_NS,
    PHASE_TOPICS,
    SAMPLE_TOPICS,
    SLOW_TOPICS,
    cdr_channel,
    cdr_dtype,
    custom_msgdef,
    json_bytes,
    json_channel,
    stamp,
)
from dockctl.logs.mcap import McapFile
from dockctl.logs.scene import scene_channel
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.result import CaseResult
from dockctl.sim.row import failure_reason

# a recorded sample's share of a log at most, measured at 50 Hz: 322 bytes with ideal sensors
# (3600 s), 386 with the filtered mode's, whose samples are logged as they arrive (305 s)
LOG_BYTES_PER_SAMPLE = 390
ATTACHMENT = "scenario.yaml"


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


def _events(
    tr: dict[str, np.ndarray], r: CaseResult, row: dict[str, Any], ns: np.ndarray
) -> list[tuple[int, int, str]]:
    """(log time [ns], level, message) of the case's events."""
    out = [(0, 2, "start")]
    if r.switch_time_s is not None:
        out.append((round(r.switch_time_s * 1e9), 2, "switch to step 2 (visual-servo docking)"))
    out += _attempts(tr, ns)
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


def _attempts(tr: dict[str, np.ndarray], ns: np.ndarray) -> list[tuple[int, int, str]]:
    """The events of a mission's later descents (R11): each abandoned one with its reason,
    each new one with its number."""
    out = []
    phase, attempt = tr["phase"].astype(int), tr["attempt"].astype(int)
    for k in np.flatnonzero((phase[1:] == 1) & (phase[:-1] == 2)) + 1:
        why = ABORT_REASONS.get(int(tr["abort_reason"][k]), "unknown")
        msg = f"descent {attempt[k]} abandoned ({why}): climbing back to the DP plane"
        out.append((int(ns[k]), 3, msg))
    for k in np.flatnonzero((phase[1:] == 2) & (phase[:-1] == 1) & (attempt[1:] > 1)) + 1:
        out.append((int(ns[k]), 2, f"switch to step 2, descent {attempt[k]}"))
    return out


def _faults(s: Scenario, end_s: float) -> list[tuple[int, int, str]]:
    """The scheduled faults' beginnings and ends within the mission (model.md sec. 7.1)."""
    out = []
    for kind in faults.KINDS:
        if (window := faults.window(s.faults, kind)) is None or window[0] > end_s:
            continue
        what = faults.title(s.faults, kind)
        out.append((round(window[0] * 1e9), 3, f"fault: {what} begins"))
        if window[1] <= end_s:
            out.append((round(window[1] * 1e9), 2, f"fault: {what} ends"))
    return out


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

    def __init__(self, path: Path | None, case: LoggedCase, form: str = "foxglove"):
        self.path, self.case = path, case  # path None: the bytes stay in .data
        self.ros = form == "ros2"  # the ROS 2 form (logs.ros2), else the default one
        self._file: McapFile | None = None
        self.data: bytes | None = None

    def __enter__(self) -> CaseLog:
        profile = "ros2" if self.ros else ""
        self._file = McapFile(profile=profile, library=f"dockctl {__version__}")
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
        _write_messages(w, tr, ns, case.scenario, r, row, self.ros)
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
        variant = case.scenario.control.variant
        w.add_metadata("controller", {"name": variant, "package": version_of(variant)})
        w.add_metadata("outcome", _flat({k: v for k, v in row.items() if k not in _NOT_OUTCOME}))
        data = reproduction_yaml(case.id, case.seed, case.scenario).encode()
        w.add_attachment(ATTACHMENT, "application/yaml", data, log_time=EPOCH_NS)


_NOT_OUTCOME = ("log", "log_error")  # where the log is, not how the case ended


def _write_messages(
    w: McapFile,
    tr: dict,
    ns: np.ndarray,
    s: Scenario,
    r: CaseResult,
    row: dict[str, Any],
    ros: bool,
) -> None:
    """Every channel's messages at once: the plot channels as CDR arrays, the Foxglove ones
    as JSON (in the ROS 2 form, CDR too). Log times are EPOCH_NS plus the time since the
    mission's start."""
    log = ns + EPOCH_NS
    dt_rec = float(np.median(np.diff(tr["t"]))) if len(ns) > 1 else 1.0
    _plot_channels(w, tr, log, r, s, dt_rec, ros)
    xyz = np.stack([tr["x"], tr["y"], tr["z"]], axis=1)
    tf = _pose_channels(w, tr, log, xyz, ros)
    current = np.stack([tr["v_cx"], tr["v_cy"]], axis=1)  # at the vehicle (sec. 2.1)
    scene_channel(w, tf, log, xyz, s, current, dt_rec, ros)
    _event_channel(w, tr, r, row, ns, s, ros)
    if r.frames:
        camera_channels(w, r.frames, ros)


def _pose_channels(w: McapFile, tr: dict, log: np.ndarray, xyz: np.ndarray, ros: bool) -> int:
    """/tf (ned to vehicle) and /vehicle/pose at every record; the /tf channel's id."""
    quat = _quaternions(tr["phi"], tr["theta"], tr["psi"])
    if ros:
        tf = cdr_channel(w, "/tf", ros2.TF_MESSAGE, ros2.CHANNEL_METADATA)
        w.fixed_messages(tf, log, ros2.tf_messages(log, "ned", "vehicle", xyz, quat))
        pose = cdr_channel(w, "/vehicle/pose", ros2.POSE_STAMPED, ros2.CHANNEL_METADATA)
        w.fixed_messages(pose, log, cdr.poses_in_frame(log, "ned", xyz, quat))  # same bytes
        return tf
    tf = cdr_channel(w, "/tf", cdr.FRAME_TRANSFORM)
    w.fixed_messages(tf, log, cdr.frame_transforms(log, "ned", "vehicle", xyz, quat))
    pose = cdr_channel(w, "/vehicle/pose", cdr.POSE_IN_FRAME)
    w.fixed_messages(pose, log, cdr.poses_in_frame(log, "ned", xyz, quat))
    return tf


def _event_channel(
    w: McapFile,
    tr: dict,
    r: CaseResult,
    row: dict[str, Any],
    ns: np.ndarray,
    s: Scenario,
    ros: bool,
) -> None:
    """/events: the case's events as foxglove.Log messages (foxglove_msgs/msg/Log in the
    ROS 2 form)."""
    events = _events(tr, r, row, ns) + _faults(s, r.end_time_s)
    events.sort(key=lambda e: e[0])
    times = np.array([t for t, _, _ in events], dtype=np.int64) + EPOCH_NS
    if ros:
        msgs = [
            ros2.encode(
                "foxglove_msgs/Log",
                {
                    "timestamp": dict(zip(("sec", "nanosec"), divmod(int(t), 10**9), strict=True)),
                    **{"level": level, "message": msg, "name": "dockctl", "file": "", "line": 0},
                },
            )
            for t, (_, level, msg) in zip(times.tolist(), events, strict=True)
        ]
        channel = cdr_channel(w, "/events", ros2.LOG, ros2.CHANNEL_METADATA)
        w.messages(channel, times, msgs)
        return
    logs = [
        json_bytes(
            {
                "timestamp": stamp(int(t)),
                "level": level,
                "message": msg,
                "name": "dockctl",
                "file": "",
                "line": 0,
            }
        )
        for t, (_, level, msg) in zip(times.tolist(), events, strict=True)
    ]
    w.messages(json_channel(w, "/events", "foxglove.Log"), times, logs)


def _plot_channels(
    w: McapFile, tr: dict, log: np.ndarray, r: CaseResult, s: Scenario, dt_rec: float, ros: bool
) -> None:
    """The plot channels (CUSTOM): each built for all its messages at once with numpy (the
    same bytes in the ROS 2 form, their types in dockctl_msgs)."""
    steps = np.arange(len(log))
    T = len(log)
    # the true current at the vehicle (sec. 2.1); constant unless the current varies
    constants = {"v_wx": tr["v_cx"], "v_wy": tr["v_cy"]}
    constants["v_w"] = np.hypot(tr["v_cx"], tr["v_cy"])
    constants["psi_w"] = np.arctan2(tr["v_cy"], tr["v_cx"])
    constants.update(
        {f"theta_true_{p}": v for p, v in zip(PREDOCK_PARAMS, r.theta_true, strict=True)}
    )
    constants.update(
        {f"theta_v_true_{p}": v for p, v in zip(DOCKING_PARAMS, r.theta_v_true, strict=True)}
    )
    phase = tr["phase"].astype(int)
    changed = np.concatenate([[True], phase[1:] != phase[:-1]])
    for topic, (name, _, fields) in CUSTOM.items():
        if topic == "/control/thrusters" and s.propulsion.model != "thrusters":
            continue
        t = tr[SAMPLE_TOPICS.get(topic, "t")]
        if topic in SAMPLE_TOPICS:  # a new sample: its arrival time moved on
            due = (t >= 0) & np.concatenate([[True], t[1:] != t[:-1]])
            if not due.any():
                continue  # a sensor the case does not have
        else:
            stride = max(1, round(1.0 / (SLOW_TOPICS.get(topic, math.inf) * dt_rec)))
            due = (steps % stride == 0) | (steps == T - 1)
        if topic == "/mission":
            due |= changed
        if topic in PHASE_TOPICS:
            due &= phase == PHASE_TOPICS[topic]
        msgs = np.zeros(int(due.sum()), cdr_dtype(topic))
        msgs["cdr_header"] = cdr.HEADER
        msgs["t"] = t[due]
        with np.errstate(over="ignore"):  # a diverged case's huge values: float32's inf
            for f, ch, _, _ in fields:
                value = constants[f] if ch is None else tr[ch]
                msgs[f] = value[due] if isinstance(value, np.ndarray) else value
        msgdef = (ros2.custom_name(name) if ros else name, custom_msgdef(topic))
        meta = ros2.CHANNEL_METADATA if ros else None
        log_t = (
            EPOCH_NS + np.round(t[due] * 1e9).astype(np.int64)
            if topic in SAMPLE_TOPICS
            else log[due]
        )
        w.fixed_messages(cdr_channel(w, topic, msgdef, meta), log_t, msgs)

"""The channels of a case's log: the plot channels' flat ROS 2 messages (their fields, units
and CDR layout) and the Foxglove JSON Schemas of the scene and event channels."""

from __future__ import annotations

import json
from collections.abc import Iterable
from importlib import resources

import numpy as np

from dockctl.limits import DOCKING_PARAMS, MAX_THRUSTERS, PREDOCK_PARAMS
from dockctl.logs import cdr
from dockctl.logs.mcap import McapFile
from dockctl.sim.core.channels import CHANNELS, NAVIGATION_CHANNELS
from dockctl.sim.core.vehicle import ACTUATORS

FOXGLOVE = json.loads(
    resources.files("dockctl").joinpath("data/foxglove_schemas.json").read_text("utf-8")
)["schemas"]
# Log times are the time since the mission's start from this epoch, 2024-01-01T00:00:00Z, so
# that Foxglove shows a plausible date and the mission clock in its seconds.
EPOCH_NS = 1_704_067_200 * 1_000_000_000
# Slowly varying signals are published at a lower rate (Hz); /mission also at every change.
SLOW_TOPICS = {"/observer": 10.0, "/estimates": 10.0, "/navigation": 10.0, "/mission": 1.0}
# A step's own signals are published while the mission is in that step (they are zero outside).
PHASE_TOPICS = {"/predock": 1, "/docking": 2}
# A sensor's samples are published as they arrived, at the time in this channel (caught at the
# record rate: each one when the sensor is no faster than it).
SAMPLE_TOPICS = {
    "/navigation/usbl": "usbl_t",
    "/navigation/dvl": "dvl_t",
    "/navigation/depth": "depth_t",
    "/navigation/ahrs": "ahrs_t",
    "/camera/frame": "frame_t",
}
_UNITS = dict(CHANNELS)

# Custom topics: (schema name, description, fields). A field is (name in the message, recorded
# channel or None for a per-case constant, JSON type, description).
_F = tuple[str, str | None, str, str]


def _fields(names: Iterable[str], kind: str = "number") -> list[_F]:
    return [(n, n, kind, _UNITS[n]) for n in names]


def _sampled(sensor: str, names: Iterable[str], kind: str = "number") -> list[_F]:
    """A sensor's sample fields, named without the sensor: x of usbl_x."""
    return [(n, f"{sensor}_{n}", kind, _UNITS[f"{sensor}_{n}"]) for n in names]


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
    "/control/thrusters": (
        "dockctl/msg/Thrusters",
        "Each thruster's thrust (propulsion.model: thrusters; the layout is in the scenario).",
        _fields(f"thrust_{j + 1}" for j in range(MAX_THRUSTERS)),
    ),
    "/predock": (
        "dockctl/msg/Predock",
        "Step 1: distance and bearing errors, virtual controls and tracking errors.",
        _fields(("eps", "gamma", "alpha_u", "alpha_r", "z_u", "z_r")),
    ),
    "/observer": (
        "dockctl/msg/Observer",
        "Current observer (19) (or what the laws read, docs/robust.md R9) and the true "
        "current at the vehicle beside it.",
        _fields(("x_hat", "y_hat", "v_wx_hat", "v_wy_hat"))
        # ROS 2 field names are lower case: V_w is v_w in the log
        + [("v_w_hat", "V_w_hat", "number", _UNITS["V_w_hat"])]
        + _fields(("psi_w_hat",))
        + [
            ("v_wx", None, "number", "true current at the vehicle, north [m/s]"),
            ("v_wy", None, "number", "true current at the vehicle, east [m/s]"),
            ("v_w", None, "number", "true current speed at the vehicle [m/s]"),
            ("psi_w", None, "number", "true current direction at the vehicle [rad]"),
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
    "/navigation": (
        "dockctl/msg/Navigation",
        "What the laws are given: the navigation filter's estimate (the measured state outside "
        "the filtered mode), its standard deviations (0 outside it) and the AHRS heading bias, "
        "estimated and true; the truth is /vehicle/state.",
        _fields(NAVIGATION_CHANNELS),
    ),
    "/navigation/usbl": (
        "dockctl/msg/UsblFix",
        "USBL position fixes (NED) as they arrive, and their age: the fix is of the position "
        "age seconds before t (the latency); accepted 0 where the filter's gate rejected it.",
        _sampled("usbl", ("x", "y", "age", "accepted")),
    ),
    "/navigation/dvl": (
        "dockctl/msg/DvlSample",
        "DVL samples as they arrive: the velocity over ground in the body frame; accepted 0 "
        "where the filter's gate rejected it.",
        _sampled("dvl", ("u", "v", "w", "accepted")),
    ),
    "/navigation/depth": (
        "dockctl/msg/DepthSample",
        "Depth samples as they arrive; accepted 0 where the filter's gate rejected it.",
        _sampled("depth", ("z", "accepted")),
    ),
    "/navigation/ahrs": (
        "dockctl/msg/AhrsSample",
        "AHRS samples as they arrive: roll, pitch and heading (with the heading bias).",
        _sampled("ahrs", ("phi", "theta", "psi")),
    ),
    "/camera/frame": (
        "dockctl/msg/CameraFrame",
        "Camera frames of step 2 as they arrive: the visual error the frame measured (when "
        "seen is 1; /docking holds the error in use, dead reckoned between frames), the "
        "points it used and those the robust fit rejected.",
        _sampled("frame", ("e_u", "e_v", "e_w"))
        + _sampled("frame", ("points", "seen", "rejected"), "integer"),
    ),
    "/mission": (
        "dockctl/msg/Mission",
        "Mission phase: 1 pre-docking, 2 visual-servo docking, 3 done; the descents started "
        "and why the last one was abandoned (0: it was not).",
        _fields(("phase", "attempt", "abort_reason"), "integer"),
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


_FOXGLOVE_TEXT = {name: json.dumps(schema).encode() for name, schema in FOXGLOVE.items()}


def stamp(ns: int) -> dict[str, int]:
    """A Foxglove JSON message's time of log time ns."""
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def json_bytes(msg: dict) -> bytes:
    """A JSON channel's message."""
    return json.dumps(msg, allow_nan=False, separators=(",", ":")).encode()


def json_channel(w: McapFile, topic: str, schema_name: str) -> int:
    """A JSON channel under one of Foxglove's schemas; its id."""
    schema = _FOXGLOVE_TEXT[schema_name]
    return w.channel(topic, "json", w.schema(schema_name, "jsonschema", schema))


def cdr_channel(
    w: McapFile, topic: str, msgdef: tuple[str, str], metadata: dict | None = None
) -> int:
    """A CDR channel of a ROS 2 message definition (name, text); its id."""
    sid = w.schema(msgdef[0], "ros2msg", msgdef[1].encode())
    return w.channel(topic, "cdr", sid, metadata)

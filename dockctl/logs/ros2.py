"""The ROS 2 form of a case's log (`dockctl run --log-format ros2`): a log that ROS 2's own
tools read as a bag (rosbag2's MCAP storage, rosbags, ros2 bag), and Foxglove as well.

It differs from the default form in what a ROS 2 reader needs: the MCAP profile is "ros2";
every channel is CDR with a ROS 2 message type, so /tf carries tf2_msgs/msg/TFMessage (one
geometry_msgs/TransformStamped a message, the frames as in the default form), /vehicle/pose
geometry_msgs/msg/PoseStamped, /scene foxglove_msgs/msg/SceneUpdate, /events
foxglove_msgs/msg/Log and a rendered camera's /camera/image and /camera/annotations
foxglove_msgs/msg/CompressedImage and ImageAnnotations (Foxglove's own ROS 2 messages, the
package ros-<distro>-foxglove-msgs),
and the plot channels the same bytes as in the default form, their types in the package
dockctl_msgs (ros2/dockctl_msgs in the repository, written by logs.ros2_package); each
channel says the QoS it was "offered" with, as rosbag2 records it.

Each schema is the type's definition followed by those it depends on, each after a line of
80 "=" and "MSG: <package>/<Type>", as rosbag2 stores them. The definitions are those of
ROS 2's common_interfaces and of foxglove/schemas (ros_foxglove_msgs/ros2, MIT), without
their comments and constants' defaults, which do not change a message's bytes.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

import numpy as np

from dockctl.logs import cdr

PACKAGE = "dockctl_msgs"
_SEP = "=" * 80

# every message type the ROS 2 form writes or depends on, by name, its fields in order
TYPES: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose",
    "geometry_msgs/Transform": "geometry_msgs/Vector3 translation\n"
    "geometry_msgs/Quaternion rotation",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\n"
    "geometry_msgs/Transform transform",
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "foxglove_msgs/Log": "builtin_interfaces/Time timestamp\nuint8 UNKNOWN=0\nuint8 DEBUG=1\n"
    "uint8 INFO=2\nuint8 WARNING=3\nuint8 ERROR=4\nuint8 FATAL=5\nuint8 level\nstring message\n"
    "string name\nstring file\nuint32 line",
    "foxglove_msgs/Color": "float64 r\nfloat64 g\nfloat64 b\nfloat64 a",
    "foxglove_msgs/KeyValuePair": "string key\nstring value",
    "foxglove_msgs/ArrowPrimitive": "geometry_msgs/Pose pose\nfloat64 shaft_length\n"
    "float64 shaft_diameter\nfloat64 head_length\nfloat64 head_diameter\n"
    "foxglove_msgs/Color color",
    "foxglove_msgs/CubePrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "foxglove_msgs/Color color",
    "foxglove_msgs/SpherePrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "foxglove_msgs/Color color",
    "foxglove_msgs/CylinderPrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "float64 bottom_scale\nfloat64 top_scale\nfoxglove_msgs/Color color",
    "foxglove_msgs/LinePrimitive": "uint8 LINE_STRIP=0\nuint8 LINE_LOOP=1\nuint8 LINE_LIST=2\n"
    "uint8 type\ngeometry_msgs/Pose pose\nfloat64 thickness\nbool scale_invariant\n"
    "geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n"
    "uint32[] indices",
    "foxglove_msgs/TriangleListPrimitive": "geometry_msgs/Pose pose\n"
    "geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n"
    "uint32[] indices",
    "foxglove_msgs/TextPrimitive": "geometry_msgs/Pose pose\nbool billboard\nfloat64 font_size\n"
    "bool scale_invariant\nfoxglove_msgs/Color color\nstring text",
    "foxglove_msgs/ModelPrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\n"
    "foxglove_msgs/Color color\nbool override_color\nstring url\nstring media_type\n"
    "uint8[] data",
    "foxglove_msgs/SceneEntity": "builtin_interfaces/Time timestamp\nstring frame_id\n"
    "string id\nbuiltin_interfaces/Duration lifetime\nbool frame_locked\n"
    "foxglove_msgs/KeyValuePair[] metadata\nfoxglove_msgs/ArrowPrimitive[] arrows\n"
    "foxglove_msgs/CubePrimitive[] cubes\nfoxglove_msgs/SpherePrimitive[] spheres\n"
    "foxglove_msgs/CylinderPrimitive[] cylinders\nfoxglove_msgs/LinePrimitive[] lines\n"
    "foxglove_msgs/TriangleListPrimitive[] triangles\nfoxglove_msgs/TextPrimitive[] texts\n"
    "foxglove_msgs/ModelPrimitive[] models",
    "foxglove_msgs/SceneEntityDeletion": "builtin_interfaces/Time timestamp\n"
    "uint8 MATCHING_ID=0\nuint8 ALL=1\nuint8 type\nstring id",
    "foxglove_msgs/SceneUpdate": "foxglove_msgs/SceneEntityDeletion[] deletions\n"
    "foxglove_msgs/SceneEntity[] entities",
    # a rendered camera's frames and what the detector found (logs.camera)
    "foxglove_msgs/CompressedImage": "builtin_interfaces/Time timestamp\nstring frame_id\n"
    "uint8[] data\nstring format",
    "foxglove_msgs/Point2": "float64 x\nfloat64 y",
    "foxglove_msgs/CircleAnnotation": "builtin_interfaces/Time timestamp\n"
    "foxglove_msgs/Point2 position\nfloat64 diameter\nfloat64 thickness\n"
    "foxglove_msgs/Color fill_color\nfoxglove_msgs/Color outline_color\n"
    "foxglove_msgs/KeyValuePair[] metadata",
    "foxglove_msgs/PointsAnnotation": "builtin_interfaces/Time timestamp\nuint8 UNKNOWN=0\n"
    "uint8 POINTS=1\nuint8 LINE_LOOP=2\nuint8 LINE_STRIP=3\nuint8 LINE_LIST=4\nuint8 type\n"
    "foxglove_msgs/Point2[] points\nfoxglove_msgs/Color outline_color\n"
    "foxglove_msgs/Color[] outline_colors\nfoxglove_msgs/Color fill_color\nfloat64 thickness\n"
    "foxglove_msgs/KeyValuePair[] metadata",
    "foxglove_msgs/TextAnnotation": "builtin_interfaces/Time timestamp\n"
    "foxglove_msgs/Point2 position\nstring text\nfloat64 font_size\n"
    "foxglove_msgs/Color text_color\nfoxglove_msgs/Color background_color\n"
    "foxglove_msgs/KeyValuePair[] metadata",
    "foxglove_msgs/ImageAnnotations": "builtin_interfaces/Time timestamp\n"
    "foxglove_msgs/CircleAnnotation[] circles\nfoxglove_msgs/PointsAnnotation[] points\n"
    "foxglove_msgs/TextAnnotation[] texts\nfoxglove_msgs/KeyValuePair[] metadata",
}
_PRIMITIVES = {
    "bool": "?",
    "uint8": "B",
    "int32": "i",
    "uint32": "I",
    "float32": "f",
    "float64": "d",
}

_SIZES = {code: struct.calcsize(code) for code in _PRIMITIVES.values()}

# what rosbag2 records of a publisher's QoS: reliable, volatile, its history not seen (3),
# the durations infinite
QOS = (
    "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n"
    "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false"
)
CHANNEL_METADATA = {"offered_qos_profiles": QOS}


def ros_name(name: str) -> str:
    """A type's name as ROS 2 spells it in a bag: package/msg/Type."""
    package, _, kind = name.rpartition("/")
    return f"{package.removesuffix('/msg')}/msg/{kind}"


def custom_name(name: str) -> str:
    """A plot channel's type in the ROS 2 form: dockctl/msg/X is dockctl_msgs/msg/X."""
    return f"{PACKAGE}/msg/{name.rpartition('/')[2]}"


@functools.cache
def _fields(name: str) -> list[tuple[str, str, bool]]:
    """(type, field name, a sequence?) of each field of a type, constants left out."""
    out = []
    for line in TYPES[name].splitlines():
        kind, field = line.split()[:2]
        if "=" not in field:
            seq = kind.endswith("[]")
            out.append((kind.removesuffix("[]"), field, seq))
    return out


def _dependencies(name: str, seen: list[str]) -> list[str]:
    for kind, _, _ in _fields(name):
        if kind in TYPES and kind not in seen:
            seen.append(kind)
            _dependencies(kind, seen)
    return seen


def definition(name: str) -> tuple[str, str]:
    """(the type's ROS 2 name, its ros2msg schema with its dependencies)."""
    parts = [TYPES[name] + "\n"]
    parts += [f"MSG: {dep}\n{TYPES[dep]}\n" for dep in _dependencies(name, [])]
    return ros_name(name), f"{_SEP}\n".join(parts)


TF_MESSAGE = definition("tf2_msgs/TFMessage")
POSE_STAMPED = definition("geometry_msgs/PoseStamped")
SCENE_UPDATE = definition("foxglove_msgs/SceneUpdate")
LOG = definition("foxglove_msgs/Log")
COMPRESSED_IMAGE = definition("foxglove_msgs/CompressedImage")
IMAGE_ANNOTATIONS = definition("foxglove_msgs/ImageAnnotations")


# --- fixed-layout channels, built whole with numpy (logs.cdr) ---------------------------------


def tf_messages(
    t_ns: np.ndarray, parent: str, child: str, translation: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """tf2_msgs/msg/TFMessage messages of one transform each, translation (N, 3), rotation
    (N, 4) xyzw: the count, then a TransformStamped (stamp, frame ids, transform)."""
    frames = {"frame_id": parent, "child_frame_id": child}
    a = cdr.stamped_poses(t_ns, frames, translation, rotation, "t", (("transforms", "<u4"),))
    a["transforms"] = 1
    return a


# --- messages of variable layout, one at a time ------------------------------------------------


def encode(name: str, value: dict[str, Any]) -> bytes:
    """The CDR bytes (plain, little endian, with the encapsulation header) of a message of
    type name given as a dict of its fields (nested dicts and lists; a sequence of a type
    of float64 fields may be an (N, fields) numpy array)."""
    out = bytearray(bytes(cdr.HEADER))
    _put(out, name, value)
    return bytes(out)


class SceneUpdates:
    """foxglove_msgs/msg/SceneUpdate messages whose first entities (fixed) differ from
    message to message in their timestamps alone: those encoded once, their timestamps
    written in place (every field has the same size whatever its time)."""

    _COUNT = 8  # the entities' count: after the header and the (empty) deletions' count

    def __init__(self, fixed: list[dict[str, Any]]):
        out = bytearray(bytes(cdr.HEADER)) + struct.pack("<II", 0, len(fixed))
        self.fixed, self.stamps = len(fixed), []
        for entity in fixed:
            _align(out, 4)
            self.stamps.append(len(out))  # its first field: builtin_interfaces/Time
            _put(out, "foxglove_msgs/SceneEntity", entity)
        self.head = bytes(out)

    def message(self, stamp: dict[str, int], rest: list[dict[str, Any]]) -> bytes:
        out = bytearray(self.head)
        struct.pack_into("<I", out, self._COUNT, self.fixed + len(rest))
        for at in self.stamps:
            struct.pack_into("<iI", out, at, stamp["sec"], stamp["nanosec"])
        for entity in rest:
            _put(out, "foxglove_msgs/SceneEntity", entity)
        return bytes(out)


def _align(out: bytearray, size: int) -> None:
    out += b"\0" * (-(len(out) - 4) % size)


def _put(out: bytearray, kind: str, value: Any) -> None:
    if kind in _PRIMITIVES:
        code = _PRIMITIVES[kind]
        _align(out, _SIZES[code])
        out += struct.pack("<" + code, value)
    elif kind == "string":
        data = value.encode() + b"\0"
        _align(out, 4)
        out += struct.pack("<I", len(data)) + data
    else:
        for field_kind, field, seq in _fields(kind):
            item = value[field]
            if not seq:
                _put(out, field_kind, item)
                continue
            _align(out, 4)
            out += struct.pack("<I", len(item))
            if field_kind == "uint8" and isinstance(item, bytes):  # an image: in a block
                out += item
            elif isinstance(item, np.ndarray):  # points: float64 fields, in a block
                if len(item):
                    _align(out, 8)
                out += np.ascontiguousarray(item, "<f8").tobytes()
            else:
                for element in item:
                    _put(out, field_kind, element)

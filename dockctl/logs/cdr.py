"""ROS 2 CDR messages built for a whole channel at once with numpy.

A message whose strings are the same in every message has a fixed layout: each field aligned
to its size, counted from the end of the 4-byte encapsulation header (plain CDR, little
endian). Such a channel is one numpy structured array, its records one tobytes().

Foxglove reads its well-known schemas in their ROS 2 form under the names
foxglove_msgs/msg/<Name>; FRAME_TRANSFORM and POSE_IN_FRAME are those definitions, with the
definitions they depend on appended as ROS 2 bags carry them.
"""

from __future__ import annotations

import numpy as np

HEADER = (0, 1, 0, 0)
_SEP = "=" * 80

_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_VECTOR3 = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
_POINT = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
_QUATERNION = "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
_POSE = (
    "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"
)

FRAME_TRANSFORM = (
    "foxglove_msgs/msg/FrameTransform",
    "\n".join(
        [
            "builtin_interfaces/Time timestamp\nstring parent_frame_id\nstring child_frame_id\n"
            "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n" + _SEP,
            _TIME + _SEP,
            _VECTOR3 + _SEP,
            _QUATERNION,
        ]
    ),
)
POSE_IN_FRAME = (
    "foxglove_msgs/msg/PoseInFrame",
    "\n".join(
        [
            "builtin_interfaces/Time timestamp\nstring frame_id\ngeometry_msgs/Pose pose\n" + _SEP,
            _TIME + _SEP,
            _POSE + _SEP,
            _POINT + _SEP,
            _QUATERNION,
        ]
    ),
)


def layout(fields: list[tuple[str, str]]) -> np.dtype:
    """The dtype of a fixed-layout message: the header, then fields (name, numpy type; "S<n>"
    for the bytes of a string), each aligned to its size from the end of the header."""
    names, formats, offsets = ["cdr_header"], [("u1", (4,))], [0]
    end = 0
    for name, kind in fields:
        dt = np.dtype(kind)
        align = 1 if dt.kind == "S" else dt.itemsize
        end = -(-end // align) * align
        names.append(name)
        formats.append(kind)
        offsets.append(4 + end)
        end += dt.itemsize
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": 4 + end})


def string_field(name: str, value: str) -> list[tuple[str, str]]:
    return [(f"{name}_length", "<u4"), (name, f"S{len(value) + 1}")]  # with its NUL


def stamped(t_ns: np.ndarray, dtype: np.dtype, **strings: str) -> np.ndarray:
    a = np.zeros(len(t_ns), dtype)
    a["cdr_header"] = HEADER
    a["sec"], a["nanosec"] = np.divmod(t_ns, 1_000_000_000)
    for name, value in strings.items():
        a[f"{name}_length"] = len(value) + 1
        a[name] = value.encode()
    return a


def stamped_poses(
    t_ns: np.ndarray,
    strings: dict[str, str],
    position: np.ndarray,
    orientation: np.ndarray,
    prefix: str,
    before: tuple[tuple[str, str], ...] = (),
) -> np.ndarray:
    """Fixed-layout messages of a time, strings (the same in every message), a position (N,
    3) as prefix_x, _y, _z and an orientation (N, 4) xyzw as q_x, ..., q_w; the fields
    before, if any, ahead of the time (left zero)."""
    dtype = layout(
        [*before, ("sec", "<i4"), ("nanosec", "<u4")]
        + [f for name, value in strings.items() for f in string_field(name, value)]
        + [(f"{prefix}_{k}", "<f8") for k in "xyz"]
        + [(f"q_{k}", "<f8") for k in "xyzw"]
    )
    a = stamped(t_ns, dtype, **strings)
    for j, k in enumerate("xyz"):
        a[f"{prefix}_{k}"] = position[:, j]
    for j, k in enumerate("xyzw"):
        a[f"q_{k}"] = orientation[:, j]
    return a


def frame_transforms(
    t_ns: np.ndarray, parent: str, child: str, translation: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """foxglove_msgs/msg/FrameTransform messages, translation (N, 3), rotation (N, 4) xyzw."""
    frames = {"parent_frame_id": parent, "child_frame_id": child}
    return stamped_poses(t_ns, frames, translation, rotation, "t")


def poses_in_frame(
    t_ns: np.ndarray, frame: str, position: np.ndarray, orientation: np.ndarray
) -> np.ndarray:
    """foxglove_msgs/msg/PoseInFrame messages, position (N, 3), orientation (N, 4) xyzw (the
    bytes of geometry_msgs/msg/PoseStamped too: a stamp, a frame id, a pose)."""
    return stamped_poses(t_ns, {"frame_id": frame}, position, orientation, "p")

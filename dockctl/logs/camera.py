"""A rendered case's camera in its log (model.md sec. 6.4): each kept frame on /camera/image
(foxglove.CompressedImage, JPEG) and the markers the detector found in it on
/camera/annotations (foxglove.ImageAnnotations: each marker's outline, its first corner
marked, its id), so that Foxglove's Image panel shows what the camera saw and read; in the
ROS 2 form, as foxglove_msgs/msg/CompressedImage and ImageAnnotations."""

from __future__ import annotations

import base64

import numpy as np

from dockctl.logs import ros2
from dockctl.logs.channels import EPOCH_NS, cdr_channel, json_bytes, json_channel, stamp
from dockctl.logs.mcap import McapFile

FRAME_ID = "camera"  # the vehicle's downward camera; its axes are the body's (sec. 6)
_GREEN = {"r": 0.1, "g": 0.9, "b": 0.2, "a": 1.0}
_CLEAR = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0}
_BLACK = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6}


def _points(ts: dict, kind: int, pts: list, fill: dict, thickness: float, extra: dict) -> dict:
    """A PointsAnnotation: LINE_LOOP (2) or POINTS (1), green."""
    return {
        "timestamp": ts,
        "type": kind,
        "points": pts,
        "outline_color": _GREEN,
        "outline_colors": [],
        "fill_color": fill,
        "thickness": thickness,
        **extra,
    }


def annotations(ts: dict, found: list, ros: bool = False) -> dict:
    """The ImageAnnotations of one frame's detections (id, corners (4, 2) in OpenCV's
    pixel coordinates), in Foxglove's, whose origin is the top-left pixel's corner (x + 1/2):
    each marker's outline and id, and its first corner (its orientation) marked; ros: the
    ROS 2 form's fields (every annotation's metadata, the message's stamp)."""
    extra = {"metadata": []} if ros else {}
    outlines, texts, firsts = [], [], []
    for mid, quad in found:
        pts = [{"x": float(x) + 0.5, "y": float(y) + 0.5} for x, y in np.asarray(quad)]
        outlines.append(_points(ts, 2, pts, _CLEAR, 2.0, extra))
        firsts.append(pts[0])
        texts.append(
            {
                "timestamp": ts,
                "position": pts[0],
                "text": str(mid),
                "font_size": 14.0,
                "text_color": _GREEN,
                "background_color": _BLACK,
                **extra,
            }
        )
    if firsts:
        outlines.append(_points(ts, 1, firsts, _GREEN, 6.0, extra))
    doc = {"circles": [], "points": outlines, "texts": texts}
    return {"timestamp": ts, **doc, "metadata": []} if ros else doc


def camera_channels(w: McapFile, frames: list, ros: bool = False) -> None:
    """/camera/image and /camera/annotations, a message each a kept frame: JSON, or in the
    ROS 2 form (ros) foxglove_msgs' CDR."""
    if not frames:
        return
    times = np.array([EPOCH_NS + int(round(f.t * 1e9)) for f in frames], dtype=np.int64)
    images, notes = [], []
    for t, f in zip(times.tolist(), frames, strict=True):
        if ros:
            ts = dict(zip(("sec", "nanosec"), divmod(t, 10**9), strict=True))
            image = {"timestamp": ts, "frame_id": FRAME_ID, "data": f.jpeg, "format": "jpeg"}
            images.append(ros2.encode("foxglove_msgs/CompressedImage", image))
            notes.append(
                ros2.encode("foxglove_msgs/ImageAnnotations", annotations(ts, f.found, True))
            )
            continue
        ts = stamp(t)
        data = base64.b64encode(f.jpeg).decode()
        images.append(
            json_bytes({"timestamp": ts, "frame_id": FRAME_ID, "data": data, "format": "jpeg"})
        )
        notes.append(json_bytes(annotations(ts, f.found)))
    if ros:
        meta = ros2.CHANNEL_METADATA
        image_channel = cdr_channel(w, "/camera/image", ros2.COMPRESSED_IMAGE, meta)
        note_channel = cdr_channel(w, "/camera/annotations", ros2.IMAGE_ANNOTATIONS, meta)
    else:
        image_channel = json_channel(w, "/camera/image", "foxglove.CompressedImage")
        note_channel = json_channel(w, "/camera/annotations", "foxglove.ImageAnnotations")
    w.messages(image_channel, times, images)
    w.messages(note_channel, times, notes)

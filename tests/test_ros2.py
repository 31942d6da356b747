"""Logs that ROS 2's tools read (issue 48): the ROS 2 form of a log (`--log-format ros2`)
read by rosbags (ROS 2's pure-Python reader and converter) and by mcap's own reader with
mcap-ros2-support, every message the values of the default form's log of the same case; the
interface package the writer's definitions; the default form as it was."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from commands import dockctl
from mcap.reader import make_reader
from test_mcaplog import decoded

from dockctl.logs import ros2
from dockctl.logs.channels import CUSTOM, custom_msgdef
from dockctl.logs.ros2_package import interface_package

rosbags = pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = {
    "smoke": ("scenarios/smoke.yaml", "c0000"),
    "rough_sea": ("scenarios/rough_sea.yaml", "c0001"),
}


@pytest.fixture(scope="module", params=list(CASES))
def logs(request, tmp_path_factory) -> dict[str, Path]:
    """One case's log in each form: smoke's, and one of rough_sea's (the filtered mode's
    sensors, thrusters, a current that varies)."""
    file, case = CASES[request.param]
    tmp = tmp_path_factory.mktemp(request.param)
    out = {}
    for form in ("foxglove", "ros2"):
        args = ("--only", case, "--logs", "all", "--no-report", "--log-format", form)
        r = dockctl("run", file, "-o", tmp / form, *args)
        assert r.returncode in (0, 1), r.stderr
        [out[form]] = (tmp / form / "logs").glob("*.mcap")
    return out


def _rosbags_messages(path: Path) -> list[tuple[str, str, int, object]]:
    with AnyReader([path]) as reader:
        return [
            (c.topic, c.msgtype, t, reader.deserialize(raw, c.msgtype))
            for c, t, raw in reader.messages()
        ]


def _stamp(t) -> int:
    return t.sec * 10**9 + t.nanosec


def _xyz(v, keys="xyz") -> list[float]:
    return [getattr(v, k) for k in keys]


def test_rosbags_decodes_every_message_with_the_default_forms_values(logs):
    ours = _rosbags_messages(logs["ros2"])
    with open(logs["ros2"], "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        assert len(ours) == reader.get_summary().statistics.message_count
    by_topic: dict[str, list] = {}
    for topic, kind, t, msg in ours:
        by_topic.setdefault(topic, []).append((kind, t, msg))
    default = {}
    for topic, _, t, doc in decoded(logs["foxglove"]):
        default.setdefault(topic, []).append((t, doc))
    assert set(by_topic) == set(default)
    for topic, theirs in default.items():
        mine = by_topic[topic]
        assert [t for _, t, _ in mine] == [t for t, _ in theirs], topic
        for (kind, _, msg), (_, doc) in zip(mine, theirs, strict=True):
            _same(topic, kind, msg, doc)


def _same(topic: str, kind: str, msg, doc: dict) -> None:
    """A message of the ROS 2 form against the default form's of the same time."""
    if topic in CUSTOM:
        assert kind == ros2.custom_name(CUSTOM[topic][0])
        assert {k: getattr(msg, k) for k in doc} == doc
    elif topic == "/tf":
        assert kind == "tf2_msgs/msg/TFMessage"
        [tf] = msg.transforms
        assert (tf.header.frame_id, tf.child_frame_id) == (
            doc["parent_frame_id"],
            doc["child_frame_id"],
        )
        assert _stamp(tf.header.stamp) == _stamp_of(doc["timestamp"])
        assert _xyz(tf.transform.translation) == _xyz_of(doc["translation"])
        assert _xyz(tf.transform.rotation, "xyzw") == _xyz_of(doc["rotation"], "xyzw")
    elif topic == "/vehicle/pose":
        assert kind == "geometry_msgs/msg/PoseStamped"
        assert msg.header.frame_id == doc["frame_id"]
        assert _xyz(msg.pose.position) == _xyz_of(doc["pose"]["position"])
        assert _xyz(msg.pose.orientation, "xyzw") == _xyz_of(doc["pose"]["orientation"], "xyzw")
    elif topic == "/events":
        assert kind == "foxglove_msgs/msg/Log"
        assert (msg.level, msg.message, msg.name) == (doc["level"], doc["message"], doc["name"])
        assert _stamp(msg.timestamp) == _stamp_of(doc["timestamp"])
    else:
        assert (topic, kind) == ("/scene", "foxglove_msgs/msg/SceneUpdate")
        _same_tree(_plain(msg), doc)


def _stamp_of(ts: dict) -> int:
    return ts["sec"] * 10**9 + ts.get("nanosec", ts.get("nsec"))


def _xyz_of(d: dict, keys="xyz") -> list[float]:
    return [d[k] for k in keys]


def _plain(msg):
    """A rosbags message as dicts and lists (numpy arrays of numbers as lists; its type's
    constants, LINE_STRIP and the like, left out)."""
    if hasattr(msg, "__dataclass_fields__"):
        fields = [k for k in msg.__dataclass_fields__ if k != "__msgtype__" and not k.isupper()]
        return {k: _plain(getattr(msg, k)) for k in fields}
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    return [_plain(m) for m in msg] if isinstance(msg, list) else msg


def _same_tree(ros, js, where="") -> None:
    """The scene's entities alike, numbers to the nine digits the JSON form writes."""
    if isinstance(js, dict):
        keys = {("nanosec" if k == "nsec" else k) for k in js}
        assert set(ros) == keys, where
        for k, v in js.items():
            _same_tree(ros["nanosec" if k == "nsec" else k], v, f"{where}.{k}")
    elif isinstance(js, list):
        assert len(ros) == len(js), where
        for i, (a, b) in enumerate(zip(ros, js, strict=True)):
            _same_tree(a, b, f"{where}[{i}]")
    elif isinstance(js, float) or isinstance(ros, float):
        assert math.isclose(ros, js, rel_tol=1e-8, abs_tol=1e-12), (where, ros, js)
    else:
        assert ros == js, where


def test_mcaps_own_reader_decodes_every_message_against_foxgloves_schemas(logs):
    """mcap-ros2-support decodes each CDR message; the foxglove_msgs ones validate against
    Foxglove's official schemas (test_mcaplog.decoded)."""
    messages = decoded(logs["ros2"])
    with open(logs["ros2"], "rb") as f:
        summary = make_reader(f).get_summary()
    assert len(messages) == summary.statistics.message_count
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    for c in summary.channels.values():
        assert c.metadata == {"offered_qos_profiles": ros2.QOS}


def test_the_foxglove_layout_reads_the_same_plot_paths_in_the_ros2_form(logs):
    """Foxglove reads the ROS 2 form with the same layout: every plot path of
    foxglove/dockctl-layout.json whose topic the case logs resolves in its decoded messages,
    as in the default form's."""
    fields: dict[str, set] = {}
    for topic, _, _, doc in decoded(logs["ros2"]):
        fields.setdefault(topic, set()).update(doc)
    layout = json.loads((ROOT / "foxglove" / "dockctl-layout.json").read_text())
    paths = [p["value"] for panel in layout["configById"].values() for p in panel.get("paths", [])]
    logged = [p for p in paths if p.rsplit(".", 1)[0] in fields]
    assert len(logged) > len(paths) / 2
    for path in logged:
        topic, field = path.rsplit(".", 1)
        assert field in fields[topic], path


def test_every_channel_offers_the_qos_rosbag2_records(logs):
    with AnyReader([logs["ros2"]]) as reader:
        for c in reader.connections:
            [qos] = c.ext.offered_qos_profiles
            assert (qos.reliability.name, qos.durability.name) == ("RELIABLE", "VOLATILE")


def test_rosbags_convert_makes_a_ros1_bag_of_every_message(logs, tmp_path):
    from rosbags.rosbag1 import Reader

    bag = tmp_path / "case.bag"
    convert = Path(sys.executable).with_name("rosbags-convert")
    r = subprocess.run([convert, "--src", logs["ros2"], "--dst", bag], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    with Reader(bag) as r:
        assert r.message_count == len(_rosbags_messages(logs["ros2"]))
        assert {c.msgtype for c in r.connections} >= {"tf2_msgs/msg/TFMessage"}


def test_the_interface_package_holds_the_writers_definitions():
    """ros2/dockctl_msgs is the package logs.ros2_package writes: a .msg file a plot
    channel, each the definition its log's schema carries, and rosbags parses each."""
    from rosbags.typesys import get_types_from_msg

    folder = ROOT / "ros2" / "dockctl_msgs"
    files = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}
    package = interface_package()
    assert files == set(package)
    for path, text in package.items():
        assert (folder / path).read_text() == text, path
    for topic, (name, _, _) in CUSTOM.items():
        kind = name.rpartition("/")[2]
        text = (folder / "msg" / f"{kind}.msg").read_text()
        assert text == custom_msgdef(topic)
        assert set(get_types_from_msg(text, ros2.custom_name(name))) == {ros2.custom_name(name)}
    assert "rosidl_generate_interfaces(${PROJECT_NAME}" in package["CMakeLists.txt"]


def test_the_default_forms_run_is_as_it_was_and_a_resume_keeps_its_form(tmp_path):
    """The default form's manifest names no form (its bytes as before); a run is resumed in
    the form it was started in."""
    f = ROOT / "scenarios" / "smoke.yaml"
    for form in ("foxglove", "ros2"):
        r = dockctl("run", f, "-o", tmp_path / form, "--no-report", "--log-format", form)
        assert r.returncode == 0, r.stderr
    manifests = {form: json.loads((tmp_path / form / "run.json").read_text()) for form in
                 ("foxglove", "ros2")}  # fmt: skip
    assert "log_format" not in manifests["foxglove"]
    assert manifests["ros2"]["log_format"] == "ros2"
    r = dockctl("run", f, "-o", tmp_path / "ros2", "--resume", "--log-format", "foxglove")
    assert (r.returncode, r.stderr.strip()) == (
        2,
        f"--log-format: the run in {tmp_path / 'ros2'} was started with --log-format ros2",
    )

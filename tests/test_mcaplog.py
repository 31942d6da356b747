"""MCAP logs read back: every message against its official or own JSON Schema."""

import base64
import functools
import json
import math
from collections import Counter
from pathlib import Path

import jsonschema
import pytest
import yaml
from commands import cases, dockctl, write
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from dockctl import logs

pytestmark = pytest.mark.slow  # campaigns logged and every message decoded

LOGGED = """\
name: logged
seed: 9
base:
  current: {speed: 0.3}
  time_limit_s: 90
sweep:
  current.direction_deg: [150, -30]
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("logged")
    f = write(tmp, LOGGED)
    r = dockctl("run", f, "-o", tmp / "run", "--logs", "all")
    assert r.returncode == 0, r.stdout + r.stderr
    return tmp / "run"


def _messages(path, topic):
    with open(path, "rb") as f:
        return [m for _, _, m in make_reader(f).iter_messages(topics=[topic])]


def _no_nan(text: str) -> None:
    def bad(c):
        raise AssertionError(f"non-finite number {c}")

    json.loads(text, parse_constant=bad)


@functools.cache
def decoded(path):
    """(topic, schema name, log time, decoded message as a dict) for every message of a log,
    in log-time order, each decoded by its channel's encoding with a decoder independent of
    dockctl's writer: mcap's ROS 2 decoder for CDR, json for JSON (checked by jsonschema
    against the official Foxglove schema); the reader checks every CRC on the way. Decoded
    once a session (the decoder takes seconds a log): callers only read the list."""
    from mcap_ros2.decoder import DecoderFactory

    out = []
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        validators = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if channel.message_encoding == "cdr":
                assert schema.encoding == "ros2msg"
                if schema.id not in DECODE:  # building a decoder parses the schema's text
                    DECODE[schema.id] = DecoderFactory().decoder_for("cdr", schema)
                decode = DECODE[schema.id]
                doc = _as_dict(decode(message.data))
                if schema.name.startswith("foxglove_msgs/msg/"):  # Foxglove's, in ROS 2 form
                    name = "foxglove." + schema.name.rsplit("/", 1)[1]
                    if name not in validators:
                        validators[name] = jsonschema.Draft202012Validator(logs.FOXGLOVE[name])
                    validators[name].validate(_ros_time_as_foxglove(doc))
            else:
                assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
                if schema.name not in validators:
                    official = json.loads(schema.data)
                    assert official == logs.FOXGLOVE[schema.name]
                    validators[schema.name] = jsonschema.Draft202012Validator(official)
                _no_nan(message.data.decode())
                doc = json.loads(message.data)
                validators[schema.name].validate(doc)
            out.append((channel.topic, schema.name, message.log_time, doc))
    DECODE.clear()
    return out


DECODE: dict = {}


def _as_dict(msg):
    if hasattr(msg, "__slots__"):
        return {k: _as_dict(getattr(msg, k)) for k in msg.__slots__}
    return [_as_dict(m) for m in msg] if isinstance(msg, list) else msg


def _ros_time_as_foxglove(doc):
    """builtin_interfaces/Time says nanosec where Foxglove's JSON schema says nsec; a uint8[]
    is bytes where JSON has base64."""
    if isinstance(doc, bytes | bytearray):
        return base64.b64encode(doc).decode()
    if isinstance(doc, dict):
        return {("nsec" if k == "nanosec" else k): _ros_time_as_foxglove(v) for k, v in doc.items()}
    return doc


FILTERED_ONLY = {"/navigation/usbl", "/navigation/dvl", "/navigation/depth", "/navigation/ahrs"}
THRUSTERS_ONLY = {"/control/thrusters"}  # propulsion.model: thrusters


def test_one_valid_mcap_per_case_and_every_message_decodes(run_dir):
    log_files = [run_dir / c["log"] for c in cases(run_dir)]
    assert len(log_files) == 2 and all(p.is_file() for p in log_files)
    assert not list((run_dir / "logs").glob(".*tmp"))
    for path in log_files:
        with open(path, "rb") as f:
            summary_section = make_reader(f).get_summary()
        assert summary_section.statistics.message_count > 1000
        assert summary_section.chunk_indexes and summary_section.attachment_indexes
        with open(path, "rb") as f:  # a linear read checks the data section's CRC too
            records = list(StreamReader(f, validate_crcs=True).records)
        assert type(records[-1]).__name__ == "Footer"
        messages = decoded(path)
        counts = Counter(t for t, _, _, _ in messages)
        expected = {"/tf", "/vehicle/pose", "/scene", "/events", *logs.CUSTOM}
        expected -= FILTERED_ONLY | THRUSTERS_ONLY
        assert set(counts) == expected  # no sensors' samples outside the filtered mode
        assert counts.total() == summary_section.statistics.message_count
        for topic, (_, _, fields) in logs.CUSTOM.items():
            if topic in FILTERED_ONLY | THRUSTERS_ONLY:
                continue
            doc = next(d for t, _, _, d in messages if t == topic)
            assert list(doc) == ["t", *(f for f, _, _, _ in fields)]
            assert all(math.isfinite(v) for v in doc.values())
        n = counts["/vehicle/pose"]
        phases = [d["phase"] for t, _, _, d in messages if t == "/mission"]
        assert counts["/vehicle/state"] == counts["/control/forces"] == n
        assert counts["/observer"] == counts["/estimates"] == pytest.approx(n / 5, abs=2)  # 10 Hz
        assert counts["/predock"] + counts["/docking"] == n - 1  # each while its step runs
        assert phases[0] == 1 and phases[-1] == 3 and 2 in phases
        assert counts["/tf"] == n + counts["/scene"]  # static world->ned with every scene


def test_log_times_are_mission_time_after_the_epoch_and_events_interleave(run_dir):
    messages = decoded(run_dir / "logs" / "c0000_direction_deg150.mcap")
    times = [t for _, _, t, _ in messages]
    assert times == sorted(times) and times[0] == logs.EPOCH_NS  # 2024-01-01T00:00:00Z
    state = [(t, d["t"]) for topic, _, t, d in messages if topic == "/vehicle/state"]
    assert all(abs((t - logs.EPOCH_NS) / 1e9 - sim_t) < 1e-6 for t, sim_t in state)
    order = [topic for topic, _, _, _ in messages]
    switch = next(
        i
        for i, (tp, _, _, d) in enumerate(messages)
        if tp == "/events" and "switch" in d["message"]
    )
    assert "/vehicle/state" in order[:switch] and "/vehicle/state" in order[switch:]


@pytest.fixture(scope="module")
def sea_log(tmp_path_factory):
    """The log of moving_sea.yaml's first case: the filtered mode's sensors, the robust
    variant, thrusters."""
    out = tmp_path_factory.mktemp("moving_sea") / "run"
    args = ("--only", "c0000", "--logs", "all", "--no-report")
    r = dockctl("run", "scenarios/moving_sea.yaml", "-o", out, *args)
    assert r.returncode == 1, r.stdout + r.stderr  # one case cannot meet a 98% lower bound
    [log] = (out / "logs").glob("*.mcap")
    return log


def test_the_sensors_samples_are_logged_as_they_arrive(sea_log):
    """/navigation/usbl, dvl, depth, ahrs and /camera/frame: one message a sample at its
    arrival time, at each sensor's rate (camera frames in step 2 only); a USBL fix is of the
    position its age (the latency) earlier, off the truth by its noise."""
    messages = decoded(sea_log)
    by_topic: dict[str, list] = {}
    for topic, _, t, doc in messages:
        by_topic.setdefault(topic, []).append((t, doc))
    assert set(logs.CUSTOM) <= set(by_topic)
    for topic, (_, _, fields) in logs.CUSTOM.items():
        assert list(by_topic[topic][0][1]) == ["t", *(f for f, _, _, _ in fields)]
    period = {
        "/navigation/usbl": 1.0,
        "/navigation/dvl": 0.2,
        "/navigation/depth": 0.1,
        "/navigation/ahrs": 0.02,
        "/camera/frame": 1 / 15,
    }
    for topic, p in period.items():
        t = [d["t"] for _, d in by_topic[topic]]
        assert all(abs((lt - logs.EPOCH_NS) / 1e9 - d["t"]) < 1e-6 for lt, d in by_topic[topic])
        steps = {round(b - a, 6) for a, b in zip(t, t[1:], strict=False)}
        assert steps == {round(p, 2)} if topic != "/camera/frame" else max(steps) < p + 0.011
    state = {round(d["t"], 6): d for _, d in by_topic["/vehicle/state"]}
    fixes = [d for _, d in by_topic["/navigation/usbl"]]
    assert {round(d["age"], 6) for d in fixes} == {0.2}
    errors = [
        math.hypot(d["x"] - state[k]["x"], d["y"] - state[k]["y"])
        for d in fixes
        if (k := round(d["t"] - d["age"], 6)) in state
    ]
    first = cases(sea_log.parent.parent)[0]
    sigma = first["params"]["navigation.usbl.sigma_m"]
    assert len(errors) > 50 and 0.5 * sigma < sorted(errors)[len(errors) // 2] < 2 * sigma
    switch = first["switch_time_s"]
    frames = [d for _, d in by_topic["/camera/frame"]]
    assert abs(frames[0]["t"] - switch) < 1e-6 and all(d["points"] > 0 for d in frames[:5])
    assert frames[0]["seen"] == 1


def test_the_foxglove_layout_s_plot_paths_resolve_in_decoded_messages(run_dir, sea_log):
    """In the log of a case with ideal sensors and in one of the filtered mode's with
    thrusters."""
    fields: dict[str, set] = {}
    for log in (run_dir / "logs" / "c0000_direction_deg150.mcap", sea_log):
        for topic, _, _, doc in decoded(log):
            fields.setdefault(topic, set()).update(doc)
    layout = json.loads(Path("foxglove/dockctl-layout.json").read_text())
    paths = [p["value"] for panel in layout["configById"].values() for p in panel.get("paths", [])]
    assert paths
    for path in paths:
        topic, field = path.rsplit(".", 1)
        assert field in fields[topic], path


def test_custom_message_definitions_describe_every_field():
    for topic, (name, _, fields) in logs.CUSTOM.items():
        lines = [x for x in logs.custom_msgdef(topic).splitlines() if not x.startswith("#")]
        assert [x.split()[1] for x in lines] == ["t", *(f for f, _, _, _ in fields)]
        assert all("  # " in x for x in lines) and name.startswith("dockctl/msg/")
        # 4-byte CDR header, float64 t, then 4-byte numbers: no padding
        assert logs.cdr_dtype(topic).itemsize == 4 + 8 + 4 * len(fields)


def test_events_metadata_and_scene(run_dir):
    path = run_dir / "logs" / "c0000_direction_deg150.mcap"
    with open(path, "rb") as f:
        reader = make_reader(f)
        events = [
            json.loads(m.data)["message"] for _, _, m in reader.iter_messages(topics=["/events"])
        ]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        scenes = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/scene"])]

    poses = [d for topic, _, _, d in decoded(path) if topic == "/vehicle/pose"]
    assert events[0] == "start"
    assert "switch to step 2 (visual-servo docking)" in events
    assert any(e.startswith("touchdown: offset") for e in events)
    assert events[-1] == "outcome: docked"
    assert set(meta) == {"scenario", "case", "dockctl", "controller", "outcome"}
    assert meta["controller"] == {
        "name": "paper",
        "package": f"dockctl {meta['dockctl']['version']}",
    }
    assert json.loads(meta["outcome"]["outcome"]) == "docked"
    assert json.loads(meta["scenario"]["current.speed"]) == 0.3
    assert meta["case"]["id"] == "c0000_direction_deg150"
    ids = [e["id"] for e in scenes[-1]["entities"]]
    assert ids == ["platform", "vehicle", "current", "dp_target", "trajectory"]
    trail = scenes[-1]["entities"][-1]["lines"][0]["points"]
    last = poses[-1]["pose"]["position"]
    assert trail[-1] == pytest.approx({"x": last["x"], "y": last["y"], "z": last["z"]}, rel=1e-8)
    assert trail[0]["x"] == pytest.approx(-10.0)
    # the vehicle's attitude quaternion is a unit quaternion
    q = poses[len(poses) // 2]["pose"]["orientation"]
    assert math.isclose(sum(v * v for v in q.values()), 1.0, rel_tol=1e-8)  # 9 digits


def test_the_attachment_reproduces_the_case(run_dir, tmp_path):
    log = run_dir / "logs" / "c0001_direction_deg-30.mcap"
    extracted = tmp_path / "repro.yaml"
    r = dockctl("inspect", log, "--extract-scenario", extracted)
    assert r.returncode == 0, r.stderr
    assert yaml.safe_load(extracted.read_text())["case_seeds"]
    again = dockctl("run", "--no-report", extracted, "-o", tmp_path / "again", "--logs", "none")
    assert again.returncode == 0, again.stderr
    original = cases(run_dir)[1]
    [rerun] = cases(tmp_path / "again")
    # alone it runs in a batch of one: numbers agree to the last few bits, the rest exactly
    assert rerun["outcome"] == original["outcome"] == "docked"
    assert rerun["seed"] == original["seed"] and rerun["success"] == original["success"]
    for key in (
        "time_to_dock_s",
        "switch_time_s",
        "landing_offset_m",
        "touchdown_speed_mps",
        "max_roll_rad",
    ):
        assert rerun[key] == pytest.approx(original[key], rel=1e-9), key
    for a, sat in original["saturation"].items():
        assert rerun["saturation"][a] == pytest.approx(sat, rel=1e-9, abs=1e-12), a
    assert rerun["params"] == {}  # a reproduction file has no sweep: the values are in its base


def test_inspect_prints_channels_and_outcome(run_dir):
    r = dockctl("inspect", run_dir / "logs" / "c0001_direction_deg-30.mcap")
    assert r.returncode == 0
    for topic in ("/tf", "/scene", "/events", "/vehicle/state", "/docking", "/estimates"):
        assert topic in r.stdout
    assert "foxglove.SceneUpdate" in r.stdout
    assert "case c0001_direction_deg-30" in r.stdout and ": docked, docked at" in r.stdout


def test_inspect_rejects_a_non_mcap_file(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file at all")
    r = dockctl("inspect", bad)
    assert r.returncode == 2
    assert r.stderr.strip() == f"{bad}: not an MCAP file (it does not begin with MCAP's magic)"
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "scenario, cases", [("current_sweep", "c0014"), ("paper_docking", "c0000")]
)
def test_every_message_of_the_shipped_scenarios_logs_decodes(scenario, cases, tmp_path):
    """Whole logs of the shipped scenarios, every message decoded: the main job's case in its
    strongest current, 0.4 m/s towards 150 degrees (its 18 logs are written by the same code,
    and the decoder takes some ten seconds a log), and the paper's step-2 run."""
    out = tmp_path / "run"
    r = dockctl("run", f"scenarios/{scenario}.yaml", "-o", out, "--no-report", "--only", cases)
    assert r.returncode == 0
    log_files = sorted((out / "logs").glob("*.mcap"))
    assert [p.stem.split("_")[0] for p in log_files] == cases.split(",")
    for log in log_files:
        messages = decoded(log)
        with open(log, "rb") as f:
            assert len(messages) == make_reader(f).get_summary().statistics.message_count


def test_every_message_index_points_at_its_message(run_dir):
    """Read linearly: each chunk's CRC, and every message index entry names the time of the
    message record at its offset in the chunk."""
    import struct

    import zstandard

    path = run_dir / "logs" / "c0000_direction_deg150.mcap"
    with open(path, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True, emit_chunks=True).records)
    chunk, entries = None, 0
    for rec in records:
        kind = type(rec).__name__
        if kind == "Chunk":
            chunk = zstandard.ZstdDecompressor().decompress(rec.data, rec.uncompressed_size)
        elif kind == "MessageIndex":
            for log_time, offset in rec.records:
                op, _, channel, _, t = struct.unpack_from("<BQHIQ", chunk, offset)
                assert (op, channel, t) == (0x05, rec.channel_id, log_time)
                entries += 1
    with open(path, "rb") as f:
        assert entries == make_reader(f).get_summary().statistics.message_count > 1000

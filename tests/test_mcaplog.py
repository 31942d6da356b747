"""MCAP logs read back: every message against its official or own JSON Schema."""

import json
import math
from pathlib import Path

import jsonschema
import pytest
import yaml
from mcap.reader import make_reader
from test_cli import dockctl, write

from dockctl import mcaplog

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


def test_one_valid_mcap_per_case_and_every_message_matches_its_schema(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    logs = [run_dir / c["log"] for c in summary["cases"]]
    assert len(logs) == 2 and all(p.is_file() for p in logs)
    assert not list((run_dir / "logs").glob(".*tmp"))
    for path in logs:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary_section = reader.get_summary()
            assert summary_section.statistics.message_count > 1000
            assert summary_section.chunk_indexes  # indexed, chunked
            validators = {}
            counts: dict[str, int] = {}
            for schema, channel, message in reader.iter_messages():
                assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
                if schema.name not in validators:
                    doc = json.loads(schema.data)
                    if schema.name.startswith("foxglove."):
                        assert doc == mcaplog.FOXGLOVE[schema.name]  # the official schema, exactly
                    validators[schema.name] = jsonschema.Draft202012Validator(doc)
                text = message.data.decode()
                _no_nan(text)
                validators[schema.name].validate(json.loads(text))
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
        expected = {"/tf", "/vehicle/pose", "/scene", "/events", *mcaplog.CUSTOM}
        assert set(counts) == expected
        n = counts["/vehicle/pose"]
        phases = [json.loads(m.data)["phase"] for m in _messages(path, "/mission")]
        assert counts["/vehicle/state"] == counts["/control/forces"] == n
        assert counts["/observer"] == counts["/estimates"] == pytest.approx(n / 5, abs=2)  # 10 Hz
        assert counts["/predock"] + counts["/docking"] == n - 1  # each while its step runs
        assert phases[0] == 1 and phases[-1] == 3 and 2 in phases
        assert counts["/tf"] == n + counts["/scene"]  # static world->ned with every scene


def test_custom_schemas_describe_every_field_and_forbid_others():
    for topic in mcaplog.CUSTOM:
        s = mcaplog.custom_schema(topic)
        assert s["additionalProperties"] is False
        assert set(s["required"]) == set(s["properties"])
        assert all(p["description"] for p in s["properties"].values())
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate({"t": 0.0}, s)


def test_events_metadata_and_scene(run_dir):
    path = run_dir / "logs" / "c0000_direction_deg150.mcap"
    with open(path, "rb") as f:
        reader = make_reader(f)
        events = [
            json.loads(m.data)["message"] for _, _, m in reader.iter_messages(topics=["/events"])
        ]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        scenes = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/scene"])]
        poses = [json.loads(m.data) for _, _, m in reader.iter_messages(topics=["/vehicle/pose"])]
    assert events[0] == "start"
    assert "switch to step 2 (visual-servo docking)" in events
    assert any(e.startswith("touchdown: offset") for e in events)
    assert events[-1] == "outcome: docked"
    assert set(meta) == {"scenario", "case", "dockctl", "outcome"}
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
    again = dockctl("run", extracted, "-o", tmp_path / "again", "--logs", "none")
    assert again.returncode == 0, again.stderr
    original = json.loads((run_dir / "summary.json").read_text())["cases"][1]
    [rerun] = json.loads((tmp_path / "again" / "summary.json").read_text())["cases"]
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


def test_layout_file_names_existing_topics():
    layout = json.loads(Path("foxglove/dockctl-layout.json").read_text())
    topics = {"/tf", "/vehicle/pose", "/scene", "/events", *mcaplog.CUSTOM}
    for panel in layout["configById"].values():
        for p in panel.get("paths", []):
            topic, field = p["value"].rsplit(".", 1)
            assert topic in topics
            assert field in mcaplog.custom_schema(topic)["properties"]

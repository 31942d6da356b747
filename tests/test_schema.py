"""The JSON Schema for editors: shipped, in sync, described, and in agreement with
`dockctl validate` on a corpus of good and bad campaign files."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import yaml
from commands import dockctl

from dockctl.campaign.schema import BEYOND, SHIPPED, schema_text

ROOT = Path(__file__).resolve().parent.parent
CORPUS = Path(__file__).resolve().parent / "corpus"
SHIPPED_SCHEMA = json.loads((ROOT / SHIPPED).read_text())
VALIDATOR = jsonschema.Draft202012Validator(SHIPPED_SCHEMA)


def test_the_shipped_schema_is_the_one_dockctl_prints_and_writes(tmp_path):
    r = dockctl("schema")
    assert r.returncode == 0 and r.stdout == (ROOT / SHIPPED).read_text() == schema_text()
    r = dockctl("schema", "-o", tmp_path / "s.json")
    assert r.returncode == 0 and r.stdout == ""
    assert (tmp_path / "s.json").read_text() == (ROOT / SHIPPED).read_text()


def test_the_schema_is_draft_2020_12_with_an_id_and_every_property_described():
    jsonschema.Draft202012Validator.check_schema(SHIPPED_SCHEMA)
    assert SHIPPED_SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert SHIPPED_SCHEMA["$id"] == "urn:dockctl:schema:campaign"
    undescribed = []

    def walk(node, where):
        if isinstance(node, dict):
            for key, prop in node.get("properties", {}).items():
                if not prop.get("description"):
                    undescribed.append(f"{where}.{key}")
            for key, v in node.items():
                walk(v, f"{where}/{key}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]")

    walk(SHIPPED_SCHEMA, "")
    assert undescribed == []
    expect = SHIPPED_SCHEMA["$defs"]["Expect"]["properties"]
    assert "Wilson" in expect["min_success_rate_ci95_low"]["description"]
    for internal in ("batch_size", "max_cases", "case_seeds"):
        assert SHIPPED_SCHEMA["properties"][internal]["description"]


def test_sweep_and_draw_paths_are_listed_with_their_fields_types_and_ranges():
    sweep = SHIPPED_SCHEMA["properties"]["sweep"]
    assert sweep["additionalProperties"] is False
    speed = sweep["properties"]["current.speed"]
    assert speed["items"]["type"] == "number"
    assert (speed["items"]["minimum"], speed["items"]["maximum"]) == (0.0, 3.0)
    assert "m/s" in speed["description"]
    assert sweep["properties"]["camera.width_px"]["items"]["type"] == "integer"
    variants = sweep["properties"]["control.variant"]["items"]["enum"]
    assert variants == ["paper", "robust", "los_pid", "los_pid_py"]  # with the example's
    params = SHIPPED_SCHEMA["$defs"]["MonteCarlo"]["properties"]["params"]
    draws = params["properties"]["start.x"]
    ref = draws["$ref"].rsplit("/", 1)[-1]
    dists = SHIPPED_SCHEMA["$defs"][ref]["oneOf"]
    uniform = dists[0]["properties"]
    assert (uniform["low"]["minimum"], uniform["high"]["maximum"]) == (-1000, 1000)
    enabled = SHIPPED_SCHEMA["$defs"][params["properties"]["camera.enabled"]["$ref"].split("/")[-1]]
    assert [d["properties"]["dist"]["const"] for d in enabled["oneOf"]] == ["choice"]


def test_every_shipped_scenario_names_the_schema_and_satisfies_it():
    for f in sorted((ROOT / "scenarios").glob("*.yaml")):
        text = f.read_text()
        assert text.startswith("# yaml-language-server: $schema=../schema/campaign.schema.json\n")
        VALIDATOR.validate(yaml.safe_load(text))


def _verdicts(kind: str) -> dict[str, tuple[bool, bool]]:
    """(dockctl validate accepts, the JSON Schema accepts) for each corpus file."""
    files = sorted((CORPUS / kind).glob("*.yaml"))
    r = dockctl("validate", "--json", *files)
    cli = {Path(x["file"]).name: x["ok"] for x in json.loads(r.stdout)["files"]}
    return {f.name: (cli[f.name], VALIDATOR.is_valid(yaml.safe_load(f.read_text()))) for f in files}


def test_validate_and_the_schema_agree_on_the_corpus():
    good, bad = _verdicts("good"), _verdicts("bad")
    assert len(good) + len(bad) >= 30
    assert {name: v for name, v in good.items() if v != (True, True)} == {}
    assert {name: v for name, v in bad.items() if v != (False, False)} == {}


def test_what_only_validate_can_check_is_named_in_the_schema():
    """Checks that compare fields with each other are beyond JSON Schema: validate rejects
    these files, the schema cannot, and its description says so."""
    beyond = _verdicts("beyond")
    assert beyond and all(v == (False, True) for v in beyond.values()), beyond
    for item in BEYOND:
        assert item in SHIPPED_SCHEMA["description"]

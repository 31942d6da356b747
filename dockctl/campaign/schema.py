"""The JSON Schema of campaign files, for editors (yaml-language-server) and other tools.

pydantic's schema of the models, made as strict as `dockctl validate` where JSON Schema can say
it: the dotted paths allowed under `sweep` and `monte_carlo.params` are listed, each with the
value type and range of the field it sets, and every property carries a description. The file
shipped as schema/campaign.schema.json is this function's output (a test keeps them in sync).
"""

from __future__ import annotations

import copy
import json
from typing import Any

from dockctl.campaign.models import Campaign
from dockctl.campaign.paths import SCENARIO_LEAVES

SHIPPED = "schema/campaign.schema.json"  # in the repository; scenarios point their editors to it

DRAFT = "https://json-schema.org/draft/2020-12/schema"
ID = "urn:dockctl:schema:campaign"
# what dockctl validate checks and a JSON Schema cannot say (compares fields with each other)
BEYOND = (
    "low below high in uniform and truncnormal draws",
    "one weight per value in choice draws",
    "a field is not both swept and drawn",
    "the case count within max_cases, and one case seed per case",
    "navigation.usbl.latency_s within the navigation filter's history at the given dt",
    "time_limit_s at least one step of dt, and at most 1e9 steps",
    "integers written as integers (JSON Schema takes 1.0 for an integer)",
    "control.current_estimate: filter only with navigation.mode: filtered",
    "a thruster fault only with propulsion.model: thrusters, on a thruster of the layout",
    "time windows (outages) with start below end",
    "vehicle.file naming a shipped vehicle or a vehicle file, itself validated",
    "site.depth_m putting the DP plane at least 1 m below the surface",
    "waves.significant_height_m with a peak_period_s or a sea_state",
    "camera.pattern.markers naming a shipped pattern; camera.model: rendered with one, and OpenCV",
    "control.k_sway, k_pitch and k_pitch_rate only for a vehicle file with bounds.tau_v, tau_q",
)


def campaign_schema() -> dict[str, Any]:
    """The JSON Schema document (draft 2020-12)."""
    doc = Campaign.model_json_schema()
    defs = doc["$defs"]
    mc = defs["MonteCarlo"]["properties"]
    _controllers(defs)
    doc["properties"]["sweep"] = _sweep(defs, doc["properties"]["sweep"])
    mc["params"] = _params(defs, mc["params"])
    _describe(doc, defs)
    for d in defs.values():
        _describe(d, defs)
    beyond = "; ".join(BEYOND)
    doc["description"] += f" Also checked by `dockctl validate`, beyond this schema: {beyond}."
    doc.pop("title")
    return {"$schema": DRAFT, "$id": ID, "title": "dockctl campaign file", **doc}


def _controllers(defs: dict[str, Any]) -> None:
    """control.variant: the controllers installed where the schema is made (the shipped file:
    the built-in two); control.params: each installed controller's parameters."""
    from dockctl.campaign.controllers import controllers

    known = {n: c for n, c in controllers().items() if not c.problem}
    props = defs["Control"]["properties"]
    props["variant"]["enum"] = list(known)
    params = props["params"]
    params.pop("additionalProperties", None)
    params["properties"] = {}
    for name, c in known.items():
        if c.params is not None:
            sub = c.params.model_json_schema(ref_template=f"#/$defs/{name}.{{model}}")
            for k, v in sub.pop("$defs", {}).items():
                defs[f"{name}.{k}"] = v
            params["properties"][name] = sub
    params["additionalProperties"] = False


def schema_text() -> str:
    return json.dumps(campaign_schema(), indent=1) + "\n"


def leaf_schema(defs: dict[str, Any], path: str) -> dict[str, Any]:
    """The schema of the scenario field at a dotted path (its type, range, description)."""
    node: dict[str, Any] = defs["Scenario"]
    for key in path.split("."):
        node = _resolved(defs, node)["properties"][key]
    out = copy.deepcopy(_resolved(defs, node))
    out.pop("default", None)
    out.pop("title", None)
    return out


def _resolved(defs: dict[str, Any], node: dict[str, Any]) -> dict[str, Any]:
    ref = node.get("$ref")
    return defs[ref.rsplit("/", 1)[-1]] if ref else node


def _sweep(defs: dict[str, Any], prop: dict[str, Any]) -> dict[str, Any]:
    paths = {}
    for path in SCENARIO_LEAVES:
        leaf = leaf_schema(defs, path)
        paths[path] = {
            "type": "array",
            "minItems": 1,
            "items": leaf,
            "description": f"Values of {path} (one grid axis): {leaf.get('description', '')}",
        }
    return {
        "type": "object",
        "description": prop["description"],
        "properties": paths,
        "additionalProperties": False,
    }


def _params(defs: dict[str, Any], prop: dict[str, Any]) -> dict[str, Any]:
    """Each path's distributions; fields of one type and range share a definition."""
    paths, shared = {}, {}
    for path, leaf_info in SCENARIO_LEAVES.items():
        leaf = leaf_schema(defs, path)
        kind = {k: v for k, v in leaf.items() if k != "description"}
        key = json.dumps(kind, sort_keys=True)
        if key not in shared:
            shared[key] = f"Draws{len(shared)}"
            defs[shared[key]] = {"oneOf": _distributions(defs, kind, leaf_info.numeric)}
        paths[path] = {
            "$ref": f"#/$defs/{shared[key]}",
            "description": f"Draws of {path}: {leaf.get('description', '')}",
        }
    return {
        "type": "object",
        "description": prop["description"],
        "properties": paths,
        "additionalProperties": False,
    }


def _distributions(defs: dict[str, Any], kind: dict[str, Any], numeric: bool) -> list[Any]:
    """The distributions a field of this type and range can be drawn from."""
    choice = copy.deepcopy(defs["Choice"])
    choice["properties"]["values"]["items"] = kind
    if not numeric:
        return [choice]
    return [
        _bounded(defs["Uniform"], kind),
        defs["Normal"],
        _bounded(defs["TruncNormal"], kind),
        choice,
    ]


def _bounded(dist: dict[str, Any], leaf: dict[str, Any]) -> dict[str, Any]:
    """A distribution whose low and high lie within the field's range."""
    out = copy.deepcopy(dist)
    number = next(o for o in leaf.get("anyOf", [leaf]) if o.get("type") in ("number", "integer"))
    bounds = {k: v for k, v in number.items() if "inimum" in k or "aximum" in k}
    for end in ("low", "high"):
        out["properties"][end] = {**out["properties"][end], **bounds}
    return out


def _describe(node: dict[str, Any], defs: dict[str, Any]) -> None:
    """A property without a description of its own takes that of the model it refers to."""
    for prop in node.get("properties", {}).values():
        if "description" not in prop and "$ref" in prop:
            prop["description"] = _resolved(defs, prop).get("description", "")

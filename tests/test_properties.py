"""Property-based tests: generated campaign documents, valid and invalid, and random text."""

import json
import re
from typing import get_args

import jsonschema
import pytest
import yaml
from commands import cases
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

from dockctl import campaign
from dockctl.campaign import yamlsrc
from dockctl.campaign.paths import nested
from dockctl.errors import ScenarioError

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LOCATED = re.compile(r"^gen\.yaml(:\d+:\d+)?: \S")
SCHEMA = campaign.Campaign.model_json_schema()
# built once: jsonschema.validate() would check the schema itself at every call
VALIDATOR = jsonschema.validators.validator_for(SCHEMA)(SCHEMA)

NUMERIC = {  # a scheduled thruster fault also needs thrusters, a site's depth room for the DP
    # plane, a wave height its period, R17's gains a vehicle that holds (schema.BEYOND): not
    # drawn here
    p: leaf
    for p, leaf in campaign.SCENARIO_LEAVES.items()
    if leaf.numeric
    and None not in leaf.bounds[:2]
    and p not in ("camera.frame_rate_hz", "site.depth_m", "waves.significant_height_m")
    and p not in ("control.k_sway", "control.k_pitch", "control.k_pitch_rate")
    and not p.startswith("faults.thruster.")
}


# within the fields' ranges, the step count's check beyond the schema: at least one step of dt
# and at most 1e9 (36000 s at 1e-4 s is 3.6e8 steps)
STEP_SAFE = {"time_limit_s": (0.1, 36000.0, False, False), "dt": (1e-4, 0.1, False, False)}


def value_for(path: str) -> st.SearchStrategy:
    leaf = NUMERIC[path]
    lo, hi, lo_open, hi_open = STEP_SAFE.get(path, leaf.bounds)
    if int in get_args(leaf.annotation) or leaf.annotation is int:
        return st.integers(int(lo) + lo_open, int(hi) - hi_open)
    return st.floats(lo, hi, exclude_min=lo_open, exclude_max=hi_open, allow_nan=False)


paths = st.sampled_from(sorted(NUMERIC))


@st.composite
def valid_documents(draw):
    chosen = draw(st.lists(paths, max_size=6, unique=True))
    base = {p: draw(value_for(p)) for p in chosen}
    base["steps"] = draw(st.sampled_from(["both", "predock", "docking"]))
    doc = {
        "name": draw(st.from_regex(r"[A-Za-z][A-Za-z0-9_-]{0,12}", fullmatch=True)),
        "base": nested(base),
    }
    if draw(st.booleans()):
        doc["seed"] = draw(st.integers(0, 2**62))
    swept = draw(st.lists(paths, max_size=2, unique=True))
    if swept:
        doc["sweep"] = {p: draw(st.lists(value_for(p), min_size=1, max_size=3)) for p in swept}
    if draw(st.booleans()):
        params = {}
        for p in draw(st.lists(paths, max_size=2, unique=True)):
            if p in swept:
                continue  # a field takes its values from the sweep or from the draws
            a, b = sorted(draw(st.lists(value_for(p), min_size=2, max_size=2, unique=True)))
            if a < b:
                params[p] = {"dist": "uniform", "low": a, "high": b}
        doc["monte_carlo"] = {"cases": draw(st.integers(1, 4)), "params": params}
    return doc


def load(doc_or_text) -> campaign.Loaded:
    text = (
        doc_or_text
        if isinstance(doc_or_text, str)
        else yaml.safe_dump(doc_or_text, sort_keys=False)
    )
    return campaign.from_source(yamlsrc.parse(text, "gen.yaml"), text)


@pytest.mark.slow
@SETTINGS
@given(valid_documents())
def test_valid_documents_load_and_agree_with_the_json_schema(doc):
    VALIDATOR.validate(doc)
    loaded = load(doc)
    resolved = loaded.campaign.model_dump(mode="json")
    VALIDATOR.validate(resolved)
    assert load(resolved).campaign == loaded.campaign  # the resolved file loads to the same
    cases = campaign.Cases(loaded.campaign)
    assert len(cases) == campaign.case_count(loaded.campaign)
    cases.scenario(cases[len(cases) - 1])


MUTATIONS = ["unknown_key", "out_of_range", "wrong_type", "bad_sweep_path", "bad_dist"]


@SETTINGS
@given(valid_documents(), st.sampled_from(MUTATIONS), paths, st.data())
def test_invalid_documents_raise_located_errors_only(doc, mutation, path, data):
    leaf = NUMERIC[path]
    lo, hi = leaf.bounds[:2]
    base = doc["base"]
    if mutation == "unknown_key":
        section = path.split(".")[0]
        if section in base and isinstance(base[section], dict):
            base[section]["zz_" + data.draw(st.from_regex(r"[a-z]{1,6}", fullmatch=True))] = 1
        else:
            base["zz_unknown"] = 1
    elif mutation == "out_of_range":
        base.update(
            nested({path: data.draw(st.sampled_from([lo - 1 - abs(lo), hi + 1 + abs(hi)]))})
        )
    elif mutation == "wrong_type":
        base.update(nested({path: data.draw(st.sampled_from(["fast", [1, 2], {"a": 1}]))}))
    elif mutation == "bad_sweep_path":
        doc["sweep"] = {path + "x": [1]}
    else:
        doc["monte_carlo"] = {
            "cases": 2,
            "params": {path: {"dist": data.draw(st.sampled_from(["gauss", "uniform"]))}},
        }
    with pytest.raises(ScenarioError) as exc:
        load(doc)
    assert exc.value.problems
    assert all(LOCATED.match(p) for p in exc.value.problems), exc.value.problems


@SETTINGS
@given(st.text(max_size=300))
def test_arbitrary_text_never_escapes_as_another_exception(text):
    try:
        load(text)
    except ScenarioError as exc:
        assert all(LOCATED.match(p) for p in exc.problems), exc.problems


# --- runs of validated scenarios ---------------------------------------------------------------

CHOICES = {
    "steps": ["both", "predock", "docking"],
    "predock_hold": [True, False],
    "navigation.mode": ["white", "ideal", "filtered"],
    "control.variant": ["paper", "robust"],
    "camera.enabled": [True, False],
    "camera.dead_reckoning": [True, False],
}
MAX_STEPS = 3000  # per case, so that a run of a drawn campaign takes a second or two


@st.composite
def runnable_documents(draw):
    """A valid document anywhere in the validated space of each field, with the mission's
    length drawn from one step of dt to MAX_STEPS of them (the step count is what makes a run
    long, not what makes it fail)."""
    doc = draw(valid_documents())
    base = doc["base"]
    for path, options in CHOICES.items():
        if draw(st.booleans()):
            *parents, leaf = path.split(".")
            node = base
            for k in parents:
                node = node.setdefault(k, {})
            node[leaf] = draw(st.sampled_from(options))
    dt = draw(value_for("dt"))
    base["dt"] = dt
    base["time_limit_s"] = draw(st.floats(dt, max(dt, 0.1), allow_nan=False)) * draw(
        st.sampled_from([1, 10, MAX_STEPS])
    )
    for section in ("sweep",):
        for path in list(doc.get(section, {})):
            if path in ("dt", "time_limit_s"):
                del doc[section][path]
    mc = doc.get("monte_carlo", {})
    for path in list(mc.get("params", {})):
        if path in ("dt", "time_limit_s"):
            del mc["params"][path]
    return doc


# derandomized: the suite draws the same campaigns each run (a failure shows its document;
# not shrunk, as each example is a run); deeper searches pass --hypothesis-seed
@settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],
)
@pytest.mark.slow
@given(runnable_documents())
def test_every_validated_campaign_runs_to_a_summary_and_a_judged_exit(tmp_path_factory, doc):
    from commands import dockctl

    tmp = tmp_path_factory.mktemp("drawn")
    f = tmp / "gen.yaml"
    f.write_text(yaml.safe_dump(doc, sort_keys=False))
    try:
        c = campaign.load(f).campaign
    except ScenarioError:  # a check beyond the fields' ranges (a latency of too many steps)
        assume(False)
    assume(campaign.case_count(c) <= 12)  # a few cases: the space is what is drawn, not size
    r = dockctl("run", f, "-o", tmp / "run", "-j", "1", "--logs", "all")
    assert r.returncode in (0, 1), (r.returncode, r.stderr, doc)
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr, (r.stderr, doc)
    summary = json.loads((tmp / "run" / "summary.json").read_text())
    assert summary["campaign"]["complete"] is True
    assert len(cases(tmp / "run")) == campaign.case_count(c)
    assert (tmp / "run" / "report.html").exists()

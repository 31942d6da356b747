"""Loading a campaign file: YAML with positions, pydantic validation, and the checks that
pydantic cannot make (dotted paths, sweep values and draws against the fields they set, the
case count). Every problem is one located line, all of them at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from dockctl.campaign import faults, vehicle, yamlsrc
from dockctl.campaign.cases import Cases, case_count
from dockctl.campaign.draws import draws_problem
from dockctl.campaign.located import validation_problems
from dockctl.campaign.models import Campaign, Choice, Normal
from dockctl.campaign.paths import SCENARIO_LEAVES, Leaf, set_path
from dockctl.campaign.scenario import Scenario
from dockctl.errors import ScenarioError


@dataclass(frozen=True)
class Loaded:
    campaign: Campaign
    source: yamlsrc.Source
    text: str


def load(file: str | Path, overrides: Sequence[str] = ()) -> Loaded:
    """Load and fully validate a campaign file, with PATH=VALUE overrides (--set) applied;
    raises ScenarioError with every problem, located in the file or at its --set."""
    src = yamlsrc.load(file)
    return from_source(src, src.text, apply_overrides(src, overrides))


_WHOLE_KEY = {("sweep",): 1, ("monte_carlo", "params"): 2}  # the dotted scenario path is one key


def apply_overrides(src: yamlsrc.Source, overrides: Sequence[str]) -> list[str]:
    """Set each PATH=VALUE in src.data, VALUE read as YAML (0.3, true, [1, 2], {dist: ...});
    a mapping set on a scenario section sets the fields it names and keeps the others.
    PATH is a campaign field (seed, expect.min_success_rate, sweep.current.speed,
    monte_carlo.params.start.y) or a scenario field under base (current.speed). The problems
    of the arguments themselves, located at their --set."""
    if not isinstance(src.data, dict):
        return []  # the file's own problem is reported by from_source
    problems = []
    for arg in overrides:
        label = f"--set {arg}"
        path_text, eq, value_text = arg.partition("=")
        if not eq or not path_text:
            problems.append(f"{label}: expected PATH=VALUE, e.g. current.speed=0.3")
            continue
        path, problem = _override_path(path_text.strip())
        if problem:
            problems.append(f"{label}: {problem}")
            continue
        try:
            value = yamlsrc.parse(value_text, label).data if value_text.strip() else None
        except ScenarioError as exc:
            problems += exc.problems
            continue
        problems += _set(src, path, value, label)
    return problems


def _override_path(text: str) -> tuple[tuple[str, ...], str | None]:
    parts = tuple(text.split("."))
    if parts[0] not in Campaign.model_fields:
        leaves = list(SCENARIO_LEAVES)
        if not any(p == text or p.startswith(text + ".") for p in leaves):
            return (), f"unknown scenario field{yamlsrc.suggest(text, leaves)}"
        return ("base", *parts), None
    for section, n in _WHOLE_KEY.items():
        if parts[:n] == section and len(parts) > n:
            key = ".".join(parts[n:])
            if key not in SCENARIO_LEAVES:
                return (), f"unknown scenario field{yamlsrc.suggest(key, list(SCENARIO_LEAVES))}"
            return (*section, key), None
    return parts, None


def _set(src: yamlsrc.Source, path: tuple[str, ...], value: Any, label: str) -> list[str]:
    node = src.data
    for k, key in enumerate(path[:-1]):
        if key not in node:
            node[key] = {}
            src.overrides.setdefault(path[: k + 1], label)  # created here: problems in it too
        node = node[key]
        if not isinstance(node, dict):
            where = yamlsrc.format_path(path[: k + 1])
            return [f"{label}: {where} is not a mapping in {src.file}"]
    old = node.get(path[-1])
    if path[0] == "base" and isinstance(value, dict) and isinstance(old, dict):
        value = _merged(old, value)  # a scenario section: the fields it names, the rest kept
    node[path[-1]] = value
    src.overrides[path] = label
    return []


def _merged(old: dict, new: dict) -> dict:
    out = dict(old)
    for k, v in new.items():
        out[k] = _merged(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def from_source(src: yamlsrc.Source, text: str, problems: Sequence[str] = ()) -> Loaded:
    """Validate parsed data; problems found before (in --set arguments) are reported with
    the file's, all at once."""
    if not isinstance(src.data, dict):
        raise ScenarioError([f"{src.file}:1:1: a campaign file must be a mapping of keys"])
    problems = [*problems, *_unknown_paths(src)]
    _resolve_vehicle_files(src)
    try:
        campaign = Campaign.model_validate(src.data)
    except ValidationError as exc:
        raise ScenarioError(
            _in_file_order(validation_problems(exc, src, root=Campaign) + problems, src)
        ) from None
    problems += _check_values(campaign, src) + _vehicle_problems(src)
    problems += [] if problems else _fault_problems(campaign, src) + _held_problems(campaign, src)
    problems += _sobol_problems(campaign, src)
    problems += _until_problems(campaign, src)
    if problems:
        raise ScenarioError(_in_file_order(problems, src))
    check_draws(campaign, src)
    n = case_count(campaign)
    if campaign.case_seeds is not None and len(campaign.case_seeds) != n:
        msg = f"{len(campaign.case_seeds)} seeds for {n} cases"
        raise ScenarioError([src.locate(("case_seeds",), msg)])
    if n > campaign.max_cases:
        where = ("sweep",) if campaign.sweep else ("monte_carlo",)
        msg = f"{n:,} cases is more than max_cases ({campaign.max_cases:,})"
        raise ScenarioError([src.locate(where, msg)])
    if problems := _detail_problems(campaign, src):
        raise ScenarioError(problems)
    return Loaded(campaign, src, text)


def _detail_problems(campaign: Campaign, src: yamlsrc.Source) -> list[str]:
    """report.detail_cases that name no case (the report would leave each out, silently)."""
    if not campaign.report.detail_cases:
        return []
    cases = Cases(campaign)
    return [
        src.locate(("report", "detail_cases", k), f"{w}: no such case ({cases.id_range()})")
        for k, w in enumerate(campaign.report.detail_cases)
        if cases.names_none(w)
    ]


_VEHICLE = "vehicle.file"


def _vehicle_refs(src: yamlsrc.Source) -> list[tuple[tuple, Any]]:
    """(path in the document, value) of every vehicle.file the campaign names: the base's,
    the sweep's values and a choice's."""
    data = src.data
    base = data.get("base")
    vehicle = base.get("vehicle") if isinstance(base, dict) else None
    out = []
    if isinstance(vehicle, dict) and "file" in vehicle:
        out.append((("base", "vehicle", "file"), vehicle["file"]))
    sweep = data.get("sweep")
    if isinstance(sweep, dict) and isinstance(sweep.get(_VEHICLE), list):
        out += [(("sweep", _VEHICLE, i), v) for i, v in enumerate(sweep[_VEHICLE])]
    mc = data.get("monte_carlo")
    params = mc.get("params") if isinstance(mc, dict) else None
    d = params.get(_VEHICLE) if isinstance(params, dict) else None
    if isinstance(d, dict) and isinstance(d.get("values"), list):
        at_ = ("monte_carlo", "params", _VEHICLE, "values")
        out += [((*at_, i), v) for i, v in enumerate(d["values"])]
    return out


def _resolve_vehicle_files(src: yamlsrc.Source) -> None:
    """Vehicle file paths made absolute: against the campaign file's folder, or the working
    folder for a --set (every case, worker and the run's campaign.yaml then reads the same)."""
    for path, ref in _vehicle_refs(src):
        if not isinstance(ref, str) or not ref:
            continue  # pydantic says why
        overridden = any(path[:k] in src.overrides for k in range(1, len(path) + 1))
        folder = Path.cwd() if overridden else Path(src.file).resolve().parent
        node = src.data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = vehicle.resolve(ref, folder)


def _vehicle_problems(src: yamlsrc.Source) -> list[str]:
    """Each vehicle file the campaign names is one: its own problems located in it, a file
    that is not there at the field that names it."""
    problems: list[str] = []
    for path, ref in _vehicle_refs(src):
        try:
            vehicle.vehicle_model(ref)
        except vehicle.NoVehicleError as exc:
            problems.append(src.locate(path, exc.reason))
        except ScenarioError as exc:
            problems += [p for p in exc.problems if p not in problems]
    return problems


def _fault_problems(c: Campaign, src: yamlsrc.Source) -> list[str]:
    """A thruster fault names a thruster of the layout the base scenario flies: the vehicle
    file's, where propulsion.thrusters gives none (the scenario cannot see that file)."""
    base = c.base
    if faults.window(base.faults, "thruster") is None or base.propulsion.thrusters:
        return []
    n = len(vehicle.vehicle_model(base.vehicle.file).thrusters)
    if base.faults.thruster.thruster <= n:
        return []
    where = ("base", "faults", "thruster", "thruster")
    return [src.locate(where, f"no thruster {base.faults.thruster.thruster} in a layout of {n}")]


def _held_problems(c: Campaign, src: yamlsrc.Source) -> list[str]:
    """R17's gains hold an axis only where the base's vehicle file bounds it (bounds.tau_v,
    bounds.tau_q): a gain without one would hold nothing, silently."""
    base, out = c.base, []
    bounds = vehicle.vehicle_model(base.vehicle.file).bounds
    for field, bound in (("k_sway", "tau_v"), ("k_pitch", "tau_q"), ("k_pitch_rate", "tau_q")):
        if getattr(base.control, field) > 0 and getattr(bounds, bound) is None:
            why = f"the vehicle file gives no bounds.{bound}, so its thrusters hold nothing"
            out.append(src.locate(("base", "control", field), why))
    return out


def check_draws(c: Campaign, src: yamlsrc.Source) -> None:
    """Every Monte-Carlo draw of c is a finite number: a distribution beyond floating point
    is a located ScenarioError, found before any case runs (and without drawing them)."""
    if c.monte_carlo is None:
        return
    if (exc := draws_problem(c.monte_carlo)) is not None:
        where = ("monte_carlo", "params", exc.path)
        raise ScenarioError([src.locate(where, exc.message)])


def _in_file_order(problems: list[str], src: yamlsrc.Source) -> list[str]:
    def key(line: str) -> tuple[int, int]:
        parts = line[len(src.file) + 1 :].split(":")
        try:
            return int(parts[0]), int(parts[1])
        except (ValueError, IndexError):
            return (0, 0)

    return sorted(problems, key=key)


def _unknown_paths(src: yamlsrc.Source) -> list[str]:
    """Sweep and Monte-Carlo keys that name no scenario field, with the closest one."""
    leaves = list(SCENARIO_LEAVES)
    sections = [("sweep",), ("monte_carlo", "params")]
    out = []
    for section in sections:
        node: Any = src.data
        for key in section:
            node = node.get(key) if isinstance(node, dict) else None
        for path in node if isinstance(node, dict) else ():
            if path not in SCENARIO_LEAVES:
                msg = f"unknown scenario field{yamlsrc.suggest(str(path), leaves)}"
                out.append(src.locate((*section, path), msg, prefer_key=True))
    return out


def _sobol_problems(c: Campaign, src: yamlsrc.Source) -> list[str]:
    """Saltelli's design and the Sobol indices: what they need of the campaign."""
    mc, problems = c.monte_carlo, []
    if mc is not None and mc.sampler == "saltelli":
        n = mc.cases
        if n & (n - 1):
            lower = 1 << (n.bit_length() - 1)
            msg = f"{n}: Saltelli's design takes a power of 2 base samples (such as {lower})"
            problems.append(src.locate(("monte_carlo", "cases"), msg))
        if not mc.params:
            problems.append(src.locate(("monte_carlo", "sampler"), "saltelli: no params to draw"))
    if c.analysis.sobol:
        at_ = ("analysis", "sobol")
        if mc is None or mc.sampler != "saltelli":
            problems.append(src.locate(at_, "Sobol indices need monte_carlo.sampler: saltelli"))
        if c.sweep:
            msg = "Sobol indices are of a campaign without a sweep: draw the swept parameter"
            problems.append(src.locate(at_, msg))
    return problems


def _until_problems(c: Campaign, src: yamlsrc.Source) -> list[str]:
    """A campaign that stops when its answer is known draws its cases independently, one
    after another, and has one question to answer: not a design (whose prefix is not a
    sample) nor a grid (whose first points would answer for the rest)."""
    mc = c.monte_carlo
    if mc is None or mc.until is None:
        return []
    at_, problems = ("monte_carlo", "until"), []
    if mc.sampler != "random":
        msg = f"needs sampler: random (the first cases of a {mc.sampler} design are not a sample)"
        problems.append(src.locate(at_, msg, prefer_key=True))
    if c.sweep:
        msg = "a campaign with a sweep cannot stop early: draw the swept field instead"
        problems.append(src.locate(at_, msg, prefer_key=True))
    if c.case_seeds is not None:
        msg = "not with case_seeds (a list of given cases)"
        problems.append(src.locate(at_, msg, prefer_key=True))
    return problems


def _check_values(c: Campaign, src: yamlsrc.Source) -> list[str]:
    """Sweep values and Monte-Carlo distributions are valid for the fields they set."""
    problems: list[str] = []
    base = c.base.model_dump()
    for path, values in c.sweep.items():
        if path in SCENARIO_LEAVES:
            for i, v in enumerate(values):
                problems += _value_problems(base, path, v, src, ("sweep", path, i))
    for path, d in (c.monte_carlo.params if c.monte_carlo else {}).items():
        section = ("monte_carlo", "params")
        leaf = SCENARIO_LEAVES.get(path)
        if leaf is None:
            continue
        if isinstance(d, Choice):
            for i, v in enumerate(d.values):
                problems += _value_problems(base, path, v, src, (*section, path, "values", i))
        elif not leaf.numeric:
            problems.append(
                src.locate((*section, path), f"{d.dist} needs a numeric field; use choice")
            )
        else:
            problems += _support_problems(leaf, d, src, (*section, path))
            problems += _ends_problems(base, path, d, src, (*section, path))
        if path in c.sweep:
            msg = "swept and drawn: a field takes its values from sweep or from monte_carlo"
            problems.append(src.locate((*section, path), msg, prefer_key=True))
    return problems


def _value_problems(base: dict, path: str, value: Any, src, at_: tuple) -> list[str]:
    try:
        Scenario.model_validate(set_path(base, path, value))
    except ValidationError as exc:
        return [src.locate(at_, e["msg"]) for e in exc.errors(include_url=False)]
    return []


def _ends_problems(base: dict, path: str, d, src, at_: tuple) -> list[str]:
    """A bounded distribution's ends must pass the scenario's rules too (a site's depth that
    puts the DP plane above the surface), or its cases would be errors, not missions; the
    rules are monotone in the fields they read, so the ends stand for the range between."""
    if isinstance(d, Normal):
        return []
    for end, v in (("low", d.low), ("high", d.high)):
        try:
            Scenario.model_validate(set_path(base, path, v))
        except ValidationError as exc:  # a rule's (a field's own range is checked above)
            rules = [e for e in exc.errors() if e["type"] == "value_error"]
            if rules:
                why = rules[0]["msg"].removeprefix("Value error, ")
                return [src.locate(at_, f"its {end} end, {v:g}, fails a check: {why}")]
    return []


def _support_problems(leaf: Leaf, d, src, at_: tuple) -> list[str]:
    """A bounded distribution must stay inside the field's bounds."""
    lo, hi, lo_open, hi_open = leaf.bounds
    if isinstance(d, Normal):
        return []  # draws are clipped to the field's bounds; params report the applied value
    a, b = d.low, d.high
    if lo is not None and (a < lo or (lo_open and a == lo)):
        sign = ">" if lo_open else ">="
        return [src.locate(at_, f"low {a} is outside the field's range ({sign} {lo})")]
    if hi is not None and (b > hi or (hi_open and b == hi)):
        sign = "<" if hi_open else "<="
        return [src.locate(at_, f"high {b} is outside the field's range ({sign} {hi})")]
    return []

"""Expanding a campaign into cases.

Case i of a campaign with G grid points and D draws per point is grid point i // D with draw
i % D (every grid point gets the same draws: common random numbers make grid points
comparable). Its noise seed is spawned from the campaign seed by case index (or by draw, with
common_random_numbers).
"""

from __future__ import annotations

import functools
import itertools
import math
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dockctl.campaign.draws import Draws, draws, taken
from dockctl.campaign.models import Campaign, Normal, TruncNormal, Uniform
from dockctl.campaign.overlay import Overlay, Tree, column, rules_read, tree
from dockctl.campaign.paths import get_path, set_path
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.seeds import spawned_seeds


def case_count(c: Campaign) -> int:
    grid = math.prod(len(v) for v in c.sweep.values())
    return grid * (c.monte_carlo.draws if c.monte_carlo else 1)


def field_range(c: Campaign, path: str) -> tuple[float, float]:
    """The least and the greatest value a numeric scenario field can take in c's cases: the
    base's, the sweep's, and the distribution's bounds (a normal's mean and 6 std)."""
    vals = [get_path(c.base, path), *c.sweep.get(path, [])]
    d = c.monte_carlo.params.get(path) if c.monte_carlo else None
    if isinstance(d, Uniform | TruncNormal):
        vals += [d.low, d.high]
    elif isinstance(d, Normal):
        vals += [d.mean - 6 * d.std, d.mean + 6 * d.std]
    elif d is not None:
        vals += list(d.values)
    return min(vals), max(vals)


def values_flown(c: Campaign, path: str) -> list:
    """Every value a scenario field takes in c's cases, where it is the base's, swept or a
    choice of the draws (a numeric draw's values are not listed: see field_range)."""
    vals = [get_path(c.base, path), *c.sweep.get(path, [])]
    d = c.monte_carlo.params.get(path) if c.monte_carlo else None
    return vals + list(getattr(d, "values", None) or [])


def case_seed(campaign_seed: int, index: int) -> int:
    """The case's seed: SeedSequence(campaign_seed).spawn(...)[index], as a 64-bit integer."""
    ss = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(ss.generate_state(1, np.uint64)[0])


def _copyable(values: dict[str, Any]) -> bool:
    """Whether values can be set by copying the sections along their paths: plain values, and
    every model rule along them an after-validator (one that checks a whole model)."""
    plain = all(isinstance(v, bool | int | float | str) or v is None for v in values.values())
    return plain and _after_only_along(tuple(values))


@functools.lru_cache(maxsize=256)
def _after_only_along(paths: tuple[str, ...]) -> bool:
    return all(_AFTER_ONLY.get(p.rpartition(".")[0], False) for p in paths)


def _copied(model: Any, tree: Tree, values: tuple[Any, ...]) -> Any:
    """model with the fields of tree set to values (by their position), each section on the
    paths copied once with all of its."""
    leaves, sections = tree
    changes = {k: values[i] for k, i in leaves}
    for k, sub in sections:
        changes[k] = _copied(getattr(model, k), sub, values)
    if model.__pydantic_extra__ is not None or model.__pydantic_private__ is not None:
        return model.model_copy(update=changes)
    # model_copy(update=changes) without its copies of what a frozen model with neither extra
    # fields nor private attributes never changes
    m = type(model).__new__(type(model))
    object.__setattr__(m, "__dict__", {**model.__dict__, **changes})
    object.__setattr__(m, "__pydantic_extra__", None)
    object.__setattr__(m, "__pydantic_fields_set__", model.__pydantic_fields_set__ | changes.keys())
    object.__setattr__(m, "__pydantic_private__", None)
    return m


def _models_along(s: Scenario, values: dict[str, Any]) -> list[Any]:
    """The scenario and every section on the paths of values, each once, innermost first."""
    out = []
    for section in _sections_along(tuple(values)):
        node = s
        for key in section:
            node = getattr(node, key)
        out.append(node)
    return out


@functools.lru_cache(maxsize=256)
def _sections_along(paths: tuple[str, ...]) -> tuple[tuple[str, ...], ...]:
    """The section paths along paths, each once, innermost first, the scenario's () last (its
    rules read the sections)."""
    out: dict[tuple[str, ...], None] = {}
    for path in paths:
        keys = tuple(path.split(".")[:-1])
        out.update((keys[:n], None) for n in range(len(keys), 0, -1))
    return (*out, ())


def _after_only(model: type, prefix: str = "") -> dict[str, bool]:
    """Per section path (the scenario's is ""), whether every rule of it and of the sections
    above it is an after-validator."""
    rules = model.__pydantic_decorators__.model_validators.values()
    ok = all(r.info.mode == "after" for r in rules)
    out = {prefix.rstrip("."): ok}
    for name, f in model.model_fields.items():
        ann = f.annotation
        if isinstance(ann, type) and hasattr(ann, "__pydantic_decorators__"):
            inner = _after_only(ann, f"{prefix}{name}.")
            out.update({k: ok and v for k, v in inner.items()})
    return out


_AFTER_ONLY = _after_only(Scenario)


def case_index(case_id: str) -> int:
    """The index a case id starts with (c0042_speed0.2 is 42); -1 if it is not a case id."""
    m = re.fullmatch(r"c(\d{1,18})(_.*)?", case_id)  # no index has more digits
    return int(m.group(1)) if m else -1


def _id_part(path: str, value: Any) -> str:
    leaf = path.rsplit(".", 1)[-1]
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return re.sub(r"[^A-Za-z0-9._+-]", "", f"{leaf}{text}")


@dataclass(frozen=True)
class Case:
    index: int
    id: str
    seed: int
    overrides: dict[str, Any]  # swept and drawn values, by dotted path


@dataclass(frozen=True)
class Columns:
    """A batch of cases as one scenario: base, the campaign's with the values its cases
    share, and view, base with each path they set differently read as the array of their
    values; params, the values each case uses (Cases.params), by path in the cases' order."""

    base: Scenario
    view: Overlay
    varying: tuple[str, ...]  # the paths view reads as arrays
    params: dict[str, list[Any]]
    n: int  # cases

    def __len__(self) -> int:
        return self.n


class Cases:
    """The expanded cases of a campaign, built on demand so that memory stays bounded: the
    draws are made where a case's values are first asked for (a worker), never for its id or
    seed alone (the process that runs the campaign)."""

    def __init__(self, campaign: Campaign):
        self.campaign = campaign
        self.grid = list(itertools.product(*campaign.sweep.values()))
        self.per_point = campaign.monte_carlo.draws if campaign.monte_carlo else 1
        self.width = max(4, len(str(len(self) - 1)))
        self._base = campaign.base.model_dump()
        self._coerced: dict[tuple[str, Any], Any] = {}

    @functools.cached_property
    def draws(self) -> dict[str, Draws]:
        mc = self.campaign.monte_carlo
        return draws(mc, self.campaign.seed) if mc else {}

    def __len__(self) -> int:
        return len(self.grid) * self.per_point

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "draws"}  # drawn where needed

    def id(self, i: int) -> str:
        """Case i's id: its index and swept values."""
        swept = zip(self.campaign.sweep, self.grid[i // self.per_point], strict=True)
        return "_".join([f"c{i:0{self.width}d}", *(_id_part(p, v) for p, v in swept)])

    def names_none(self, w: str) -> bool:
        """Whether w (an id, or its cNNNN prefix) names no case of the campaign."""
        i = case_index(w)
        return not 0 <= i < len(self) or ("_" in w and self.id(i) != w)

    def id_range(self) -> str:
        """The ids there are, for a message about one that is not."""
        last = self.id(len(self) - 1).split("_")[0]
        return f"ids c{0:0{self.width}d} to {last}, see dockctl cases"

    def seed(self, i: int) -> int:
        """Case i's noise seed."""
        return int(self.seeds([i])[0])

    def seeds(self, indices: Sequence[int]) -> np.ndarray:
        """The noise seeds of the cases at indices, (N,) uint64: each the campaign's given
        seed, or case_seed of its index (of its draw, with common random numbers)."""
        i = np.asarray(indices, dtype=np.int64)
        if self.campaign.case_seeds is not None:
            return np.array([self.campaign.case_seeds[k] for k in i], dtype=np.uint64)
        by = i % self.per_point if self.campaign.common_random_numbers else i
        return spawned_seeds(self.campaign.seed, by)

    def __getitem__(self, i: int) -> Case:
        if not 0 <= i < len(self):
            raise IndexError(i)
        return self.batch([i])[0]

    def batch(self, indices: Sequence[int]) -> list[Case]:
        """The cases at indices, their seeds and drawn values taken at once (a drawn number
        as Python's float or int)."""
        at = np.asarray(indices, dtype=np.int64)
        if len(at) and (at.min() < 0 or at.max() >= len(self)):
            raise IndexError(indices)
        j = (at % self.per_point).tolist()
        columns = [(p, taken(v, j)) for p, v in self.draws.items()]
        seeds = self.seeds(at).tolist()
        return [
            Case(i, self.id(i), seeds[n], {**self._swept(i), **{p: c[n] for p, c in columns}})
            for n, i in enumerate(at.tolist())
        ]

    def _swept(self, i: int) -> dict[str, Any]:
        return dict(zip(self.campaign.sweep, self.grid[i // self.per_point], strict=True))

    def __iter__(self) -> Iterator[Case]:
        return (self[i] for i in range(len(self)))

    @functools.cached_property
    def _base_scenario(self) -> Scenario:
        return Scenario.model_validate(self._base)

    def scenario(self, case: Case) -> Scenario:
        """The case's scenario: the base with the case's values set. Each value was checked
        with the campaign against its field (a swept or chosen value validated, a drawn one
        clipped to the field's range), so the sections along its path are copied with it,
        and the rules of every model copied (their model validators: what validating the
        whole adds beyond each value) run again; a value that is no plain number or text,
        or a model with a rule of another kind, has the whole scenario validated."""
        try:
            values = {p: self._validated(p, v) for p, v in case.overrides.items()}
        except TypeError:  # unhashable: a list or a mapping
            values = None
        if values is None or not _copyable(values):
            doc = self._base
            for path, value in case.overrides.items():
                doc = set_path(doc, path, value)
            return Scenario.model_validate(doc)
        s = _copied(self._base_scenario, tree(tuple(values)), tuple(values.values()))
        for model in _models_along(s, values):
            for rule in type(model).__pydantic_decorators__.model_validators.values():
                rule.func(model)
        return s

    def _validated(self, path: str, value: Any) -> Any:
        """value as its field holds it once validated (an integer given for a number is a
        float), for the values of a sweep or a choice; a drawn number is one already."""
        if isinstance(value, float):
            return value
        key = (path, value)
        if key not in self._coerced:
            s = Scenario.model_validate(set_path(self._base, path, value))
            self._coerced[key] = get_path(s, path)
        return self._coerced[key]

    def columns(self, specs: Sequence[Case]) -> Columns | None:
        """The cases as columns (Columns), where the values they set differently are all
        floats that no model rule reads; None otherwise (each case is its own scenario)."""
        if not specs:
            return None
        shared, varying = {}, {}
        for p, v in specs[0].overrides.items():
            try:
                values = [self._validated(p, c.overrides[p]) for c in specs]
            except TypeError:  # unhashable: a list or a mapping
                return None
            if all(x == values[0] and type(x) is type(values[0]) for x in values):
                shared[p] = v
            elif (col := column(values)) is not None:
                varying[p] = col
            else:
                return None
        base = self.scenario(Case(-1, "", 0, shared))
        paths = tuple(varying)
        if rules_read(base, paths):
            return None
        params = {p: [get_path(base, p)] * len(specs) for p in shared}  # as validated
        params.update((p, col.tolist()) for p, col in varying.items())
        view = Overlay(base, tree(paths), tuple(varying.values()))
        return Columns(base, view, paths, params, len(specs))

    def params(self, case: Case, scenario: Scenario) -> dict[str, Any]:
        """The values the case uses for its swept and drawn paths, as validated and applied."""
        return {p: get_path(scenario, p) for p in case.overrides}

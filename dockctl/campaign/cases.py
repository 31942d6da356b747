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
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, get_args

import numpy as np

from dockctl.campaign.models import Campaign, MonteCarlo, Normal, TruncNormal, Uniform
from dockctl.campaign.paths import SCENARIO_LEAVES, get_path, set_path
from dockctl.campaign.scenario import Scenario
from dockctl.campaign.seeds import spawned_seeds

_SAMPLER_KEY = (1 << 32,)  # spawn key of the sampler's stream, apart from the cases' (i,)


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


def case_seed(campaign_seed: int, index: int) -> int:
    """The case's seed: SeedSequence(campaign_seed).spawn(...)[index], as a 64-bit integer."""
    ss = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(ss.generate_state(1, np.uint64)[0])


class DrawError(ValueError):
    """A distribution whose draws are not numbers (mean 1e300 with std 1e-300, ...)."""

    def __init__(self, path: str, message: str):
        self.path, self.message = path, message
        super().__init__(f"{path}: {message}")


class Picked:
    """A parameter's draws from a set: the values and, per case, which one (as an array)."""

    def __init__(self, values: list[Any], which: np.ndarray):
        self.values, self.which = values, which

    def __len__(self) -> int:
        return len(self.which)

    def __getitem__(self, j: int) -> Any:
        return self.values[self.which[j]]


Draws = np.ndarray | Picked  # one parameter's draws: numbers (float64 or int64), or picks


def draws(mc: MonteCarlo, seed: int) -> dict[str, Draws]:
    """Every Monte-Carlo draw, per path: mc.draws values each, as arrays (a million cases
    of ten parameters are 80 MB, not the 350 MB of Python floats)."""
    if not mc.params:
        return {}
    from scipy import stats  # imported here: a third of a second, only Monte-Carlo needs it
    from scipy.stats import qmc

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=_SAMPLER_KEY))
    d = len(mc.params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for non-powers of two
        if mc.sampler == "saltelli":
            u = saltelli_design(mc, rng)
        elif mc.sampler == "sobol":
            u = qmc.Sobol(d, scramble=True, rng=rng).random(mc.cases)
        elif mc.sampler == "lhs":
            u = qmc.LatinHypercube(d, rng=rng).random(mc.cases)
        else:
            u = rng.random((mc.cases, d))
    with warnings.catch_warnings(), np.errstate(all="ignore"):  # overflow: checked by value
        warnings.simplefilter("ignore")
        return {
            path: _values(path, dist, u[:, j], stats)
            for j, (path, dist) in enumerate(mc.params.items())
        }


def saltelli_design(mc: MonteCarlo, rng: np.random.Generator) -> np.ndarray:
    """Saltelli's design in the unit cube (SALib, scrambled Sobol): mc.draws rows, one
    column a parameter, each then mapped through its distribution's inverse CDF."""
    from SALib.sample import sobol as design  # imported here: a second (it loads pandas)

    cube = {
        "num_vars": len(mc.params),
        "names": list(mc.params),
        "bounds": [[0.0, 1.0]] * len(mc.params),
    }
    return design.sample(cube, mc.cases, calc_second_order=mc.second_order, seed=rng)


EXTREMES = np.array([0.0, 1e-6, 0.5, 1 - 1e-6, 1.0])  # clipped to 1e-12 and 1 - 1e-12


def draws_problem(mc: MonteCarlo) -> DrawError | None:
    """Whether a distribution's draws can fail to be finite numbers, without drawing them:
    each draw is its inverse CDF at a uniform number clipped into [1e-12, 1 - 1e-12], which
    never falls as the number grows, so that the extremes bound every draw."""
    from scipy import stats

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for path, dist in mc.params.items():
            try:
                _values(path, dist, EXTREMES, stats)
            except DrawError as exc:
                return exc
    return None


def _values(path: str, dist: Any, u: np.ndarray, stats: Any) -> Draws:
    """One parameter's draws from its uniform numbers u, clipped to the field's bounds."""
    uj = np.clip(u, 1e-12, 1 - 1e-12)
    if isinstance(dist, Uniform):
        vals = dist.low + uj * (dist.high - dist.low)
    elif isinstance(dist, Normal):
        vals = stats.norm.ppf(uj, loc=dist.mean, scale=dist.std)
    elif isinstance(dist, TruncNormal):
        a, b = (dist.low - dist.mean) / dist.std, (dist.high - dist.mean) / dist.std
        vals = stats.truncnorm.ppf(uj, a, b, loc=dist.mean, scale=dist.std)
        vals = np.clip(vals, dist.low, dist.high)
    else:
        w = np.ones(len(dist.values)) if dist.weights is None else np.array(dist.weights)
        edges = np.cumsum(w / w.sum())
        idx = np.minimum(np.searchsorted(edges, uj, side="right"), len(dist.values) - 1)
        return Picked(list(dist.values), idx)
    bad = ~np.isfinite(vals)
    if bad.any():
        raise DrawError(
            path,
            f"draws are not finite numbers (the first: {vals[bad][0]}); the distribution "
            "is beyond floating point",
        )
    leaf = SCENARIO_LEAVES[path]
    vals = _clip_to(vals, leaf.bounds)
    if int in get_args(leaf.annotation) or leaf.annotation is int:
        return np.round(vals).astype(np.int64)
    return np.asarray(vals, dtype=np.float64)


def _copyable(values: dict[str, Any]) -> bool:
    """Whether values can be set by copying the sections along their paths: plain values, and
    every model rule along them an after-validator (one that checks a whole model)."""
    plain = all(isinstance(v, bool | int | float | str) or v is None for v in values.values())
    return plain and _after_only_along(tuple(values))


@functools.lru_cache(maxsize=256)
def _after_only_along(paths: tuple[str, ...]) -> bool:
    return all(_AFTER_ONLY.get(p.rpartition(".")[0], False) for p in paths)


Tree = tuple[tuple[tuple[str, int], ...], tuple[tuple[str, "Tree"], ...]]


@functools.lru_cache(maxsize=256)
def _tree(paths: tuple[str, ...]) -> Tree:
    """The dotted paths as a tree of a section: its own fields (name, the path's position)
    and its sections on the paths (name, their tree)."""
    root: tuple[dict, dict] = ({}, {})
    for i, path in enumerate(paths):
        *parents, leaf = path.split(".")
        node = root
        for key in parents:
            node = node[1].setdefault(key, ({}, {}))
        node[0][leaf] = i
    return _frozen(root)


def _frozen(node: tuple[dict, dict]) -> Tree:
    leaves, sections = node
    return tuple(leaves.items()), tuple((k, _frozen(s)) for k, s in sections.items())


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


def _scalar(v: Any) -> Any:
    """A drawn number as Python's (float or int), any other value as it is."""
    return v.item() if isinstance(v, np.generic) else v


def _clip_to(vals: np.ndarray, bounds: tuple) -> np.ndarray:
    """Keep draws inside a field's bounds (open bounds: the nearest float inside)."""
    lo, hi, lo_open, hi_open = bounds
    if lo is not None:
        vals = np.maximum(vals, np.nextafter(lo, np.inf) if lo_open else lo)
    if hi is not None:
        vals = np.minimum(vals, np.nextafter(hi, -np.inf) if hi_open else hi)
    return vals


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

    def seed(self, i: int) -> int:
        """Case i's noise seed."""
        seeds = self.campaign.case_seeds
        by = i % self.per_point if self.campaign.common_random_numbers else i
        return seeds[i] if seeds is not None else case_seed(self.campaign.seed, by)

    def seeds(self, indices: Sequence[int]) -> np.ndarray:
        """The noise seeds of the cases at indices, (N,) uint64: seed(i) of each, at once."""
        i = np.asarray(indices, dtype=np.int64)
        if self.campaign.case_seeds is not None:
            return np.array([self.campaign.case_seeds[k] for k in i], dtype=np.uint64)
        by = i % self.per_point if self.campaign.common_random_numbers else i
        return spawned_seeds(self.campaign.seed, by)

    def __getitem__(self, i: int) -> Case:
        if not 0 <= i < len(self):
            raise IndexError(i)
        return self._case(i, self.seed(i))

    def batch(self, indices: Sequence[int]) -> list[Case]:
        """The cases at indices (their seeds made at once)."""
        if any(not 0 <= i < len(self) for i in indices):
            raise IndexError(indices)
        return [self._case(i, int(s)) for i, s in zip(indices, self.seeds(indices), strict=True)]

    def _case(self, i: int, seed: int) -> Case:
        g, j = divmod(i, self.per_point)
        swept = dict(zip(self.campaign.sweep, self.grid[g], strict=True))
        drawn = {p: _scalar(v[j]) for p, v in self.draws.items()}
        return Case(i, self.id(i), seed, {**swept, **drawn})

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
        s = _copied(self._base_scenario, _tree(tuple(values)), tuple(values.values()))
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

    def params(self, case: Case, scenario: Scenario) -> dict[str, Any]:
        """The values the case uses for its swept and drawn paths, as validated and applied."""
        return {p: get_path(scenario, p) for p in case.overrides}

"""Campaign files: a base scenario, a grid sweep and Monte-Carlo draws; expansion into cases.

Case i of a campaign with G grid points and D draws per point is grid point i // D with draw
i % D (every grid point gets the same draws: common random numbers make grid points
comparable). Its noise seed is spawned from the campaign seed by case index.
"""

from __future__ import annotations

import difflib
import itertools
import math
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types as at
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from dockctl import yamlsrc
from dockctl.errors import ScenarioError
from dockctl.scenario import Scenario, set_path
from dockctl.sim.layout import OUTCOMES

MAX_CASES = 1_000_000
_SAMPLER_KEY = (1 << 32,)  # spawn key of the sampler's stream, apart from the cases' (i,)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class _Range(_Model):
    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> _Range:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        return self


class Uniform(_Range):
    """Uniform on [low, high]."""

    dist: Literal["uniform"]


class Normal(_Model):
    """Normal with mean and standard deviation std."""

    dist: Literal["normal"]
    mean: float
    std: float = Field(gt=0)


class TruncNormal(_Range):
    """Normal(mean, std) truncated to [low, high]."""

    dist: Literal["truncnormal"]
    mean: float
    std: float = Field(gt=0)


class Choice(_Model):
    """One of values, with optional weights (normalised)."""

    dist: Literal["choice"]
    values: list[Any] = Field(min_length=1)
    weights: list[float] | None = None

    @model_validator(mode="after")
    def _weights(self) -> Choice:
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise ValueError("weights must have one entry per value")
            if min(self.weights) < 0 or sum(self.weights) <= 0:
                raise ValueError("weights must be non-negative with a positive sum")
        return self


Distribution = Annotated[Union[Uniform, Normal, TruncNormal, Choice], Field(discriminator="dist")]  # noqa: UP007


class MonteCarlo(_Model):
    """Random draws of scenario fields, by dotted path."""

    cases: int = Field(ge=1, le=MAX_CASES, description="Draws per grid point.")
    sampler: Literal["random", "sobol", "lhs"] = Field(
        "random", description="Pseudo-random, scrambled Sobol or Latin hypercube."
    )
    params: dict[str, Distribution] = Field(
        default_factory=dict, description="Dotted scenario path -> distribution."
    )


class Expect(_Model):
    """Expectations a CI run gates on; each one that fails makes the exit code 1."""

    min_success_rate: float | None = Field(None, ge=0, le=1, description="Share of cases.")
    min_success_rate_ci95_low: float | None = Field(
        None, ge=0, le=1, description="Lower end of the success rate's 95% Wilson interval."
    )
    max_p90_time_to_dock_s: float | None = Field(None, gt=0, description="Over docked cases [s].")
    max_mean_time_to_dock_s: float | None = Field(None, gt=0, description="Over docked cases [s].")
    max_landing_offset_m: float | None = Field(None, gt=0, description="Over all docked cases.")
    max_p99_landing_offset_m: float | None = Field(
        None, gt=0, description="99th percentile over docked cases [m]."
    )
    max_saturated_fraction: dict[Literal["tau_u", "tau_w", "tau_p", "tau_r"], float] | None = Field(
        None, description="Per actuator: max over cases of the saturated fraction."
    )
    max_saturated_fraction_p95: float | None = Field(
        None,
        ge=0,
        le=1,
        description="95th percentile over cases of a case's largest saturated fraction (any "
        "actuator): 0.05 means that in 95% of the cases no actuator saturated more than 5% "
        "of the time.",
    )
    max_outcome_count: (
        dict[Literal[(*OUTCOMES[1:], "error")], Annotated[int, Field(ge=0)]] | None
    ) = Field(None, description="Per outcome: at most this many cases, e.g. {tumbled: 0}.")


class Campaign(_Model):
    """A set of cases: base scenario x sweep grid x Monte-Carlo draws."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$", description="Run name.")
    seed: int = Field(0, ge=0, lt=2**63, description="Campaign seed; case seeds spawn from it.")
    base: Scenario = Scenario()
    sweep: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(
        default_factory=dict, description="Dotted scenario path -> values (full grid)."
    )
    monte_carlo: MonteCarlo | None = None
    expect: Expect | None = None
    common_random_numbers: bool = Field(
        False,
        description="With a sweep and Monte-Carlo draws: a case's seed follows its draw, not "
        "its index, so that every grid point meets the same noise with the same draw "
        "(common random numbers, for comparing grid points case by case).",
    )
    batch_size: int | None = Field(
        None,
        ge=1,
        le=4096,
        description="Cases a worker process takes at a time (default: up to 20); numbers do "
        "not depend on it.",
    )
    max_cases: int = Field(MAX_CASES, ge=1, le=100 * MAX_CASES, description="Refuse larger.")
    case_seeds: list[Annotated[int, Field(ge=0, lt=2**64)]] | None = Field(
        None,
        description="Explicit seed of every case instead of spawning them from seed "
        "(reproduction files of single cases use it).",
    )


# --- scenario fields by dotted path ------------------------------------------------------


@dataclass(frozen=True)
class Leaf:
    annotation: Any
    bounds: tuple[float | None, float | None, bool, bool]  # low, high, low open, high open

    @property
    def numeric(self) -> bool:
        types = {a for a in get_args(self.annotation)} or {self.annotation}
        return bool(types & {int, float}) and get_origin(self.annotation) is not tuple


def _leaves(model: type[BaseModel], prefix: str = "") -> dict[str, Leaf]:
    out: dict[str, Leaf] = {}
    for name, f in model.model_fields.items():
        path = prefix + name
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out.update(_leaves(ann, path + "."))
            continue
        lo = hi = None
        lo_open = hi_open = False
        for m in f.metadata:
            if isinstance(m, at.Ge):
                lo = m.ge
            elif isinstance(m, at.Gt):
                lo, lo_open = m.gt, True
            elif isinstance(m, at.Le):
                hi = m.le
            elif isinstance(m, at.Lt):
                hi, hi_open = m.lt, True
        out[path] = Leaf(ann, (lo, hi, lo_open, hi_open))
    return out


SCENARIO_LEAVES = _leaves(Scenario)


def _suggest(word: str, options: list[str]) -> str:
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


# --- loading ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Loaded:
    campaign: Campaign
    source: yamlsrc.Source
    text: str


def _data_path(data: Any, loc: tuple) -> tuple:
    """The part of a pydantic error location that exists in the data (drops union tags)."""
    out, node = [], data
    for part in loc:
        in_dict = isinstance(node, dict) and part in node
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if in_dict or in_list:
            out.append(part)
            node = node[part]
    return tuple(out)


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The pydantic model whose fields live at loc inside a Campaign document."""
    model: Any = Campaign
    for part in loc:
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        f = model.model_fields.get(part) if isinstance(part, str) else None
        if f is None:
            continue  # a union tag or a dict key
        ann = f.annotation
        candidates = [ann, *get_args(ann)]
        model = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None
        )
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def validation_problems(exc: ValidationError, src: yamlsrc.Source, prefix: tuple = ()) -> list[str]:
    """One located line per pydantic error."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = (*prefix, *err["loc"])
        path = _data_path(src.data, loc)
        if err["type"] == "extra_forbidden":
            key = str(loc[-1])
            parent = _model_at(loc[:-1])
            options = list(parent.model_fields) if parent else []
            msg = f"unknown key {key!r}{_suggest(key, options)}"
            lines.append(src.locate(path, msg, prefer_key=True))
            continue
        msg = err["msg"]
        if err["type"] == "missing":
            path = _data_path(src.data, loc[:-1])
            msg = f"missing required key {loc[-1]!r}"
            lines.append(src.locate(path, msg) if path else f"{src.file}:1:1: {msg}")
            continue
        lines.append(src.locate(path, msg))
    return lines


def load(file: str | Path) -> Loaded:
    """Load and fully validate a campaign file; raises ScenarioError with every problem."""
    src = yamlsrc.load(file)
    text = Path(file).read_text(encoding="utf-8-sig")
    return from_source(src, text)


def from_source(src: yamlsrc.Source, text: str) -> Loaded:
    if not isinstance(src.data, dict):
        raise ScenarioError([f"{src.file}:1:1: a campaign file must be a mapping of keys"])
    problems = _unknown_paths(src)
    try:
        campaign = Campaign.model_validate(src.data)
    except ValidationError as exc:
        raise ScenarioError(_in_file_order(validation_problems(exc, src) + problems, src)) from None
    problems += _check_values(campaign, src)
    if problems:
        raise ScenarioError(_in_file_order(problems, src))
    n = case_count(campaign)
    if campaign.case_seeds is not None and len(campaign.case_seeds) != n:
        msg = f"{len(campaign.case_seeds)} seeds for {n} cases"
        raise ScenarioError([src.locate(("case_seeds",), msg)])
    if n > campaign.max_cases:
        where = ("sweep",) if campaign.sweep else ("monte_carlo",)
        msg = f"{n:,} cases is more than max_cases ({campaign.max_cases:,})"
        raise ScenarioError([src.locate(where, msg)])
    return Loaded(campaign, src, text)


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
                msg = f"unknown scenario field{_suggest(str(path), leaves)}"
                out.append(src.locate((*section, path), msg, prefer_key=True))
    return out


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


def get_path(scenario: Scenario, path: str) -> Any:
    node: Any = scenario
    for key in path.split("."):
        node = getattr(node, key)
    return list(node) if isinstance(node, tuple) else node


# --- expansion ----------------------------------------------------------------------------------


def case_count(c: Campaign) -> int:
    grid = math.prod(len(v) for v in c.sweep.values())
    return grid * (c.monte_carlo.cases if c.monte_carlo else 1)


def case_seed(campaign_seed: int, index: int) -> int:
    """The case's seed: SeedSequence(campaign_seed).spawn(...)[index], as a 64-bit integer."""
    ss = np.random.SeedSequence(campaign_seed, spawn_key=(index,))
    return int(ss.generate_state(1, np.uint64)[0])


def _draws(mc: MonteCarlo, seed: int) -> dict[str, list[Any]]:
    """Every Monte-Carlo draw, per path: mc.cases values each."""
    if not mc.params:
        return {}
    from scipy import stats  # imported here: a third of a second, only Monte-Carlo needs it
    from scipy.stats import qmc

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=_SAMPLER_KEY))
    d = len(mc.params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Sobol balance warning for non-powers of two
        if mc.sampler == "sobol":
            u = qmc.Sobol(d, scramble=True, rng=rng).random(mc.cases)
        elif mc.sampler == "lhs":
            u = qmc.LatinHypercube(d, rng=rng).random(mc.cases)
        else:
            u = rng.random((mc.cases, d))
    out = {}
    for j, (path, dist) in enumerate(mc.params.items()):
        uj = np.clip(u[:, j], 1e-12, 1 - 1e-12)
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
            out[path] = [dist.values[i] for i in idx]
            continue
        leaf = SCENARIO_LEAVES[path]
        vals = _clip_to(vals, leaf.bounds)
        if int in get_args(leaf.annotation) or leaf.annotation is int:
            vals = np.round(vals)
            out[path] = [int(v) for v in vals]
        else:
            out[path] = [float(v) for v in vals]
    return out


def _clip_to(vals: np.ndarray, bounds: tuple) -> np.ndarray:
    """Keep draws inside a field's bounds (open bounds: the nearest float inside)."""
    lo, hi, lo_open, hi_open = bounds
    if lo is not None:
        vals = np.maximum(vals, np.nextafter(lo, np.inf) if lo_open else lo)
    if hi is not None:
        vals = np.minimum(vals, np.nextafter(hi, -np.inf) if hi_open else hi)
    return vals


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
    """The expanded cases of a campaign, built on demand so that memory stays bounded."""

    def __init__(self, campaign: Campaign):
        self.campaign = campaign
        self.grid = list(itertools.product(*campaign.sweep.values()))
        self.per_point = campaign.monte_carlo.cases if campaign.monte_carlo else 1
        self.draws = _draws(campaign.monte_carlo, campaign.seed) if campaign.monte_carlo else {}
        self.width = max(4, len(str(len(self) - 1)))
        self._base = campaign.base.model_dump()

    def __len__(self) -> int:
        return len(self.grid) * self.per_point

    def __getitem__(self, i: int) -> Case:
        if not 0 <= i < len(self):
            raise IndexError(i)
        g, j = divmod(i, self.per_point)
        swept = dict(zip(self.campaign.sweep, self.grid[g], strict=True))
        overrides = {**swept, **{p: v[j] for p, v in self.draws.items()}}
        name = "_".join([f"c{i:0{self.width}d}", *(_id_part(p, v) for p, v in swept.items())])
        seeds = self.campaign.case_seeds
        by = j if self.campaign.common_random_numbers else i
        seed = seeds[i] if seeds is not None else case_seed(self.campaign.seed, by)
        return Case(i, name, seed, overrides)

    def __iter__(self) -> Iterator[Case]:
        return (self[i] for i in range(len(self)))

    def scenario(self, case: Case) -> Scenario:
        doc = self._base
        for path, value in case.overrides.items():
            doc = set_path(doc, path, value)
        return Scenario.model_validate(doc)

    def params(self, case: Case, scenario: Scenario) -> dict[str, Any]:
        """The values the case uses for its swept and drawn paths, as validated and applied."""
        return {p: get_path(scenario, p) for p in case.overrides}

"""Scenario fields by dotted path (`current.speed`): setting them (sweeps, draws, --set), their
types and ranges (SCENARIO_LEAVES), reading them back."""

from __future__ import annotations

import functools
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel

from dockctl.campaign.scenario import Scenario


def set_path(doc: dict, path: str, value: object) -> dict:
    """A copy of a nested dict with the dotted path set (copying only the branch on the path)."""
    *parents, leaf = path.split(".")
    out = dict(doc)
    node = out
    for key in parents:
        node[key] = dict(node.get(key) or {})
        node = node[key]
    node[leaf] = value
    return out


def nested(flat: dict[str, Any]) -> dict[str, Any]:
    """Dotted paths' values as nested dicts: {"a.b": 1, "a.c": 2} is {"a": {"b": 1, "c": 2}}."""
    out: dict[str, Any] = {}
    for path, value in flat.items():
        *parents, leaf = path.split(".")
        node = out
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return out


def with_overrides(scenario: Scenario, overrides: dict[str, object]) -> Scenario:
    """A validated copy of scenario with dotted paths set, e.g. {"current.speed": 0.2}."""
    doc = scenario.model_dump()
    for path, value in overrides.items():
        doc = set_path(doc, path, value)
    return Scenario.model_validate(doc)


@dataclass(frozen=True)
class Leaf:
    annotation: Any
    bounds: tuple[float | None, float | None, bool, bool]  # low, high, low open, high open

    @property
    def types(self) -> set[Any]:
        """The types it takes (those of a union, or the one)."""
        return set(get_args(self.annotation)) or {self.annotation}

    @property
    def numeric(self) -> bool:
        return bool(self.types & {int, float}) and get_origin(self.annotation) is not tuple

    @property
    def continuous(self) -> bool:
        """A number that takes any value between two (a float), not a count."""
        return self.numeric and float in self.types


def _leaves(model: type[BaseModel], prefix: str = "") -> dict[str, Leaf]:
    out: dict[str, Leaf] = {}
    for name, f in model.model_fields.items():
        path = prefix + name
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            out.update(_leaves(ann, path + "."))
            continue
        out[path] = Leaf(ann, bounds(f.metadata))
    return out


def bounds(metadata: list[Any]) -> tuple[float | None, float | None, bool, bool]:
    """A field's range from its constraints: low, high, low open, high open."""
    lo = hi = None
    lo_open = hi_open = False
    for m in metadata:
        if isinstance(m, at.Ge):
            lo = m.ge
        elif isinstance(m, at.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, at.Le):
            hi = m.le
        elif isinstance(m, at.Lt):
            hi, hi_open = m.lt, True
    return lo, hi, lo_open, hi_open


SCENARIO_LEAVES = _leaves(Scenario)


def get_path(scenario: Scenario, path: str) -> Any:
    node = _getter(path)(scenario)
    return list(node) if isinstance(node, tuple) else node


@functools.lru_cache(maxsize=1024)
def _getter(path: str) -> Callable[[Any], Any]:
    return operator.attrgetter(path)  # getattr along the dotted path, without splitting it

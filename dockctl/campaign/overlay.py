"""A batch of cases as one scenario: the batch's base seen through an Overlay, on which each
path the cases set differently reads as the array of their values (sim.pack.pack_columns
packs all of them at once), and whether any model rule reads those paths (if none does,
each case validates as the base did: no case needs its own scenario object)."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

# a section's tree of dotted paths: its own fields (name, the path's position) and its
# sections on the paths (name, their tree)
Tree = tuple[tuple[tuple[str, int], ...], tuple[tuple[str, "Tree"], ...]]


@functools.lru_cache(maxsize=256)
def tree(paths: tuple[str, ...]) -> Tree:
    """The dotted paths as the tree of the scenario's sections along them."""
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


class ReachedError(Exception):
    """A strict overlay's field on the paths was read."""


class Overlay:
    """model with the fields on tree's paths read as values (by their position); a strict
    overlay raises ReachedError instead, so that what reads none of them is known to read the
    base alone. Any other field is the model's own."""

    __slots__ = ("_model", "_leaves", "_sections", "_values", "_strict")

    def __init__(self, model: Any, tree: Tree, values: tuple[Any, ...], strict: bool = False):
        self._model, self._values, self._strict = model, values, strict
        self._leaves, self._sections = dict(tree[0]), dict(tree[1])

    def __getattr__(self, name: str) -> Any:
        if name in self._leaves:
            if self._strict:
                raise ReachedError(name)
            return self._values[self._leaves[name]]
        if name in self._sections:
            model, tree = getattr(self._model, name), self._sections[name]
            return Overlay(model, tree, self._values, self._strict)
        return getattr(self._model, name)


def rules_read(base: Any, paths: tuple[str, ...]) -> bool:
    """Whether a model rule of the scenario or of a section along paths reads a field on
    them (or fails on the base seen without them): if none does, every case's scenario
    passes the rules as the base did."""
    t = tree(paths)
    for model, sub in _sections_of(base, t):
        for rule in type(model).__pydantic_decorators__.model_validators.values():
            try:
                rule.func(Overlay(model, sub, (), strict=True))
            except Exception:  # noqa: BLE001 - ReachedError, or a rule that cannot take an overlay
                return True
    return False


def _sections_of(model: Any, t: Tree):
    """Each model along the tree with its subtree, the scenario first."""
    yield model, t
    for name, sub in t[1]:
        yield from _sections_of(getattr(model, name), sub)


def column(values: list[Any]) -> np.ndarray | None:
    """The cases' values of a path as an array, if every one is a float (the numbers the
    parts of a record compute with alike), else None."""
    if all(type(v) is float for v in values):
        return np.array(values)
    return None

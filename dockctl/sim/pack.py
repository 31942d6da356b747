"""Packing a batch of cases' constants (sim.core.layout.CONSTANTS) from their scenarios, by the
parts of a record (sim.parts): case by case, or every case at once by columns."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dockctl.campaign.cases import Columns
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.builtin_layout import BUILTIN_PARAMS
from dockctl.sim.core.layout import CONSTANTS, PLUGIN
from dockctl.sim.nominal import PACKING
from dockctl.sim.parts import COLUMNWISE, PARTS


def pack(scenarios: Sequence[Scenario]) -> np.ndarray:
    """The constants of each scenario, one CONSTANTS record each, (N,).

    The cases of a campaign share most of their sections (Cases.scenario copies only those
    on a case's swept and drawn paths, the others are the base's own objects), so each case
    starts as a copy of the first one's record and packs again only the parts whose fields
    are not the first case's: the same bytes as packing every part of every case."""
    if not len(scenarios):
        return np.zeros(0, CONSTANTS)
    first = scenarios[0]
    out, rec = _copies(first, len(scenarios))
    own = first.__dict__
    for k, s in enumerate(scenarios[1:], 1):
        rec.k = k
        changed = {k for k, v in s.__dict__.items() if v is not own[k]}
        for part, sections, within in _READS:
            if not sections.isdisjoint(changed) or any(
                top in changed and _differs(s, first, path, but) for top, path, but in within
            ):
                part(rec, s)
    _builtin_params(out)
    return out


def pack_columns(cases: Columns) -> np.ndarray | None:
    """The constants of a batch of cases as columns (campaign.cases.Columns), (N,): their
    base's record, and each part that their varying paths reach packed again once for every
    case at once, reading the cases' values as arrays (the bytes pack gives each case's
    scenario); None where a part they reach does not pack by columns (COLUMNWISE) or cannot
    take them."""
    out, rec = _copies(cases.base, len(cases))
    rec.k = slice(None)  # every case's record
    paths = cases.varying
    reached = [part for part, reads in PARTS if any(_reaches(r, p) for r in reads for p in paths)]
    if not set(reached) <= COLUMNWISE:
        return None
    try:
        for part in reached:
            part(rec, cases.view)
    except (TypeError, ValueError):  # a value a part tests or indexes by: case by case
        return None
    _builtin_params(out)
    return out


def _builtin_params(out: np.ndarray) -> None:
    """The built-in controllers' parameters: the constants of its case that their laws read
    (core.builtin_layout.BUILTIN_PARAMS, in its order), copied from each such case's record."""
    builtin = out["variant"] != PLUGIN
    if not builtin.any():
        return
    params, at = out["ctl_params"], 0
    for name in BUILTIN_PARAMS.names:
        values = out[name][builtin].reshape(int(builtin.sum()), -1)
        params[builtin, at : at + values.shape[1]] = values
        at += values.shape[1]


def _copies(s: Scenario, n: int) -> tuple[np.ndarray, _Record]:
    """n records, each s packed (once, and copied), and the first as the parts write it."""
    out = np.zeros(n, CONSTANTS)
    PACKING.clear()  # a vehicle file is read once a pack (an edit shows in the next)
    rec = _Record({name: out[name] for name in CONSTANTS.names})
    for part, _ in PARTS:
        part(rec, s)
    out[1:] = out[0]
    return out, rec


def _reaches(read: str, path: str) -> bool:
    """Whether a part's declared read (PARTS) covers the dotted path."""
    section, _, but = read.partition("!")
    within = path == section or path.startswith(section + ".")
    return within and not (but and path.startswith(f"{section}.{but}"))


class _Record:
    """Record k of the packed array as the parts read and write it (rec["dt"] = ...): by
    its fields' columns, an element of an array each, in a fraction of the time a record
    (a numpy void) takes to look a field up; a field with a shape is a view of its row."""

    __slots__ = ("columns", "k")

    def __init__(self, columns: dict[str, np.ndarray]):
        self.columns, self.k = columns, 0  # or slice(None): every record (pack_columns)

    def __getitem__(self, name: str):
        return self.columns[name][self.k]

    def __setitem__(self, name: str, value) -> None:
        self.columns[name][self.k] = value


def _differs(s: Scenario, first: Scenario, path: str, but: str) -> bool:
    """Whether s's field at path is not first's own object (with but, a section: whether
    any of its other fields is not)."""
    a, b = s, first
    for key in path.split("."):
        a, b = getattr(a, key), getattr(b, key)
    if a is b or not but:
        return a is not b
    return any(getattr(a, k) is not getattr(b, k) for k in type(a).model_fields if k != but)


def _reads(reads: tuple[str, ...]) -> tuple[frozenset[str], tuple[tuple[str, str, str], ...]]:
    """A part's reads as the whole sections it reads, and (section, path, but) of the others."""
    whole = frozenset(f for f in reads if "." not in f and "!" not in f)
    within = []
    for f in reads:
        if f not in whole:
            path, _, but = f.partition("!")
            within.append((path.split(".")[0], path, but))
    return whole, tuple(within)


_READS = [(part, *_reads(reads)) for part, reads in PARTS]

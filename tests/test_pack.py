"""Packing a batch (sim.pack): each case packs again only the parts whose scenario fields are
not the batch's first case's, which must give the bytes of packing every case alone, and
each part must declare every field it reads."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel

from dockctl.campaign import Cases
from dockctl.campaign.load import load
from dockctl.campaign.scenario import Scenario
from dockctl.sim.layout import CONSTANTS
from dockctl.sim.pack import PARTS, pack

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "scenarios").glob("*.yaml"))


def _alone(scenarios: list[Scenario]) -> np.ndarray:
    return np.concatenate([pack([s]) for s in scenarios])


def _unlike(a: np.ndarray, b: np.ndarray) -> list[str]:
    """The fields whose bits differ (the record's padding is no field's)."""
    return [n for n in CONSTANTS.names if a[n].tobytes() != b[n].tobytes()]


def _cases(path: Path, n: int = 40) -> list[Scenario]:
    cases = Cases(load(path).campaign)
    return [cases.scenario(cases[i]) for i in range(min(n, len(cases)))]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_a_batch_packs_the_bytes_of_each_case_packed_alone(path):
    scenarios = _cases(path)
    assert _unlike(pack(scenarios), _alone(scenarios)) == []


def test_a_batch_of_unlike_cases_packs_each_as_alone():
    # cases whose variable-length parts shrink after the first: fewer thrusters, a smaller
    # pattern, fewer outage windows, and the fault that adds one
    six = [
        {"position_m": [0.0, y, 0.0], "direction": d}
        for d in ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        for y in (-0.24, 0.24, 0.1)
    ]
    scenarios = [
        Scenario(
            propulsion={"model": "thrusters", "thrusters": six},
            camera={"pattern": {"grid": 5}, "outages_s": [[1.0, 2.0], [3.0, 4.0]]},
            navigation={"mode": "filtered", "usbl": {"dropout": {"windows_s": [[5, 6]]}}},
            faults={"active": "camera", "camera": {"start_s": 9.0, "duration_s": 1.0}},
        ),
        Scenario(propulsion={"model": "thrusters"}),
        Scenario(camera={"pattern": {"grid": 2}}, current={"speed": 0.4}),
        Scenario(propulsion={"model": "thrusters", "thrusters": six[1:]}),
        Scenario(start={"x": -3.0}, vehicle={"mass_error": 0.1}),
    ]
    assert _unlike(pack(scenarios), _alone(scenarios)) == []


class _Reads:
    """A scenario (or a section of it) that records the dotted path of every field read."""

    def __init__(self, model: BaseModel, seen: set[str], prefix: str = ""):
        self._model, self._seen, self._prefix = model, seen, prefix

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._model, name)
        path = self._prefix + name
        if isinstance(value, BaseModel):
            return _Reads(value, self._seen, path + ".")
        self._seen.add(path)
        return value


def _covered(path: str, reads: tuple[str, ...]) -> bool:
    for r in reads:
        section, _, but = r.partition("!")
        if (path == section or path.startswith(section + ".")) and not (
            but and path.startswith(f"{section}.{but}")
        ):
            return True
    return False


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_part_declares_the_fields_it_reads(path):
    for s in _cases(path, 5):
        rec = np.zeros(1, CONSTANTS)[0]
        for part, reads in PARTS:
            seen: set[str] = set()
            part(rec, _Reads(s, seen))
            assert seen, part.__name__
            missed = sorted(p for p in seen if not _covered(p, reads))
            assert not missed, f"{part.__name__} reads {missed}, not in its declared {reads}"

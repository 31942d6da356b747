"""Packing a batch (sim.pack): each case packs again only the parts whose scenario fields are
not the batch's first case's, or the parts its drawn numbers reach pack every case at once
by columns (pack_columns), which must give the bytes of packing every case alone; and each
part must declare every field it reads."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel

from dockctl.campaign import Campaign, Cases
from dockctl.campaign.load import load
from dockctl.campaign.paths import SCENARIO_LEAVES, get_path
from dockctl.campaign.scenario import Scenario
from dockctl.sim.core.layout import CONSTANTS
from dockctl.sim.pack import pack, pack_columns
from dockctl.sim.parts import COLUMNWISE, PARTS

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


def _by_columns(cases: Cases, indices: list[int]) -> np.ndarray | None:
    """The batch packed by columns (None where it is packed case by case), after checking
    that its params are those of each case's own scenario."""
    specs = cases.batch(indices)
    columns = cases.columns(specs)
    if columns is None:
        return None
    for k, c in enumerate(specs):
        used = cases.params(c, cases.scenario(c))
        assert {p: col[k] for p, col in columns.params.items()} == used
    return pack_columns(columns)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_a_batch_packed_by_columns_is_each_case_packed_alone(path):
    cases = Cases(load(path).campaign)
    for start, n in ((0, 1), (0, 2), (3, 3), (7, 20)):
        indices = list(range(start, min(start + n, len(cases))))
        if not indices:
            continue
        got = _by_columns(cases, indices)
        # the shipped campaigns draw numbers the rules do not read, but for the faults and
        # the choices of text rough_sea, harsh_sea and wavy_sea draw
        faulty = path.stem in ("rough_sea", "harsh_sea", "wavy_sea")
        assert (got is None) == (faulty and len(indices) > 1), path.stem
        if got is not None:
            scenarios = [cases.scenario(c) for c in cases.batch(indices)]
            assert _unlike(got, _alone(scenarios)) == []


def _read_floats(s: Scenario) -> dict[str, float]:
    """Every float field a part that packs by columns reads, with the base's value."""
    seen: set[str] = set()
    for part, _ in PARTS:
        if part in COLUMNWISE:
            part(np.zeros(1, CONSTANTS)[0], _Reads(s, seen))
    values = {p: get_path(s, p) for p in sorted(seen)}
    return {p: v for p, v in values.items() if type(v) is float}


def test_each_float_a_columnwise_part_reads_packs_by_columns_as_alone(tmp_path):
    base = Scenario(propulsion={"model": "thrusters"}, navigation={"mode": "filtered"})
    fields = _read_floats(base)
    assert {"current.speed", "vehicle.mass_error", "navigation.usbl.sigma_m"} <= set(fields)
    by_columns = []
    for path, v in fields.items():
        lo, hi = SCENARIO_LEAVES[path].bounds[:2]
        a, b = (v, v + 0.1) if v == 0 else sorted((0.8 * v, 1.2 * v))
        a, b = max(a, lo) if lo is not None else a, min(b, hi) if hi is not None else b
        campaign = Campaign(
            name="columns",
            base=base,
            monte_carlo={"cases": 6, "params": {path: {"dist": "uniform", "low": a, "high": b}}},
        )
        cases = Cases(campaign)
        got = _by_columns(cases, list(range(6)))
        if got is not None:
            scenarios = [cases.scenario(c) for c in cases]
            assert _unlike(got, _alone(scenarios)) == [], path
            by_columns.append(path)
    # the others: a sensor's rate, which a part tests; the latency, which a rule reads
    # case by case: what a rule reads (dt, the latency), what a part tests (a sensor's rate
    # sets how many steps between its samples), and what reaches a part that does not pack
    # by columns (the platform's place the mission's, a fault the camera's)
    rates = {f"navigation.{s}.rate_hz" for s in ("ahrs", "depth", "dvl", "gyro", "usbl")}
    others = {"dt", "navigation.usbl.latency_s", "platform.x", "platform.y"}
    others |= {"current.profile.platform_height_m"}  # the seabed under the platform
    assert set(fields) - set(by_columns) == rates | others | {"faults.thruster.efficiency"}

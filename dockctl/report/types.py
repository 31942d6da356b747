"""The shape of a run's summary (summary.json) as typed dicts: what report.summary builds,
and what runner.state checks a summary read back against, key by key, before anything renders it.
Numbers are finite (a summary holds no NaN), counts are integers, and no key is missing or
unknown."""

from __future__ import annotations

from typing import Any

from pydantic import ConfigDict
from typing_extensions import NotRequired, TypedDict  # pydantic checks these on Python 3.11

from dockctl.sim.row import CaseRow

_EXACT = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False)


class Meta(TypedDict):
    """The campaign a summary is of."""

    __pydantic_config__ = _EXACT

    name: str
    file: str  # the campaign file as given to dockctl run
    seed: int
    dockctl_version: str
    controllers: NotRequired[dict[str, str]]  # each controller flown: its package and version
    case_count: int  # cases in the campaign (or selected from it)
    complete: bool  # every case finished
    max_logs: NotRequired[int]  # --logs failures: the first this many failed cases have logs
    logs_left_out: NotRequired[int]  # the failed cases beyond them


class Stats(TypedDict, total=False):
    """Statistics of one metric over the cases that have it (None each when none has)."""

    __pydantic_config__ = _EXACT

    mean: float | None
    min: float | None
    p1: float | None
    p5: float | None
    p50: float | None
    p90: float | None
    p95: float | None
    p99: float | None
    max: float | None


class ActuatorSaturation(TypedDict):
    """One actuator's saturation over the cases."""

    __pydantic_config__ = _EXACT

    mean_fraction: float | None
    max_fraction: float | None
    cases_saturated: int
    max_duration_s: float | None
    max_peak_command: float | None


class Outcomes(TypedDict):
    """The aggregate of a group of cases (the campaign, or one value of a swept axis)."""

    __pydantic_config__ = _EXACT

    cases: int
    succeeded: int
    success_rate: float | None
    success_rate_ci95: tuple[float, float]
    time_to_dock_s: Stats
    landing_offset_m: Stats
    energy_j: Stats  # the propulsive energy of every finished case [J]
    margin: Stats  # the least margin of every case that has one (model.md sec. 7.2)
    docked_by_attempt: dict[str, int]  # docked cases by the descent that docked (R11)
    time_to_dock_by_attempt: dict[str, float]  # and their median time to dock [s]
    outcomes: dict[str, int]
    log_errors: int  # cases whose log could not be written
    saturation: dict[str, ActuatorSaturation]
    saturated_fraction_worst: Stats


class DriverBin(TypedDict, total=False):
    """The failure rate among the cases of one bin of a drawn parameter: a range of a numeric
    parameter (low, high) or one value of a parameter drawn from a set (value)."""

    __pydantic_config__ = _EXACT

    low: float
    high: float
    value: Any
    cases: int
    failed: int
    failure_rate: float | None
    ci95: tuple[float, float]


class Driver(TypedDict):
    """How well one drawn parameter separates the failed cases from the others."""

    __pydantic_config__ = _EXACT

    param: str
    measure: str  # ks or tv
    distance: float
    ci95: tuple[float, float]
    chance95: float  # the family-wise level: the same for every drawn parameter
    p_adjusted: float  # Westfall and Young's, over the drawn parameters
    failed: int
    succeeded: int
    bins: list[DriverBin]


class Until(TypedDict):
    """What a run that stops when its answer is known (monte_carlo.until) says of it."""

    __pydantic_config__ = _EXACT

    rule: str  # the question, in words
    confidence: float
    cases: int  # the cases it took (in case order, from the first)
    max_cases: int
    answered: bool
    answer: str  # above, not above, narrow enough, not answered
    lower_bound: float  # always-valid (one-sided at 1 - confidence for success_rate_above)
    upper_bound: float


class Aggregate(Outcomes):
    """The campaign's aggregate: by each swept axis too, and its failure drivers."""

    by_axis: dict[str, dict[str, Outcomes]]
    drivers: list[Driver]
    drivers_note: NotRequired[str]  # why the drivers are not ranked (too few failures)
    until: NotRequired[Until]  # monte_carlo.until's verdict
    success_rate_ci95_kind: NotRequired[str]  # with until: the always-valid interval


class Expectation(TypedDict):
    """One expectation of the campaign, judged."""

    __pydantic_config__ = _EXACT

    name: str
    limit: float
    actual: float | None
    ok: bool
    reason: str


class SobolParam(TypedDict):
    """One drawn parameter's Sobol indices of a metric, each with its 95% interval."""

    __pydantic_config__ = _EXACT

    param: str
    S1: float | None
    S1_ci95: tuple[float, float] | None
    ST: float | None
    ST_ci95: tuple[float, float] | None
    interaction: float | None  # ST - S1


class SobolPair(TypedDict):
    """A pair of parameters' second-order index (monte_carlo.second_order)."""

    __pydantic_config__ = _EXACT

    params: tuple[str, str]
    S2: float | None
    S2_ci95: tuple[float, float] | None


class SobolMetric(TypedDict, total=False):
    """A metric's indices, or why it has none (a missing value, no variance)."""

    __pydantic_config__ = _EXACT

    params: list[SobolParam]
    S2: list[SobolPair]
    why_none: str


class Sobol(TypedDict):
    """The Sobol indices of analysis.sobol (report.sobol)."""

    __pydantic_config__ = _EXACT

    base_samples: int
    cases: int  # of Saltelli's design
    metrics: dict[str, SobolMetric]
    missing: NotRequired[int]  # cases of the design not finished: no indices


class Summary(TypedDict):
    """A run's summary: summary.json."""

    __pydantic_config__ = _EXACT

    campaign: Meta
    aggregate: Aggregate
    expectations: list[Expectation]
    table: str  # the cases table, in the run directory (report.table)
    failed_total: int  # the failed cases
    failed_cases: list[CaseRow]  # the first of them by index (summary.FAILED_KEPT)
    sobol: NotRequired[Sobol]  # when the campaign asks for them (analysis.sobol)

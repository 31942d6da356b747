"""Campaign files as pydantic models: a base scenario, a grid sweep, Monte-Carlo draws and
the expectations a run is judged by. Strict: a string is not a number (as the JSON Schema says).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from dockctl.campaign.scenario import Scenario
from dockctl.limits import OUTCOMES, THRUSTER_NAMES

MAX_CASES = 1_000_000

# what max_saturated_fraction may name: the axes (sim.core.vehicle.ACTUATORS), then the thrusters
SATURATION_NAMES = ("tau_u", "tau_w", "tau_p", "tau_r", *THRUSTER_NAMES)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class _Range(_Model):
    low: float = Field(description="Lower end (within the field's range).")
    high: float = Field(description="Upper end, above low (within the field's range).")

    @model_validator(mode="after")
    def _ordered(self) -> _Range:
        if not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        return self


class Uniform(_Range):
    """Uniform on [low, high]."""

    dist: Literal["uniform"] = Field(description="uniform on [low, high].")


class Normal(_Model):
    """Normal with mean and standard deviation std."""

    dist: Literal["normal"] = Field(description="normal(mean, std), clipped to the field's range.")
    mean: float = Field(description="Mean, in the field's unit.")
    std: float = Field(gt=0, description="Standard deviation, in the field's unit.")


class TruncNormal(_Range):
    """Normal(mean, std) truncated to [low, high]."""

    dist: Literal["truncnormal"] = Field(description="normal(mean, std) truncated to [low, high].")
    mean: float = Field(description="Mean of the untruncated normal.")
    std: float = Field(gt=0, description="Standard deviation of the untruncated normal.")


class Choice(_Model):
    """One of values, with optional weights (normalised)."""

    dist: Literal["choice"] = Field(description="one of values, by weight.")
    values: list[Any] = Field(min_length=1, description="Values of the field to pick from.")
    weights: list[Annotated[float, Field(ge=0)]] | None = Field(
        None, description="One weight per value, non-negative (normalised); default equal."
    )

    @model_validator(mode="after")
    def _weights(self) -> Choice:
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise ValueError("weights must have one entry per value")
            if sum(self.weights) <= 0:
                raise ValueError("weights must have a positive sum")
        return self


Distribution = Annotated[Union[Uniform, Normal, TruncNormal, Choice], Field(discriminator="dist")]  # noqa: UP007


class Until(_Model):
    """Stop drawing cases once a question about the success rate is answered, by an
    always-valid interval (report.sequential): cases is then the most that are run."""

    success_rate_above: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="Run until the success rate is shown above this or not above it.",
    )
    ci_halfwidth: float | None = Field(
        None, gt=0, lt=0.5, description="Run until the interval's half-width is at most this."
    )
    confidence: float = Field(
        0.95, ge=0.5, le=0.999, description="Of the answer: a wrong one at most 1 - this."
    )

    @model_validator(mode="after")
    def _one_question(self) -> Until:
        if (self.success_rate_above is None) == (self.ci_halfwidth is None):
            raise ValueError("until asks one question: success_rate_above or ci_halfwidth")
        return self


class MonteCarlo(_Model):
    """Random draws of scenario fields, by dotted path."""

    cases: int = Field(
        ge=1,
        le=MAX_CASES,
        description="Draws per grid point (saltelli: its base samples N, a power of 2).",
    )
    sampler: Literal["random", "sobol", "lhs", "saltelli"] = Field(
        "random",
        description="Pseudo-random, scrambled Sobol, Latin hypercube, or Saltelli's design for "
        "Sobol indices (N (D + 2) draws of D parameters; analysis.sobol).",
    )
    second_order: bool = Field(
        False,
        description="saltelli: also the second-order indices, N (2D + 2) draws in all.",
    )
    params: dict[str, Distribution] = Field(
        default_factory=dict, description="Dotted scenario path -> distribution."
    )
    until: Until | None = Field(
        None,
        description="Stop when the answer is known (sampler: random, no sweep); cases is "
        "then the most that are run, e.g. {success_rate_above: 0.99}.",
    )

    @property
    def draws(self) -> int:
        """The draws per grid point: cases, or for Saltelli's design N (D + 2) (second order:
        N (2D + 2))."""
        if self.sampler != "saltelli":
            return self.cases
        d = len(self.params)
        return self.cases * (2 * d + 2 if self.second_order else d + 2)


SOBOL_METRICS = (
    "success",
    "margin",
    "margin.offset",
    "margin.speed",
    "margin.tilt",
    "margin.time",
    "margin.envelope",
    "energy_j",
    "end_time_s",
    "max_roll_rad",
    "max_pitch_rad",
    "max_lateral_deviation_m",
)


class Analysis(_Model):
    """Analyses of the campaign's cases beyond the aggregate and the failure drivers."""

    sobol: list[Literal[SOBOL_METRICS]] = Field(  # type: ignore[valid-type]
        default_factory=list,
        description="Metrics whose first- and total-order Sobol indices to estimate, over the "
        "drawn parameters (monte_carlo.sampler: saltelli): success (0 or 1), margin, "
        "margin.offset, ..., energy_j, end_time_s, max_roll_rad, ...",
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
    max_saturated_fraction: dict[Literal[SATURATION_NAMES], float] | None = Field(  # type: ignore[valid-type]
        None,
        description="Per actuator (tau_u, tau_w, tau_p, tau_r) or thruster (thruster_1, ...): "
        "max over cases of the saturated fraction.",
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


class ReportOptions(_Model):
    """What report.html shows beyond the campaign's own figures."""

    detail_cases: list[Annotated[str, Field(pattern=r"^c[0-9]+(_.*)?$")]] = Field(
        default_factory=list,
        description="Cases (ids or their cNNNN prefix) whose own figures the report shows, "
        "drawn from their logs as `dockctl plot` draws them (the paper's figures 7 to 12); "
        "a campaign of one case shows its case without naming it.",
    )


class Campaign(_Model):
    """A set of cases: base scenario x sweep grid x Monte-Carlo draws."""

    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$", description="Run name.")
    seed: int = Field(0, ge=0, lt=2**63, description="Campaign seed; case seeds spawn from it.")
    base: Scenario = Scenario()
    sweep: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(
        default_factory=dict, description="Dotted scenario path -> values (full grid)."
    )
    monte_carlo: MonteCarlo | None = Field(
        None, description="Monte-Carlo draws: every grid point gets the same draws."
    )
    expect: Expect | None = Field(
        None, description="Expectations the run is judged by (exit code 1 when one fails)."
    )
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
    report: ReportOptions = Field(
        default_factory=ReportOptions, description="What report.html shows beyond the rest."
    )
    analysis: Analysis = Field(
        default_factory=Analysis, description="Sobol indices of the drawn parameters."
    )

"""A mission's time grid: its control steps, and the steps between the record's rows and
between each sensor's samples."""

from __future__ import annotations

import math


def step_count(time_limit_s: float, dt: float) -> int:
    """Control steps before the time limit."""
    return math.ceil(time_limit_s / dt - 1e-9)


MAX_RECORDED_SAMPLES = 200_000  # a recorded case's rows: its log costs ~5 kB each to write


def record_every(rate_hz: float, dt: float, n_steps: int) -> int:
    """Steps between record rows: record_rate_hz's (every step at most), fewer if the mission
    would record more than MAX_RECORDED_SAMPLES rows, so that memory stays bounded."""
    return max(every(rate_hz, dt), -(-n_steps // MAX_RECORDED_SAMPLES))


def every(rate_hz: float, dt: float) -> int:
    """Steps between samples of a sensor or camera of the given rate (at least one; a rate so
    low that it never samples stays within the record's integer)."""
    samples_per_step = rate_hz * dt  # 0 when it underflows: a rate that never samples
    every = 1.0 / samples_per_step if samples_per_step > 0 else math.inf
    return max(1, round(every)) if every < 2**62 else 2**62  # inf: a rate of 1e-300 Hz

"""The `faults` section: faults on a schedule, one of each kind (model.md sec. 7.1).

One slot a kind, rather than a list, so that every start, duration and parameter is a dotted
path that sweeps and Monte-Carlo draws set like any field (`faults.usbl.start_s`), and
`active` draws which of them a case meets (`{dist: choice, values: [none, thruster, usbl]}`).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from dockctl.campaign.base import Section as _Model
from dockctl.campaign.propulsion import Propulsion
from dockctl.limits import MAX_THRUSTERS

KINDS = ("thruster", "usbl", "dvl", "camera")
TITLES = {
    "thruster": "thruster {thruster} at {efficiency:g} efficiency",
    "usbl": "USBL outage",
    "dvl": "DVL outage",
    "camera": "camera blackout",
}


class Window(_Model):
    """When a fault holds: from start_s for duration_s (null start: never; null duration: to
    the mission's end)."""

    start_s: float | None = Field(None, ge=0, le=1e5, description="When it begins [s].")
    duration_s: float | None = Field(
        None, gt=0, le=1e5, description="How long it lasts (null: to the end) [s]."
    )


class ThrusterFault(Window):
    """A thruster that delivers only part of its thrust (0: it has failed)."""

    thruster: int = Field(1, ge=1, le=MAX_THRUSTERS, description="Which, from 1 in the layout.")
    efficiency: float = Field(0.0, ge=0, le=1, description="The share of its thrust it delivers.")


class Faults(_Model):
    """Faults on a schedule: a thruster's efficiency, an outage of the USBL, the DVL or the
    camera (a current step is `current.step`)."""

    active: Literal["all", "none", "thruster", "usbl", "dvl", "camera"] = Field(
        "all", description="Which of the scheduled faults hold: all, none, or one kind."
    )
    thruster: ThrusterFault = ThrusterFault()
    usbl: Window = Window()
    dvl: Window = Window()
    camera: Window = Window()


def fault_problem(f: Faults, propulsion: Propulsion) -> str | None:
    """Why a scheduled thruster fault cannot hold: ideal propulsion has no thrusters to fail
    (and a layout of its own may have fewer than the one named)."""
    if window(f, "thruster") is None:
        return None
    if propulsion.model != "thrusters":
        return "faults.thruster: a thruster fault needs propulsion.model: thrusters"
    n = len(propulsion.thrusters) if propulsion.thrusters else None
    if n is not None and f.thruster.thruster > n:
        return f"faults.thruster.thruster: no thruster {f.thruster.thruster} in a layout of {n}"
    return None


def window(f: Faults, kind: str) -> tuple[float, float] | None:
    """[start, end) [s] of the kind's fault where it is scheduled and active, else None."""
    w = getattr(f, kind)
    if w.start_s is None or f.active not in ("all", kind):
        return None
    return (w.start_s, math.inf if w.duration_s is None else w.start_s + w.duration_s)


def title(f: Faults, kind: str) -> str:
    """The fault in words, for the log's /events."""
    return TITLES[kind].format(**getattr(f, kind).model_dump())

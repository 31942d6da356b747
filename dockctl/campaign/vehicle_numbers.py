"""What a vehicle file implies (`dockctl vehicle FILE`): the numbers a user checks a new
vehicle by before flying it, from its model alone (model.md sec. 2; docs/robust.md R1).

- U_crit = sqrt(z_g W / (m_w - m_u)), the surge speed above which the Munk moment
  (m_w - m_u) u w outgrows the restoring moment z_g W sin(theta) (R1);
- the roll and pitch natural periods 2 pi sqrt(M_ii / (z_g W)) of the restoring moment and
  the total inertia, with their damping ratios D_ii / (2 sqrt(M_ii z_g W));
- the thrust envelope of each axis the laws command (surge, heave, roll, yaw) alone, either
  way: the most the thrusters give along it with the other three at zero, a linear program
  over their limits (a reverse limit not given is reverse_fraction of the forward one, the
  propulsion section's default);
- the sway and pitch envelopes of a vehicle that bounds them (R17 of docs/robust.md);
- the top speed of surge and heave and the top yaw rate at the ideal bounds and at the
  thrusters' envelope, where the damping D u + D_q u |u| takes all of it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dockctl.campaign.propulsion import ACTUATED_ROWS, AXES, Propulsion, allocation_matrix
from dockctl.campaign.vehicle import (
    HELD,
    VehicleModel,
    damping,
    mass_matrix,
    quadratic_damping,
    restoring_scale,
    thruster_limits,
    top_speed,
)

_BOUNDS = {"surge": "tau_u", "heave": "tau_w", "roll": "tau_p", "yaw": "tau_r"}
_ROWS = {"surge": 0, "heave": 2, "roll": 3, "yaw": 5}  # of M, D and tau
_REVERSE = Propulsion.model_fields["reverse_fraction"].default


def derived(v: VehicleModel) -> dict[str, Any]:
    """The numbers of the module's docstring, by name."""
    M, D, Dq, zgW = mass_matrix(v), damping(v), quadratic_damping(v), restoring_scale(v)
    periods = {
        axis: {
            "period_s": 2 * math.pi * math.sqrt(M[i, i] / zgW),
            "damping_ratio": D[i] / (2 * math.sqrt(M[i, i] * zgW)),
        }
        for axis, i in (("roll", 3), ("pitch", 4))
    }
    axes = {}
    for k, axis in enumerate(AXES):
        ideal = getattr(v.bounds, _BOUNDS[axis])
        plus, minus = (_envelope(v, k, sign) for sign in (1.0, -1.0))
        entry = {"ideal_bound": ideal, "thrusters": [plus, minus]}
        if axis != "roll":  # roll is held by the restoring moment, not by damping alone
            d, dq = D[_ROWS[axis]], Dq[_ROWS[axis]]
            entry["top_speed"] = {
                "ideal": top_speed(ideal, d, dq),
                "thrusters": [top_speed(plus, d, dq), top_speed(minus, d, dq)],
            }
        axes[axis] = entry
    held = {  # R17's axes, with every other row of the generalised force at zero
        axis: {
            "bound": getattr(v.bounds, name),
            "thrusters": [_envelope(v, row, sign, range(6)) for sign in (1.0, -1.0)],
        }
        for (name, row), axis in zip(HELD.items(), ("sway", "pitch"), strict=True)
        if getattr(v.bounds, name) is not None
    }
    return {
        "name": v.name,
        "source": v.source,
        "u_crit_mps": math.sqrt(zgW / (M[2, 2] - M[0, 0])),
        "natural": periods,
        "axes": axes,
        "held": held,
    }


def _envelope(v: VehicleModel, k: int, sign: float, rows=ACTUATED_ROWS) -> float:
    """The most of axis k (of rows, ACTUATED_ROWS by default) the thrusters give alone, in
    direction sign: the other rows at zero."""
    from scipy.optimize import linprog  # a third of a second: only for this command

    B = allocation_matrix(v.thrusters)[list(rows)]
    n = B.shape[1]
    e = np.zeros(len(rows))
    e[k] = sign
    bounds = [(-(rev or _REVERSE * fwd), fwd) for fwd, rev in thruster_limits(v)]
    # variables: the thrusts f and the amount a; B f = a e, maximise a
    A_eq = np.hstack([B, -e[:, None]])
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    r = linprog(
        cost, A_eq=A_eq, b_eq=np.zeros(len(rows)), bounds=[*bounds, (0, None)], method="highs"
    )
    return float(r.x[-1]) if r.status == 0 else 0.0

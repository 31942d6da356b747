"""The controller of each step, through its hooks (core.hooks): the built-in two (core.builtin)
as any plugin, none of which the loop is compiled anew for. Its law writes the commanded
thrust into sig.tau_cmd; its rules gate the switch and abandon a descent.
"""

from __future__ import annotations

from dockctl.sim.core.hooks import ABORT, ABORT_CODES, PSI_REF, SWITCH, plugin_law, plugin_rule
from dockctl.sim.core.jit import njit
from dockctl.sim.core.layout import DOCKING, PREDOCK


@njit
def control(c, s, sig, h) -> None:
    """The law of the case's step (h: its controller's hooks, step 1's law first), or zero
    thrust once it is done."""
    sig.tau_cmd[:] = 0.0
    sig.alpha1[:] = 0.0
    sig.z1[:] = 0.0
    sig.alpha2[:] = 0.0
    sig.z2[:] = 0.0
    if s.phase == PREDOCK:
        plugin_law(c, s, sig, h[0])
    elif s.phase == DOCKING:
        plugin_law(c, s, sig, h[1])


@njit
def switch_heading(sig) -> float:
    """psi_ref, the heading step 2 holds: the heading at the switch (sec. 7), or the one the
    controller's switch rule set this step (the robust variant's: into the estimated
    current, R6)."""
    return sig.ctl_obs[PSI_REF]


@njit
def ready_to_switch(c, s, sig, h) -> bool:
    """The controller's own condition for the switch to step 2, beside sec. 7's."""
    return plugin_rule(c, s, sig, h[2], SWITCH) == 1


@njit
def abort_reason(c, s, sig, h) -> int:
    """Why the controller abandons this descent (layout.ABORT_*), or 0: its abort rule's."""
    return ABORT_CODES[plugin_rule(c, s, sig, h[3], ABORT)]

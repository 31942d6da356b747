"""The controllers a scenario may choose (`control.variant`): the built-in two and those that
installed packages declare under the entry-point group `dockctl.controllers`, each with the
pydantic model of its own parameters (docs/controllers.md).

Finding a controller reads its package's declaration only (a light module: its name,
parameters and the import path of its hooks); the hooks, compiled or plain Python, are loaded
where a case runs (sim.plugins).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from importlib import metadata
from typing import Any

from pydantic import BaseModel, ValidationError

from dockctl import __version__
from dockctl.limits import CHANNELS_KEPT, MAX_PARAMS, MAX_STATE

GROUP = "dockctl.controllers"
BUILTIN = ("paper", "robust")


@dataclass(frozen=True)
class Controller:
    """A controller, as a package declares it (its entry point names this object).

    hooks is the "module:attribute" of its hooks: a dockctl.controller.Hooks of numba cfuncs,
    or a dockctl.controller.PythonController subclass (plain Python, at its own speed).
    params is the pydantic model of its parameters: fields of numbers (floats, ints, bools
    or tuples of them), packed in the model's order; state_size the length of its own state;
    channels where in that state it keeps what the logs show as its estimates and its alpha
    and z (CHANNELS_KEPT: the offset of each it keeps).
    """

    name: str
    hooks: str = ""
    params: type[BaseModel] | None = None
    state_size: int = 0
    description: str = ""
    channels: Mapping[str, int] = field(default_factory=dict)
    package: str = ""  # filled in from the package that declares it
    version: str = ""
    problem: str = ""  # why the declaration could not be loaded ("" when it could)

    @property
    def builtin(self) -> bool:
        return self.name in BUILTIN and self.package == "dockctl"


# The built-in two, declared as any plugin is (dockctl's own entry points name them). Their
# parameters are the scenario's sections (control, predock, docking), packed from the case's
# constants (sim.pack); a test checks their state's numbers against the core's records.
_KEPT = {"theta_hat": 3, "theta_v_hat": 9, "alpha": 69, "z": 71, "alpha2": 73, "z2": 76}


def _builtin(name: str, description: str) -> Controller:
    return Controller(
        name,
        hooks=f"dockctl.sim.core.builtin:{name.upper()}",
        state_size=100,
        description=description,
        package="dockctl",
        version=__version__,
        channels=_KEPT,
    )


PAPER = _builtin("paper", "the paper's laws exactly (model.md secs. 4, 5)")
ROBUST = _builtin(
    "robust", "the robust variant (docs/robust.md); its parameters: the control section"
)


@functools.cache
def controllers() -> dict[str, Controller]:
    """Every controller by name: the built-in two, then the installed packages' in name order
    (one that cannot be loaded is kept, with its problem, so that it is named as such)."""
    out: dict[str, Controller] = {}
    points = metadata.entry_points(group=GROUP)
    for ep in sorted(points, key=lambda e: (e.value.split(".")[0] != "dockctl", e.name)):
        dist = ep.dist
        package, version = (dist.name, dist.version) if dist else ("?", "?")
        try:
            declared = ep.load()
            if not isinstance(declared, Controller):
                raise TypeError(f"{ep.value} is a {type(declared).__name__}, not a Controller")
            if declared.name != ep.name:
                raise TypeError(
                    f"{ep.value} is named {declared.name!r}, its entry point {ep.name!r}"
                )
            problem = declaration_problem(declared)
            ctl = replace(declared, package=package, version=version, problem=problem)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - sys.exit at import too: named, not fatal
            ctl = Controller(ep.name, package=package, version=version, problem=_said(exc))
        if ep.name in out and out[ep.name].builtin:
            continue  # a package cannot replace a built-in
        if ep.name in out:  # which one would fly is the order of the paths: refuse both
            first = out[ep.name]
            both = f"{first.package} {first.version} and {package} {version}"
            why = f"declared by two installed packages ({both}): uninstall one"
            ctl = Controller(ep.name, package=f"{first.package}, {package}", problem=why)
        out[ep.name] = ctl
    return out


def _said(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".strip()


def declaration_problem(ctl: Controller) -> str:
    """What is wrong with a declaration, "" when nothing: its hooks' path, its parameters'
    model (numbers only, within the core's MAX_PARAMS), its state size."""
    if ":" not in ctl.hooks:
        return f"hooks {ctl.hooks!r} is not 'module:attribute'"
    if not 0 <= ctl.state_size <= MAX_STATE:
        return f"state_size {ctl.state_size}: between 0 and {MAX_STATE}"
    for name, at in dict(ctl.channels).items():
        if name not in CHANNELS_KEPT:
            return f"channels: {name!r} is none of {', '.join(CHANNELS_KEPT)}"
        if not (isinstance(at, int) and 0 <= at <= ctl.state_size - CHANNELS_KEPT[name]):
            return f"channels: {name} at {at!r} does not fit its state of {ctl.state_size}"
    if ctl.params is None:
        return ""
    try:
        n = len(flat(ctl.params()))
    except Exception as exc:  # noqa: BLE001 - no defaults, or a field that is no number
        return f"params {ctl.params.__name__}: {_said(exc)}"
    return f"params: {n} numbers, at most {MAX_PARAMS}" if n > MAX_PARAMS else ""


def flat(params: BaseModel) -> list[float]:
    """A controller's parameters as the core's numbers, its model's fields in order (a tuple
    field one number per item)."""
    out: list[float] = []
    for name in type(params).model_fields:
        v = getattr(params, name)
        items = v if isinstance(v, tuple | list) else (v,)
        for x in items:
            if not isinstance(x, bool | int | float):
                raise TypeError(f"{name} is a {type(x).__name__}, not a number")
            out.append(float(x))
    return out


def get(name: str) -> Controller:
    """The controller of that name (KeyError: no such controller)."""
    return controllers()[name]


def variant_problem(name: str) -> str:
    """Why no case can choose that variant, "" when one can."""
    if name in BUILTIN:
        return ""  # without reading the installed packages' declarations
    known = controllers()
    if name not in known:
        return f"no controller {name!r}: installed are {', '.join(known)} (dockctl controllers)"
    if known[name].problem:
        return (
            f"controller {name!r} of {known[name].package} cannot be loaded: {known[name].problem}"
        )
    return ""


def validated_params(params: dict[str, Any]) -> dict[str, Any]:
    """control.params: each controller's parameters validated by its own model (its errors
    located under control.params.NAME)."""
    out = {}
    for name, values in params.items():
        if problem := variant_problem(name):
            raise ValueError(problem)
        model = controllers()[name].params
        if model is None:
            raise ValueError(f"controller {name!r} takes no parameters here")
        try:
            out[name] = values if isinstance(values, model) else model.model_validate(values)
        except ValidationError as exc:  # located under the controller's name
            errors = [{**e, "loc": (name, *e["loc"])} for e in exc.errors(include_url=False)]
            raise ValidationError.from_exception_data(model.__name__, errors) from None
        if (n := len(flat(out[name]))) > MAX_PARAMS:  # the values', not only the defaults'
            raise ValueError(f"{name}: {n} numbers, at most {MAX_PARAMS} (the core's record)")
    return out


def params_of(name: str, params: dict[str, Any]) -> BaseModel | None:
    """The parameters a case's controller flies with: those given, else its model's defaults."""
    ctl = controllers().get(name)
    if ctl is None or ctl.params is None:
        return None
    return params.get(name) or ctl.params()


def version_of(name: str) -> str:
    """The controller's package and version, as rows, logs and reports name it."""
    ctl = controllers().get(name) if name not in BUILTIN else (PAPER, ROBUST)[BUILTIN.index(name)]
    return f"{ctl.package} {ctl.version}" if ctl else "?"

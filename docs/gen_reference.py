"""The site's generated reference pages (mkdocs-gen-files runs this at every build): every
scenario and campaign field from the pydantic models, every command and option from the Typer
app. Nothing here is written by hand, so the reference cannot drift from the code."""

from __future__ import annotations

import re
import types
import typing
from typing import Any, Literal, get_args, get_origin

import click
import mkdocs_gen_files
import typer
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from dockctl.campaign.models import Campaign
from dockctl.campaign.paths import bounds
from dockctl.cli.main import app

_UNIT = re.compile(r"\[([^\[\]]+)\]\s*\.?\s*$")


def _models_in(ann: Any) -> list[type[BaseModel]]:
    """The models a field's annotation holds (itself, an optional one, a union's, a mapping's
    or a list's values)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    out = []
    for arg in get_args(ann):
        out += _models_in(arg)
    return out


def _type(ann: Any) -> str:
    origin = get_origin(ann)
    if origin is Literal:
        return " | ".join(f"`{a}`" for a in get_args(ann))
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(ann) if a is not type(None)]
        text = " or ".join(_type(a) for a in args)
        return text + (" or null" if len(args) < len(get_args(ann)) else "")
    if origin is typing.Annotated:
        return _type(get_args(ann)[0])
    if origin in (list, tuple):
        args = [a for a in get_args(ann) if a is not Ellipsis]
        inner = ", ".join(dict.fromkeys(_type(a) for a in args)) or "any"
        return f"list of {inner}"
    if origin is dict:
        return f"mapping to {_type(get_args(ann)[1])}"
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return "section"
    return getattr(ann, "__name__", str(ann).replace("typing.", ""))


def _number(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _range(metadata: list[Any]) -> str:
    lo, hi, lo_open, hi_open = bounds(metadata)
    if lo is None and hi is None:
        return ""
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    low = "-inf" if lo is None else _number(lo)
    high = "inf" if hi is None else _number(hi)
    return f"{left}{low}, {high}{right}"


def _default(field: Any) -> str:
    if field.default_factory is not None:
        value = field.default_factory()
    elif field.default is PydanticUndefined:
        return "required"
    else:
        value = field.default
    if isinstance(value, BaseModel):
        return "(section)"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, float | int) and not isinstance(value, bool):
        return _number(value)
    return f"`{value}`"


def _cell(text: str) -> str:
    """A table cell: one line, its bars and brackets (units, [s]) taken as text."""
    text = " ".join(text.split())
    return text.replace("|", "\\|").replace("[", "\\[").replace("]", "\\]")


def _section(model: type[BaseModel], path: str, depth: int, out: list[str]) -> None:
    """A model's fields as a table under its dotted path, then each nested section."""
    title = f"`{path}`".replace("``", "") if path else "The campaign file"
    out.append(f"{'#' * min(depth, 4)} {title}\n")
    doc = (model.__doc__ or "").strip()
    if doc and not doc.startswith(model.__name__ + "("):
        out.append(" ".join(doc.split()) + "\n")
    out.append("| field | type, range and unit | default | description |")
    out.append("|---|---|---|---|")
    nested = []
    for name, f in model.model_fields.items():
        desc = f.description or ""
        unit = _UNIT.search(desc)
        kind = ", ".join(
            x for x in (_type(f.annotation), _range(f.metadata), unit[1] if unit else "") if x
        )
        out.append(f"| `{name}` | {_cell(kind)} | {_cell(_default(f))} | {_cell(desc)} |")
        for sub in _models_in(f.annotation):
            dist = sub.model_fields.get("dist")
            label = f"{path}.{name}".lstrip(".")
            if dist is not None:
                label += f".PATH`: {'/'.join(get_args(dist.annotation))}`"
            nested.append((sub, label))
    out.append("")
    for sub, label in nested:
        _section(sub, label, depth + 1, out)


def scenario_reference() -> str:
    out = [
        "# Scenario and campaign reference\n",
        "Every field of a campaign file, generated from dockctl's pydantic models: its type, "
        "its unit (from its description), the range `dockctl validate` accepts, its default and "
        "what it means. A scenario field is set under `base`, swept under `sweep` and drawn "
        "under `monte_carlo.params` by its dotted path (`current.speed`); `--set PATH=VALUE` "
        "overrides one for a run (the sections below name them under `base`, where a campaign "
        "file sets them). The checks that compare fields with each other are listed in "
        "the JSON Schema's description (`dockctl schema`).\n",
    ]
    _section(Campaign, "", 2, out)
    return "\n".join(out)


def _command(name: str, cmd: click.Command, ctx: click.Context) -> list[str]:
    sub = click.Context(cmd, info_name=name, parent=ctx)
    out = [f"## `dockctl {name}`\n", "```", cmd.get_usage(sub).replace("Usage: ", ""), "```\n"]
    out.append((cmd.help or "").strip() + "\n")
    rows = []
    for param in cmd.get_params(sub):
        record = param.get_help_record(sub)
        if record is None or param.name == "help":
            continue
        opts, text = record
        kind = "argument" if param.param_type_name == "argument" else "option"
        if kind == "argument":
            opts = (param.metavar or param.name or "").upper()
            text = getattr(param, "help", "") or text
        rows.append(f"| `{opts}` | {kind} | {_cell(text)} |")
    if rows:
        out += ["| name | kind | what it does |", "|---|---|---|", *rows, ""]
    return out


def command_reference() -> str:
    group = typer.main.get_command(app)
    ctx = click.Context(group, info_name="dockctl")
    out = [
        "# Command reference\n",
        "Every command and option of `dockctl`, generated from its command line (the text "
        "`dockctl COMMAND --help` prints). Exit codes: 0 every expectation met, 1 an "
        "expectation failed, 2 bad input or usage (one located line per problem), 3 an "
        "internal error or a case in error, 130 interrupted.\n",
        "```",
        group.get_usage(ctx).replace("Usage: ", ""),
        "```\n",
    ]
    for name in group.list_commands(ctx):
        out += _command(name, group.get_command(ctx, name), ctx)
    return "\n".join(out)


with mkdocs_gen_files.open("reference/scenario.md", "w") as f:
    f.write(scenario_reference())
with mkdocs_gen_files.open("reference/commands.md", "w") as f:
    f.write(command_reference())

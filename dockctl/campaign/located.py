"""Located errors: each pydantic error of a YAML document as one line naming its file, line,
column and field (the loader's, campaign.load, and the vehicle file's, campaign.vehicle)."""

from __future__ import annotations

import re
from typing import Any, get_args

from pydantic import BaseModel, ValidationError

from dockctl.campaign import yamlsrc


def _data_path(data: Any, loc: tuple) -> tuple:
    """The part of a pydantic error location that exists in the data (drops union tags)."""
    out, node = [], data
    for part in loc:
        in_dict = isinstance(node, dict) and part in node
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if in_dict or in_list:
            out.append(part)
            node = node[part]
    return tuple(out)


def _model_at(loc: tuple, root: type[BaseModel]) -> type[BaseModel] | None:
    """The pydantic model whose fields live at loc inside a document of root's."""
    model: Any = root
    for part in loc:
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        f = model.model_fields.get(part) if isinstance(part, str) else None
        if f is None:
            continue  # a union tag or a dict key
        ann = f.annotation
        candidates = [ann, *get_args(ann)]
        model = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None
        )
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def validation_problems(
    exc: ValidationError,
    src: yamlsrc.Source,
    prefix: tuple = (),
    *,
    root: type[BaseModel],
) -> list[str]:
    """One located line per pydantic error of a document of root's (a campaign, a vehicle
    file), each naming its file, line, column and field."""
    lines = []
    for err in exc.errors(include_url=False):
        loc = (*prefix, *err["loc"])
        path = _data_path(src.data, loc)
        if err["type"] == "extra_forbidden":
            key = str(loc[-1])
            parent = _model_at(loc[:-1], root)
            options = list(parent.model_fields) if parent else []
            msg = f"unknown key {key!r}{yamlsrc.suggest(key, options)}"
            lines.append(src.locate(path, msg, prefer_key=True))
            continue
        msg = err["msg"]
        if err["type"] == "missing":
            path = _data_path(src.data, loc[:-1])
            if isinstance(loc[-1], int):  # a fixed-length list that is too short
                msg = f"too few items (item {loc[-1]} is missing)"
            else:
                msg = f"missing required key {loc[-1]!r}"
            lines.append(src.locate(path, msg) if path else f"{src.file}:1:1: {msg}")
            continue
        if err["type"] == "value_error" and (named := _named_field(msg, loc, src, root)):
            path, msg = named
        lines.append(src.locate(path, msg + _read_as_text(err)))
    return lines


_PART = r"[a-z][a-z0-9_]*|\[\d+\]"  # a field's name, or an index
_NAMED = re.compile(rf"Value error, ((?:{_PART})(?:\.(?:{_PART})|\[\d+\])*): (.+)", re.S)


def _named_field(msg: str, loc: tuple, src: yamlsrc.Source, root: type[BaseModel]):
    """A model's own check that names the field it is about ("thrusters[2].direction: ..."):
    located at that field rather than at the model, the field's path taken off the message;
    None for any other message."""
    m = _NAMED.fullmatch(msg)
    model = _model_at(loc, root) if m else None
    if m is None or model is None:
        return None
    parts = tuple(int(p[1:-1]) if p.startswith("[") else p for p in re.findall(_PART, m[1]))
    if parts[0] not in model.model_fields:
        return None
    return _data_path(src.data, (*loc, *parts)), m[2]


def _read_as_text(err: dict) -> str:
    """Why a number is text, when YAML read it so: YAML 1.1 takes 1e-3 (no dot) for a string."""
    value = err.get("input")
    m = re.fullmatch(r"([-+]?\d+)([eE][-+]?\d+)", value) if isinstance(value, str) else None
    if m is None or not err["type"].startswith(("float", "int", "finite")):
        return ""
    e = m[2] if m[2][1] in "+-" else f"{m[2][0]}+{m[2][1:]}"  # YAML 1.1 wants its sign too
    dotted = f"{m[1]}.0{e}"
    plain = repr(float(value))
    if "e" in plain and "." not in plain:  # 1e-12 itself: YAML would read it as text again
        plain = plain.replace("e", ".0e")
    other = "" if plain == dotted else f" or {plain}"
    return f" (YAML reads {value}, with no dot, as text: write {dotted}{other})"

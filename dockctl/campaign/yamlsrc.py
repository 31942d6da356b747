"""Safe YAML loading that remembers where every value came from (line and column).

The document is composed with PyYAML's safe composer and turned into plain data by hand, so
that each value's position is kept, duplicate keys and non-standard tags are errors, and alias
bombs (billion laughs) or deep nesting are refused before they cost memory.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from dockctl.campaign import examples
from dockctl.errors import ScenarioError
from dockctl.fsutil import RefusedError, read_bounded

MAX_NODES = 200_000  # values in one document, aliases expanded
MAX_DEPTH = 64
MAX_BYTES = 20_000_000
_STANDARD_TAGS = {
    f"tag:yaml.org,2002:{t}"
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "timestamp")
}

Path_ = tuple[str | int, ...]
# libyaml's parser when PyYAML has it (fast on long lines); positions are the same
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass
class Source:
    """Parsed YAML data with the position of each value and key, by path."""

    file: str
    data: Any
    values: dict[Path_, tuple[int, int]] = field(default_factory=dict)
    keys: dict[Path_, tuple[int, int]] = field(default_factory=dict)
    text: str = ""
    # values set from the command line (--set PATH=VALUE): the path and its label
    overrides: dict[Path_, str] = field(default_factory=dict)

    def where(self, path: Path_, prefer_key: bool = False) -> tuple[int, int]:
        """(line, column), 1-based, of path or of its nearest ancestor that has one."""
        p = tuple(path)
        while p:
            table = (self.keys, self.values) if prefer_key else (self.values, self.keys)
            for t in table:
                if p in t:
                    return t[p]
            p = p[:-1]
        return (1, 1)

    def locate(self, path: Path_, message: str, prefer_key: bool = False) -> str:
        for k in range(len(path), 0, -1):
            label = self.overrides.get(tuple(path[:k]))
            if label is not None:
                return f"{label}: {format_path(path)}: {message}"
        line, col = self.where(path, prefer_key)
        return f"{self.file}:{line}:{col}: {format_path(path)}: {message}"


def format_path(path: Path_) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(document)"


def suggest(word: str, options: list[str]) -> str:
    """A close match among the options, as a message's end: ' (did you mean 'x'?)'."""
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def load(file: str | Path) -> Source:
    """Read and parse a YAML file; every problem becomes a located ScenarioError."""
    name = str(file)
    try:
        raw = read_bounded(examples.located(file), MAX_BYTES)
    except FileNotFoundError:
        raise ScenarioError([f"{name}: no such file"]) from None
    except RefusedError as exc:
        raise ScenarioError([str(exc)]) from None
    except OSError as exc:
        raise ScenarioError([f"{name}: cannot be read ({exc.strerror})"]) from None
    if b"\x00" in raw:
        raise ScenarioError([f"{name}: binary data, not a YAML file"])
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"{name}: not UTF-8 text (byte {exc.start})"]) from None
    return parse(text, name)


def parse(text: str, name: str = "<string>") -> Source:
    if "\x00" in text:
        raise ScenarioError([f"{name}: binary data, not a YAML file"])
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
    except RecursionError:
        raise ScenarioError([f"{name}: nested too deeply; refused"]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = (exc.problem or exc.context or "invalid YAML").strip()
        raise ScenarioError([f"{name}:{line}:{col}: YAML syntax error: {what}"]) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow, at a position
        line = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        ch = chr(exc.character) if isinstance(exc.character, int) else exc.character
        what = f"character {ch!r} is not allowed in YAML ({exc.reason})"
        where = name if name.startswith("--set ") else f"{name}:{line}:{col}"  # a file's
        raise ScenarioError([f"{where}: YAML syntax error: {what}"]) from None
    except yaml.YAMLError as exc:
        raise ScenarioError([f"{name}: YAML syntax error: {exc}"]) from None
    if node is None:
        raise ScenarioError([f"{name}: the file is empty"])
    src = Source(name, None, text=text)
    problems: list[str] = []
    src.data = _build(node, (), src, problems, [0], loader)
    loader.dispose()
    if problems:
        raise ScenarioError(problems)
    return src


def _build(node, path: Path_, src: Source, problems: list[str], counter: list[int], loader):
    counter[0] += 1
    if counter[0] > MAX_NODES:
        raise ScenarioError(
            [f"{src.file}: more than {MAX_NODES:,} values (aliases expanded); refused"]
        )
    if len(path) > MAX_DEPTH:
        raise ScenarioError([f"{src.file}: nested deeper than {MAX_DEPTH} levels; refused"])
    src.values.setdefault(path, (node.start_mark.line + 1, node.start_mark.column + 1))
    if node.tag not in _STANDARD_TAGS:
        problems.append(src.locate(path, f"YAML tag {node.tag!r} is not allowed"))
        return None
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag not in _STANDARD_TAGS:
                problems.append(src.locate(path, "mapping keys must be plain names"))
                continue
            key = str(loader.construct_object(key_node))
            here = (*path, key)
            mark = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            if key in out:
                first = src.keys[here]
                problems.append(
                    f"{src.file}:{mark[0]}:{mark[1]}: {format_path(here)}: duplicate key "
                    f"(first at line {first[0]})"
                )
                continue
            src.keys[here] = mark
            out[key] = _build(value_node, here, src, problems, counter, loader)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [
            _build(v, (*path, i), src, problems, counter, loader) for i, v in enumerate(node.value)
        ]
    try:
        return loader.construct_object(node)
    except (yaml.YAMLError, ValueError, OverflowError) as exc:
        problems.append(src.locate(path, f"bad value ({exc})"))
        return None

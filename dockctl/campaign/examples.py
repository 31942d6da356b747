"""The shipped campaigns, package data of dockctl (dockctl/scenarios/, which the repository's
scenarios/ links to), so that an installed dockctl runs what its manual shows: `dockctl
examples` lists them, and a campaign file named `example:NAME` is the shipped NAME.yaml."""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

from dockctl.errors import ScenarioError

PREFIX = "example:"
_MODELINE = "# yaml-language-server:"
_ABBREVIATIONS = ("sec", "secs", "e.g", "i.e", "fig", "eq")


def folder() -> Path:
    """Where the shipped campaigns are installed (a directory: dockctl installs unzipped)."""
    return Path(str(resources.files("dockctl").joinpath("scenarios")))


def names() -> list[str]:
    return sorted(p.stem for p in folder().glob("*.yaml"))


def path(name: str) -> Path:
    """The shipped campaign NAME (with or without `example:` and `.yaml`); an unknown name is
    a ScenarioError that lists the others."""
    bare = name.removeprefix(PREFIX).removesuffix(".yaml")
    if bare in names():
        return folder() / f"{bare}.yaml"
    raise ScenarioError(
        [f"{PREFIX}{bare}: no such example{_suggest(bare)} (dockctl examples lists them)"]
    )


def _suggest(word: str) -> str:
    close = difflib.get_close_matches(word, names(), n=1, cutoff=0.6)
    return f" (did you mean {PREFIX}{close[0]}?)" if close else ""


def located(file: str | Path) -> Path:
    """The file a campaign argument reads: `example:NAME` is a shipped campaign, anything else
    the path itself."""
    text = str(file)
    return path(text) if text.startswith(PREFIX) else Path(file)


def summary(name: str) -> str:
    """The first sentence of the campaign's opening comment: what it is for."""
    lines = []
    for line in path(name).read_text("utf-8").splitlines():
        if not line.startswith("#"):
            break
        if not line.startswith(_MODELINE):
            lines.append(line.lstrip("# ").rstrip())
    return _first_sentence(" ".join(lines))


def _first_sentence(text: str, width: int = 100) -> str:
    """Up to the first full stop outside parentheses (not an abbreviation's), within width."""
    depth = 0
    for i, ch in enumerate(text):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        at_end = i + 1 == len(text) or text[i + 1] == " "
        if ch == "." and depth == 0 and at_end and not text[:i].endswith(_ABBREVIATIONS):
            text = text[:i]
            break
    if len(text) <= width:
        return text
    return text[: text.rfind(" ", 0, width - 1)].rstrip(",;:") + "…"

"""The manual: a README a newcomer reads first, links that resolve (in the repository and in
the built site), examples that run, and a site that builds with warnings as errors, whose
references cover every scenario field and command."""

from __future__ import annotations

import os
import re
import runpy
import subprocess
import sys
import types
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

import dockctl
from dockctl.campaign.paths import SCENARIO_LEAVES

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
# made by docs/gen_reference.py at every build of the site, which checks links to them
GENERATED = {
    ROOT / "docs" / "reference" / "scenario.md",
    ROOT / "docs" / "reference" / "commands.md",
}
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)


def _slug(heading: str) -> str:
    """The anchor Python-Markdown's toc gives a heading."""
    text = re.sub(r"[`*]", "", heading.strip()).lower()
    text = re.sub(r"[^\w\s-]", "", text)
    return re.sub(r"[-\s]+", "-", text).strip("-")


def _anchors(page: Path) -> set[str]:
    text = FENCE.sub("", page.read_text())
    return {_slug(m[1]) for m in re.finditer(r"^#+ (.+)$", text, re.M)}


def _links(page: Path) -> list[str]:
    return LINK.findall(FENCE.sub("", page.read_text()))


def test_the_readme_is_what_a_newcomer_needs_first():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 150
    text = "\n".join(lines)
    for needed in ("make run", "make test", "import dockctl", "docs/getting-started.md"):
        assert needed in text, needed


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_of_the_manual_resolves(page):
    broken = []
    for target in _links(page):
        url = urlsplit(target)
        if url.scheme or target.startswith("mailto:"):
            continue  # no network here; the manual links outward only to name sources
        path = (page.parent / unquote(url.path)).resolve() if url.path else page
        if path in GENERATED and page.is_relative_to(ROOT / "docs"):
            continue
        if (
            not path.exists()
            or url.fragment
            and path.suffix == ".md"
            and url.fragment not in _anchors(path)
        ):
            broken.append(target)
    assert broken == [], f"{page.relative_to(ROOT)}: {broken}"


def test_the_readme_s_campaign_validates(tmp_path):
    text = (ROOT / "README.md").read_text()
    [block] = re.findall(r"```yaml\n(.*?)```", text, re.S)
    f = tmp_path / "example.yaml"
    f.write_text(block)
    c = dockctl.load(f)
    assert (c.name, c.case_count) == ("example", 300)
    assert c.model.base.control.variant == "robust"


def _generated() -> dict[str, object]:
    """docs/gen_reference.py's functions, without mkdocs-gen-files' build around them."""
    stub = types.SimpleNamespace(open=lambda *a, **k: open(os.devnull, "w"))  # noqa: SIM115
    saved = sys.modules.get("mkdocs_gen_files")
    sys.modules["mkdocs_gen_files"] = stub
    try:
        return runpy.run_path(str(ROOT / "docs" / "gen_reference.py"))
    finally:
        if saved is None:
            del sys.modules["mkdocs_gen_files"]
        else:
            sys.modules["mkdocs_gen_files"] = saved


def test_the_scenario_reference_has_every_field_with_its_range_and_default():
    pytest.importorskip("mkdocs_gen_files")
    page = _generated()["scenario_reference"]()
    sections = dict(re.findall(r"^#+ `([^`]+)`\n(.*?)(?=^#+ |\Z)", page, re.M | re.S))
    for path in SCENARIO_LEAVES:
        parent, _, leaf = ("base." + path).rpartition(".")
        assert f"| `{leaf}` |" in sections[parent], path
    speed = next(line for line in sections["base.current"].splitlines() if "`speed`" in line)
    assert speed.startswith("| `speed` | float, \\[0, 3\\], m/s | 0 |")


def test_the_command_reference_has_every_command_and_option():
    pytest.importorskip("mkdocs_gen_files")
    page = _generated()["command_reference"]()
    from dockctl.cli.main import app

    for info in app.registered_commands:
        assert f"## `dockctl {info.name or info.callback.__name__.replace('_', '-')}`" in page
    for option in ("--failed-from", "--retry-errors", "--executor", "--fail-if-worse"):
        assert f"`{option}" in page


class _Hrefs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.found: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.found.append(value)


@pytest.mark.slow
def test_the_site_builds_strictly_and_its_links_resolve(tmp_path):
    pytest.importorskip("mkdocs")
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "DISABLE_MKDOCS_2_WARNING": "true"}
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    broken = []
    for html in (p for p in site.rglob("*.html") if p.name != "404.html"):  # site-absolute
        parser = _Hrefs()
        parser.feed(html.read_text())
        for ref in parser.found:
            url = urlsplit(ref)
            if url.scheme or ref.startswith(("#", "mailto:")) or not url.path:
                continue
            target = (html.parent / unquote(url.path)).resolve()
            if target.is_dir():
                target /= "index.html"
            if not target.exists():
                broken.append(f"{html.relative_to(site)}: {ref}")
    assert broken == []
    api = (site / "reference" / "api" / "index.html").read_text()
    for name in ("dockctl.api.run", "RunResult", "Channel", "ScenarioError"):
        assert name.split(".")[-1] in api

"""The house: each package imports only the packages below it, modules and functions stay a
readable size, and every model.md citation resolves to a section of docs/model.md."""

from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dockctl"
# each package may import those before it in this order (and the shared base modules)
LAYERS = ("campaign", "sim", "logs", "report", "runner", "api", "cli")
BASE = {"dockctl", "dockctl.errors", "dockctl.fsutil"}


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _imports(path: Path) -> set[str]:
    """The dockctl modules a file imports, at any depth (deferred imports count)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m == "dockctl" or m.startswith("dockctl.")}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_a_package_imports_only_the_packages_below_it(path):
    rel = path.relative_to(ROOT).with_suffix("")
    own = _layer(".".join(rel.parts))
    if own is None:  # the base modules and the entry point
        allowed = set() if rel.name in ("errors", "fsutil") else set(LAYERS)
    else:
        allowed = set(LAYERS[: LAYERS.index(own) + 1])
    bad = sorted(
        m for m in _imports(path) if _layer(m) not in allowed and m not in BASE and _layer(m)
    )
    assert not bad, f"{rel} may import {sorted(allowed)} only, imports {bad}"


def test_only_the_command_line_prints():
    printing = []
    for path in _modules():
        if "cli" in path.relative_to(PACKAGE).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                printing.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    # the core's compile step reports its time when make install runs it
    assert printing == ["dockctl/sim/__main__.py:9"]


def test_modules_and_functions_stay_a_readable_size():
    too_long = []
    for path in _modules():
        lines = path.read_text().splitlines()
        limit = 250 if "cli" in path.relative_to(PACKAGE).parts else 400
        if len(lines) > limit:
            too_long.append(f"{path.relative_to(ROOT)}: {len(lines)} lines (at most {limit})")
        for node in ast.walk(ast.parse("\n".join(lines))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > 60:
                    too_long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {n}")
    assert not too_long


SECTION = re.compile(r"^#{2,3} (\d+(?:\.\d+)?)[. ]", re.M)
# "model.md sec. 7", "secs. 4, 5", "secs. 3 and 6", "secs. 2-7", "(sec. 2)"; not the paper's
CITATION = re.compile(r"(paper(?:'s)? )?\bsecs?\. (\d+(?:\.\d+)?(?:(?:, | and |-)\d+(?:\.\d+)?)*)")


def _cited(text: str) -> list[str]:
    out = []
    for m in CITATION.finditer(text):
        before = text[max(0, m.start() - 40) : m.start()].lower()
        if m.group(1) or before.rstrip().endswith(("paper", "paper's", "paper's own")):
            continue
        for part in re.split(r", | and ", m.group(2)):
            if "-" in part:
                lo, hi = part.split("-")
                out += [str(k) for k in range(int(lo), int(hi) + 1)]
            else:
                out.append(part)
    return out


def test_every_model_md_citation_resolves_to_a_section():
    sections = set(SECTION.findall((ROOT / "docs" / "model.md").read_text()))
    patterns = ("dockctl/**/*.py", "tests/*.py", "bench/*.py", "docs/**/*.md", "scenarios/*.yaml")
    files = [p for pattern in patterns for p in ROOT.glob(pattern)] + [ROOT / "README.md"]
    missing, count = [], 0
    for path in files:
        name = str(path.relative_to(ROOT))
        if name in ("docs/model.md", "tests/test_layout.py"):  # the sections; the examples
            continue
        text = path.read_text()
        for line_no, line in enumerate(text.splitlines(), 1):
            for sec in _cited(line):
                count += 1
                if sec not in sections:
                    missing.append(f"{name}:{line_no}: sec. {sec}")
    assert count > 50  # the code cites the model throughout
    assert not missing, f"no such section in docs/model.md: {missing}"


def test_the_citation_pattern_reads_every_form():
    assert _cited("(model.md secs. 2-7) and sec. 4.1; secs. 3 and 6, secs. 4, 5") == [
        *"234567",
        "4.1",
        "3",
        "6",
        "4",
        "5",
    ]
    assert _cited("paper sec. 3.2; the paper's secs. 4.1, 4.2; Paper sec. 4.2") == []


def test_the_guide_quotes_the_tables_script_s_recorded_output():
    """docs/tables.py (make tables) runs the campaigns behind the guide's measured tables and
    records them in docs/tables.md; the guide's pages hold that output verbatim."""
    spec = importlib.util.spec_from_file_location("tables", ROOT / "docs" / "tables.py")
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    recorded = tables.blocks((ROOT / "docs" / "tables.md").read_text())
    assert list(recorded) == list(tables.TABLES)
    guide = "\n".join(p.read_text() for p in sorted((ROOT / "docs" / "guide").glob("*.md")))
    for name, block in recorded.items():
        assert block.startswith("| ") and block in guide, name

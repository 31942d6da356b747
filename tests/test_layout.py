"""The house: each package imports only the packages below it, modules and functions stay a
readable size, and every model.md citation resolves to a section of docs/model.md."""

from __future__ import annotations

import ast
import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dockctl"
# each package may import those before it in this order (and the shared base modules)
LAYERS = ("campaign", "sim", "logs", "report", "runner", "search", "api", "cli")
BASE = {"dockctl", "dockctl.child", "dockctl.errors", "dockctl.fsutil", "dockctl.limits"}
BASE |= {"dockctl.rundir"}
CORE = PACKAGE / "sim" / "core"  # what numba compiles (sim/core/__init__.py)


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _statements(path: Path) -> list[tuple[str, tuple[str, ...]]]:
    """Each import of a file at any depth (deferred imports count) as (module, the names
    taken from it): `import a.b` is ("a.b", ()); relative imports are left out."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, tuple(a.name for a in node.names)))
        elif isinstance(node, ast.Import):
            out += [(a.name, ()) for a in node.names]
    return out


def _imports(path: Path) -> set[str]:
    """The dockctl modules a file imports, and the names it takes from them."""
    out = set()
    for module, names in _statements(path):
        out |= {module, *(f"{module}.{n}" for n in names)}
    return {m for m in out if m == "dockctl" or m.startswith("dockctl.")}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_a_package_imports_only_the_packages_below_it(path):
    rel = path.relative_to(ROOT).with_suffix("")
    own = _layer(".".join(rel.parts))
    if own is None:  # the base modules and the entry point
        allowed = (
            set() if rel.name in ("child", "errors", "fsutil", "limits", "rundir") else set(LAYERS)
        )
    else:
        allowed = set(LAYERS[: LAYERS.index(own) + 1])
    bad = sorted(
        m for m in _imports(path) if _layer(m) not in allowed and m not in BASE and _layer(m)
    )
    assert not bad, f"{rel} may import {sorted(allowed)} only, imports {bad}"


def _third_party(path: Path) -> set[str]:
    """The modules outside the standard library a file imports, at any depth."""
    modules = {module for module, _ in _statements(path)}
    return {m for m in modules if m.split(".")[0] not in sys.stdlib_module_names}


@pytest.mark.parametrize("path", sorted(CORE.glob("*.py")), ids=lambda p: p.name)
def test_the_compiled_core_imports_only_numpy_numba_itself_and_the_limits(path):
    def allowed(m: str) -> bool:
        top = m.split(".")[0]
        return (
            top in ("numpy", "numba")
            or m in ("dockctl.limits", "dockctl.sim.core")
            or (m.startswith("dockctl.sim.core."))
        )

    assert not sorted(m for m in _third_party(path) if not allowed(m))


def test_the_limits_import_nothing_but_the_standard_library():
    assert _third_party(PACKAGE / "limits.py") == set()


STAMP = """
import sys
sys.path.insert(0, sys.argv[1])
from dockctl.sim.core import jit
print(jit._sources_stamp())
"""


def test_only_an_edit_of_the_core_or_the_limits_recompiles_the_core(tmp_path):
    """The cache stamp (sim/core/jit.py) of a copy of the package, edited one module at a time:
    a summary row, the scenario models and the loop's Python driver leave it as it is."""
    copy = tmp_path / "dockctl"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))

    def stamp() -> str:
        r = subprocess.run([sys.executable, "-c", STAMP, str(tmp_path)], capture_output=True)
        assert r.returncode == 0, r.stderr
        return r.stdout.decode().strip()

    def edited(rel: str) -> str:
        with (copy / rel).open("a") as f:
            f.write("# an edit\n")
        return stamp()

    first = stamp()
    for rel in ("sim/row.py", "sim/mission.py", "campaign/vehicle.py", "report/table.py"):
        assert edited(rel) == first, rel
    core = edited("sim/core/robust.py")
    assert core != first
    assert edited("limits.py") != core


def _module_graph() -> dict[str, set[str]]:
    """Each dockctl module and the dockctl modules it imports; `from pkg import mod` is an
    import of mod (the package is being imported already)."""
    names = {}
    for path in _modules():
        parts = path.relative_to(ROOT).with_suffix("").parts
        names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in names.items():
        out = set()
        for module, taken in _statements(path):
            subs = [f"{module}.{n}" for n in taken]
            out |= {s if s in names else module for s in subs} if taken else {module}
        graph[name] = {m for m in out if m in names and m not in (name, "dockctl")}
    return graph


def test_the_import_graph_has_no_circle():
    graph, state, circles = _module_graph(), {}, []

    def visit(m: str, path: list[str]) -> None:
        state[m] = "open"
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                circles.append(" -> ".join([*path[path.index(n) :], n]))
            elif n not in state:
                visit(n, [*path, n])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not circles


def test_no_module_imports_another_s_private_names():
    """A leading underscore is a module's own: state shared across modules goes through a
    public name (an object passed, as runner.batch.Worker), never a private global."""
    private = [
        f"{path.relative_to(ROOT)}: {module}.{n}"
        for path in _modules()
        for module, names in _statements(path)
        if module.startswith("dockctl")
        for n in names
        if n.startswith("_") and n[1] != "_"
    ]
    assert not private


def test_a_run_directory_s_files_are_named_in_rundir_alone():
    from dockctl import rundir

    names = {v for k, v in vars(rundir).items() if k.isupper() and "." in v}
    spelled = [
        f"{path.relative_to(ROOT)}:{node.lineno}: {node.value}"
        for path in _modules()
        if path.name != "rundir.py"
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.Constant) and node.value in names
    ]
    assert len(names) == 9 and not spelled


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

"""The wheel is the product: built from the repository's files (sdist, then the wheel from it),
installed into a fresh virtual environment without the repository on the path, and used from
another directory as a user who installed it would."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from dockctl import __version__

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
UV = shutil.which("uv", path=str(Path(sys.executable).parent)) or shutil.which("uv")
PACKAGE_DATA = (
    "dockctl/data/foxglove_schemas.json",
    "dockctl/scenarios/smoke.yaml",
    "dockctl/schema/campaign.schema.json",
    "dockctl/vehicles/home_i.yaml",
    "dockctl/py.typed",
)


def _sources(to: Path) -> Path:
    """The repository's files (tracked, and new ones not ignored) copied as they are."""
    listed = (
        subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for name in filter(None, listed):
        src, dst = ROOT / name, to / name
        if not src.exists() and not src.is_symlink():
            continue  # deleted in the work tree
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst, follow_symlinks=False)
    return to


def _installer_flags() -> list[str]:
    """The package index of make install (its PIP_INDEX_URL and PIP_FIND_LINKS)."""
    flags = []
    if os.environ.get("PIP_INDEX_URL"):
        flags += ["--index-url", os.environ["PIP_INDEX_URL"]]
    if os.environ.get("PIP_FIND_LINKS"):
        flags += ["--find-links", os.environ["PIP_FIND_LINKS"]]
    return flags


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """(the fresh environment's bin directory, the wheel)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = _sources(tmp / "src")
    build = [sys.executable, "-m", "build", "--outdir", str(tmp / "dist"), str(src)]
    if UV:
        build[3:3] = ["--installer", "uv"]
    subprocess.run(build, check=True, capture_output=True)
    [wheel] = (tmp / "dist").glob("dockctl-*.whl")
    assert len(list((tmp / "dist").glob("dockctl-*.tar.gz"))) == 1
    venv = tmp / "venv"
    if UV:
        subprocess.run([UV, "venv", "-q", "--python", sys.executable, venv], check=True)
        install = [UV, "pip", "install", "-q", "--python", venv / "bin" / "python"]
    else:
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
        install = [venv / "bin" / "python", "-m", "pip", "install", "-q"]
    subprocess.run([*install, *_installer_flags(), wheel], check=True)
    return venv / "bin", wheel


def _in(bin_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """A command of the installed environment, run in cwd with nothing of the repository.
    Python writes the bytecode of what it imports, as it does by default (not where
    PYTHONDONTWRITEBYTECODE is set, when every command would compile numpy's, scipy's and
    numba's modules again)."""
    unset = ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONDONTWRITEBYTECODE")
    env = {k: v for k, v in os.environ.items() if k not in unset}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    cwd.mkdir(exist_ok=True)
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_wheel_holds_every_file_dockctl_reads_at_run_time(installed):
    names = set(zipfile.ZipFile(installed[1]).namelist())
    assert set(PACKAGE_DATA) <= names
    assert {f"dockctl/scenarios/{p.name}" for p in (ROOT / "scenarios").glob("*.yaml")} <= names


def test_the_installed_command_runs_the_smoke_campaign_from_another_directory(installed, tmp_path):
    bin_dir, _ = installed
    where = _in(bin_dir, tmp_path, "python", "-c", "import dockctl; print(dockctl.__file__)")
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).is_relative_to(bin_dir.parent), where.stdout
    version = _in(bin_dir, tmp_path, "dockctl", "--version")
    assert (version.returncode, version.stdout) == (0, f"dockctl {__version__}\n")
    r = _in(bin_dir, tmp_path, "dockctl", "run", "example:smoke", "-o", "smoke", "-q")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "smoke" / "summary.json").read_text())
    assert summary["aggregate"]["success_rate"] == 1.0
    assert len(list((tmp_path / "smoke" / "logs").glob("*.mcap"))) == 4
    listed = _in(bin_dir, tmp_path, "dockctl", "controllers", "--json")
    assert listed.returncode == 0, listed.stderr
    names = [c["name"] for c in json.loads(listed.stdout)["controllers"]]
    assert names[:2] == ["paper", "robust"]


def test_an_example_written_out_runs_and_the_api_reads_it_from_the_wheel(installed, tmp_path):
    bin_dir, _ = installed
    w = _in(bin_dir, tmp_path, "dockctl", "examples", "paper_docking", "-o", "docking.yaml")
    assert w.returncode == 0, w.stderr
    assert (tmp_path / "docking.yaml").read_text() == (
        ROOT / "scenarios" / "paper_docking.yaml"
    ).read_text()
    r = _in(bin_dir, tmp_path, "dockctl", "run", "docking.yaml", "-o", "docking", "-q")
    assert r.returncode == 0, r.stderr
    code = (  # the API reads the run the command wrote, and the shipped campaigns
        "import dockctl; r = dockctl.open('docking');"
        "print(r.cases.num_rows, r.success_rate, dockctl.load('example:at_sea').case_count)"
    )
    api = _in(bin_dir, tmp_path, "python", "-c", code)
    assert (api.returncode, api.stdout) == (0, "1 1.0 1000\n"), api.stderr

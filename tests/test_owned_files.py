"""dockctl deletes and writes only what it wrote: --force replaces an earlier run's files and
nothing else, and no state file of a run directory is written through a link."""

from __future__ import annotations

import os

import pytest
from commands import QUICK, dockctl, write

pytestmark = pytest.mark.slow  # runs whose outputs are tried against their inputs

REFUSED = (
    "a run directory holds only the files dockctl writes (move it away, or name another -o DIR)"
)


def test_force_refuses_a_directory_that_was_never_a_run(tmp_path):
    d = tmp_path / "trial"
    (d / "logs").mkdir(parents=True)
    (d / "logs" / "field_trial.mcap").write_bytes(b"field data")
    (d / "report.html").write_text("mine")
    r = dockctl("run", "scenarios/smoke.yaml", "-o", d, "--force", "--logs", "none", "--no-report")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == (
        f"{d}: not a dockctl run directory (no run.json of a run); --force replaces only an "
        "earlier run's files: name an empty or new -o DIR"
    )
    assert (d / "logs" / "field_trial.mcap").read_bytes() == b"field data"
    assert (d / "report.html").read_text() == "mine"
    assert sorted(p.name for p in d.iterdir()) == ["logs", "report.html"]  # no lock left


def test_force_into_an_earlier_run_keeps_the_files_it_did_not_write(tmp_path):
    f, d = write(tmp_path, QUICK), tmp_path / "run"
    assert dockctl("run", f, "-o", d, "--logs", "all", "-j", "1", "--no-report").returncode == 0
    ours = sorted(p.name for p in (d / "logs").iterdir())
    assert len(ours) == 6
    (d / "logs" / "field_trial.mcap").write_bytes(b"field data")
    (d / "notes.txt").write_text("mine")
    r = dockctl("run", f, "-o", d, "--force", "--logs", "none", "-j", "1", "--no-report")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (d / "logs").iterdir()) == ["field_trial.mcap"]
    assert (d / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("name", ["cases.parquet", "tracks.jsonl", ".dockctl-lock", "logs"])
@pytest.mark.parametrize("how", ["--resume", "--force"])
def test_a_state_file_that_is_a_link_is_refused_and_its_target_left_alone(tmp_path, name, how):
    f, d = write(tmp_path, QUICK), tmp_path / "run"
    assert dockctl("run", f, "-o", d, "--logs", "none", "-j", "1", "--no-report").returncode == 0
    victim = tmp_path / ("victim" if name == "logs" else "victim.txt")
    if name == "logs":
        victim.mkdir()
    else:
        victim.write_text("keep\nme")
    (d / name).unlink(missing_ok=True)
    os.symlink(victim, d / name)
    r = dockctl("run", f, "-o", d, how, "--logs", "none", "-j", "1")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == f"{d / name}: is a symbolic link; {REFUSED}"
    if name == "logs":
        assert list(victim.iterdir()) == []
    else:
        assert victim.read_text() == "keep\nme"


def test_a_state_file_that_is_a_directory_is_refused(tmp_path):
    f, d = write(tmp_path, QUICK), tmp_path / "run"
    assert dockctl("run", f, "-o", d, "--logs", "none", "-j", "1", "--no-report").returncode == 0
    (d / "tracks.jsonl").unlink()
    (d / "tracks.jsonl").mkdir()
    r = dockctl("run", f, "-o", d, "--resume")
    assert r.returncode == 2
    assert r.stderr.strip() == f"{d / 'tracks.jsonl'}: is not a regular file; {REFUSED}"


def test_an_output_that_is_an_input_or_a_run_s_own_file_is_refused(tmp_path):
    f, d = write(tmp_path, QUICK), tmp_path / "run"
    campaign = f.read_text()
    r = dockctl("run", f, "-o", d, "--junit", f)
    assert r.returncode == 2 and not d.exists()
    assert r.stderr.strip() == f"{f}: is an input of this command; refused (name another file)"
    assert f.read_text() == campaign
    assert dockctl("run", f, "-o", d, "--logs", "all", "-j", "1", "--no-report").returncode == 0
    summary = (d / "summary.json").read_bytes()
    own = "refused (name a file outside the run's own files)"
    for args, path in (
        (("run", f, "-o", d, "--force", "--junit", d / "summary.json"), d / "summary.json"),
        (("report", d, "-o", d / "summary.json"), d / "summary.json"),
        (("report", d / "summary.json", "-o", d / "campaign.yaml"), d / "campaign.yaml"),
    ):
        r = dockctl(*args)
        assert r.returncode == 2
        assert (
            r.stderr.strip()
            == f"{path}: is a file of the run in {args[1] if args[0] == 'report' and args[1] == d else d}; {own}"
        )
    assert (d / "summary.json").read_bytes() == summary
    [log] = sorted((d / "logs").iterdir())[:1]
    r = dockctl("inspect", log, "--extract-scenario", log, "--force")
    assert r.returncode == 2
    assert r.stderr.strip() == f"{log}: is an input of this command; refused (name another file)"
    assert log.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert dockctl("report", d, "-o", tmp_path / "elsewhere.html").returncode == 0


@pytest.mark.parametrize(
    "args, problem",
    [
        (["--only", ","], "--only: names no case (ids or cNNNN prefixes, see dockctl cases)"),
        (["--resume", "--force"], "--force: not with --resume (which continues the run in -o DIR)"),
    ],
)
def test_options_that_would_run_nothing_or_clash_are_refused(tmp_path, args, problem):
    r = dockctl("run", "scenarios/smoke.yaml", "-o", tmp_path / "r", *args)
    assert (r.returncode, r.stderr.strip()) == (2, problem)
    assert not (tmp_path / "r").exists()


def test_a_junit_file_in_no_directory_is_refused_before_the_run(tmp_path):
    junit = tmp_path / "nodir" / "x.xml"
    r = dockctl("run", "scenarios/smoke.yaml", "-o", tmp_path / "r", "--junit", junit)
    assert (r.returncode, r.stderr.strip()) == (
        2,
        f"{junit}: its directory {junit.parent} does not exist",
    )
    assert not (tmp_path / "r").exists()

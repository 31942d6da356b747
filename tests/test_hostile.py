"""Hardening, third round (issue 45), data loss: what a user keeps beside a run, or a campaign
reads, is never written through, overwritten or removed by dockctl."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from tests.commands import dockctl, write

pytestmark = pytest.mark.process  # attacks that run dockctl, in this process and as processes

ROOT = Path(__file__).resolve().parent.parent
SMOKE = ROOT / "scenarios" / "smoke.yaml"


def _run(out: Path, *args: str):
    return dockctl("run", SMOKE, "-o", out, "--no-report", "-q", "-j", 1, *args)


def test_force_does_not_write_through_a_link_planted_as_its_write_probe(tmp_path):
    out, victim = tmp_path / "run", tmp_path / "victim.txt"
    assert _run(out, "--logs", "none").returncode == 0
    victim.write_text("keep me")
    (out / ".dockctl-write-test").symlink_to(victim)
    assert _run(out, "--logs", "none", "--force").returncode == 0
    assert victim.read_text() == "keep me"
    assert (out / ".dockctl-write-test").is_symlink()  # not dockctl's: left as it was


def test_force_removes_only_the_files_the_earlier_run_wrote(tmp_path):
    out = tmp_path / "run"
    assert _run(out, "--logs", "all").returncode == 0
    written = sorted(p.name for p in (out / "logs").iterdir())
    kept = ["c1_field_trial.mcap", "c0000-notes.mcap", "notes.txt"]
    for name in kept:
        (out / "logs" / name).write_text("mine")
    (out / "journal").mkdir(exist_ok=True)
    (out / "journal" / "my_analysis.parquet").write_text("mine")
    assert _run(out, "--logs", "none", "--force").returncode == 0
    left = sorted(p.name for p in (out / "logs").iterdir())
    assert left == sorted(kept)  # the earlier run's four logs went, the user's stayed
    assert len(written) == 4 and not set(written) & set(left)
    assert (out / "journal" / "my_analysis.parquet").read_text() == "mine"


def test_junit_refuses_a_vehicle_file_the_campaign_reads(tmp_path):
    vehicle = tmp_path / "my_vehicle.yaml"
    vehicle.write_text((ROOT / "dockctl" / "vehicles" / "home_i.yaml").read_text())
    campaign = tmp_path / "c.yaml"
    campaign.write_text(SMOKE.read_text().replace("name: smoke", "name: smoke\n# own vehicle"))
    before = vehicle.read_text()
    r = dockctl(
        "run", campaign, "-o", tmp_path / "out", "--set", f"vehicle.file={vehicle}",
        "--junit", vehicle, "--no-report", "-q",
    )  # fmt: skip
    assert r.returncode == 2
    assert (
        r.stderr.strip() == f"{vehicle}: is an input of this command; refused (name another file)"
    )
    assert vehicle.read_text() == before and not (tmp_path / "out").exists()


def test_extract_scenario_refuses_a_state_file_of_the_log_s_own_run(tmp_path):
    out = tmp_path / "run"
    assert _run(out, "--logs", "all").returncode == 0
    log = sorted((out / "logs").glob("*.mcap"))[0]
    summary = (out / "summary.json").read_text()
    for target in ("summary.json", "campaign.yaml"):
        r = dockctl("inspect", log, "--extract-scenario", out / target, "--force")
        assert r.returncode == 2
        assert "is a file of the run in" in r.stderr
    assert (out / "summary.json").read_text() == summary
    json.loads(summary)


# Crashes and unbounded options: exit 2 with one line, never an internal error (items 17, 18)


def test_resume_with_max_logs_of_a_run_that_keeps_no_failures_log_says_why(tmp_path):
    out = tmp_path / "run"
    assert _run(out, "--logs", "none").returncode == 0
    r = dockctl("run", SMOKE, "-o", out, "--resume", "--max-logs", 3)
    assert (r.returncode, r.stderr.strip()) == (
        2,
        f"--max-logs: the run in {out} keeps --logs none, not failures; resume without --max-logs",
    )


def test_max_logs_of_a_run_that_keeps_no_failures_log_is_refused(tmp_path):
    """Item 21: --max-logs was ignored without --logs failures, silently."""
    out = tmp_path / "run"
    for logs in ("all", "none"):
        r = dockctl("run", SMOKE, "-o", out, "--logs", logs, "--max-logs", 3)
        assert (r.returncode, r.stderr.strip()) == (
            2,
            f"--max-logs keeps failed cases' logs: with --logs {logs} it has none",
        )
        assert not out.exists()


def test_detail_cases_naming_no_case_are_located_problems(tmp_path):
    """Item 21: a report.detail_cases entry naming no case was left out of the report."""
    f = write(tmp_path, DETAIL)
    for command in ("validate", "run"):
        r = dockctl(command, f, "-o", tmp_path / "out") if command == "run" else dockctl(command, f)
        assert r.returncode == 2 and r.stderr.splitlines() == [
            f"{f}:6:25: report.detail_cases[1]: c0007: no such case "
            "(ids c0000 to c0001, see dockctl cases)",
        ]
    assert not (tmp_path / "out").exists()


DETAIL = """name: det
base: {steps: docking, time_limit_s: 20}
sweep:
  current.speed: [0.0, 0.1]
report:
  detail_cases: [c0001, c0007]
"""


def test_report_refuses_one_file_named_for_both_the_page_and_the_csv(tmp_path):
    out = tmp_path / "run"
    assert _run(out, "--logs", "none").returncode == 0
    same = tmp_path / "both"
    r = dockctl("report", out, "-o", same, "--csv", same)
    assert (r.returncode, r.stderr.strip()) == (
        2,
        f"{same}: named by both -o and --csv; name two files",
    )
    assert not same.exists()


@pytest.mark.parametrize(
    "text, spelled", [("1e-12", "1.0e-12"), ("1e+308", "1.0e+308"), ("1e3", "1.0e+3 or 1000.0")]
)
def test_a_number_hint_offers_only_spellings_yaml_reads_as_numbers(tmp_path, text, spelled):
    """Item 21: the hint for 1e-12 offered 1e-12 again, and 1e+308 for 1e+308."""
    f = write(tmp_path, f"name: s\nbase:\n  current: {{speed: {text}}}\n")
    r = dockctl("validate", f)
    assert r.returncode == 2 and r.stderr.strip().endswith(f"as text: write {spelled})")
    for s in spelled.split(" or "):
        assert isinstance(yaml.safe_load(s), float)


def test_a_bad_over_value_a_bad_scheduler_and_unbounded_counts_are_usage_errors(tmp_path):
    limit = ROOT / "scenarios" / "current_limit.yaml"
    cases = [
        (
            ("boundary", limit, "--axis", "current.speed", "--over", "current.direction_deg=[1"),
            "--over current.direction_deg=[1: each value is YAML (V1,V2,... without brackets)",
        ),
        (
            ("boundary", limit, "--axis", "control.max_attempts", "--range", "1,3"),
            "--axis control.max_attempts: a whole number, not a continuous field; sweep its values",
        ),
        (
            (
                "run",
                SMOKE,
                "-o",
                tmp_path / "d",
                "--executor",
                "dask",
                "--scheduler",
                "inproc://x:1",
            ),
            "--scheduler inproc://x:1: not a scheduler's address (tcp://HOST:PORT; schemes tcp, tls, ws, wss, ucx)",
        ),
        (
            (
                "run",
                SMOKE,
                "-o",
                tmp_path / "e",
                "--executor",
                "dask",
                "--scheduler",
                "tcp://127.0.0.1:99999",
            ),
            "--scheduler tcp://127.0.0.1:99999: not a scheduler's address (tcp://HOST:PORT; schemes tcp, tls, ws, wss, ucx)",
        ),
        (
            ("estimate", ROOT / "scenarios" / "rare_failure.yaml", "--samples", 10**12),
            "Invalid value for '--samples': Input should be less than or equal to 1000000 (see dockctl estimate --help)",
        ),
        (
            ("run", SMOKE, "-j", 100000),
            "Invalid value for '-j' / '--jobs': Input should be less than or equal to 512 (see dockctl run --help)",
        ),
    ]
    for args, message in cases:
        r = dockctl(*args)
        assert (r.returncode, r.stderr.strip()) == (2, message), args
    assert not (tmp_path / "d").exists() and not (tmp_path / "e").exists()


def test_a_pipe_or_a_folder_named_as_a_journal_part_is_skipped_not_read(tmp_path):
    """Item 15: a named pipe at journal/N.parquet hung --resume; a folder there let the cases
    run, then failed the run's end. Both are said, left as they are, and the run resumes."""
    import os
    import subprocess
    import sys

    out = tmp_path / "run"
    assert _run(out, "--logs", "none").returncode == 0
    (out / "journal").mkdir()
    os.mkfifo(out / "journal" / "00000000.parquet")
    (out / "journal" / "00000001.parquet").mkdir()
    r = subprocess.run(
        [sys.executable, "-m", "dockctl", "run", SMOKE, "-o", out, "--resume", "--no-report", "-q"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    for name in ("00000000.parquet", "00000001.parquet"):
        assert f"{out / 'journal' / name}: skipped, not a regular file (left as it is)" in r.stderr
    assert (out / "journal" / "00000001.parquet").is_dir()
    assert json.loads((out / "summary.json").read_text())["campaign"]["complete"]


def test_two_packages_declaring_one_controller_name_are_refused_naming_both(monkeypatch):
    """Item 12: the later of two plugins of one name silently replaced the earlier."""
    import types
    from importlib import metadata

    from dockctl.campaign import controllers as registry

    def declared(package: str) -> metadata.EntryPoint:
        ep = metadata.EntryPoint("los_pid", "dockctl_los_pid:COMPILED", registry.GROUP)
        return ep._for(types.SimpleNamespace(name=package, version="1.0"))

    points = [declared("pkg-a"), declared("pkg-b")]
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: points)
    registry.controllers.cache_clear()  # a process reads its entry points once
    try:
        c = registry.controllers()["los_pid"]
    finally:
        monkeypatch.undo()
        registry.controllers.cache_clear()
    assert c.problem == (
        "declared by two installed packages (pkg-a 1.0 and pkg-b 1.0): uninstall one"
    )


def test_plugin_text_reaches_summary_md_as_text():
    """Item 22: a plugin's exception (a case's error) and its package's name went into
    summary.md raw: HTML a Markdown viewer renders, escape sequences a terminal obeys."""
    from dockctl.report.summary import _md, _md_failed, controllers_line

    hostile = "<img src=x onerror=alert(1)>\x1b[2J\u202e"
    failed = {"id": "c0000", "outcome": "error", "reason": hostile, "values": "", "log": None}
    text = "\n".join(_md_failed([{**failed, "command": "dockctl run f.yaml"}], 1))
    assert "<img" not in text and "\x1b" not in text and "\u202e" not in text
    assert "&lt;img src=x onerror=alert(1)&gt;\\x1b[2J\\u202e" in text
    [line] = controllers_line({"controllers": {"evil": hostile}})
    assert _md(line) == "Controllers: evil (&lt;img src=x onerror=alert(1)&gt;\\x1b[2J\\u202e)."


def test_parameters_longer_than_the_core_s_record_are_refused_as_the_campaign_gives_them(
    monkeypatch,
):
    """Item 13: a tuple parameter within the record at its default validated at any length,
    then every case errored."""
    from pydantic import BaseModel

    from dockctl.campaign import controllers as registry

    class Wide(BaseModel):
        gains: tuple[float, ...] = (1.0, 2.0)

    wide = registry.Controller("wide", hooks="somewhere:Hooks", params=Wide)
    monkeypatch.setattr(registry, "controllers", lambda: {"wide": wide})
    assert registry.declaration_problem(wide) == ""  # its defaults fit
    assert registry.validated_params({"wide": {"gains": [0.5] * 128}})["wide"].gains[0] == 0.5
    with pytest.raises(ValueError, match=r"^wide: 129 numbers, at most 128 \(the core's record\)$"):
        registry.validated_params({"wide": {"gains": [0.5] * 129}})


def test_a_plugin_that_exits_at_import_is_named_and_the_others_stay(monkeypatch, tmp_path):
    """Item 5: sys.exit(0) in a plugin's declaration module made controllers, validate and
    run exit 0 having done nothing."""
    import types
    from importlib import metadata

    from dockctl.campaign import controllers as registry

    (tmp_path / "exiting_plugin.py").write_text("import sys\nsys.exit(0)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    ep = metadata.EntryPoint("exiting", "exiting_plugin:DECLARED", registry.GROUP)
    ep = ep._for(types.SimpleNamespace(name="exiting-plugin", version="0.1"))
    own = list(metadata.entry_points(group=registry.GROUP))
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: [*own, ep])
    registry.controllers.cache_clear()
    try:
        known = registry.controllers()
    finally:
        monkeypatch.undo()
        registry.controllers.cache_clear()
    assert known["exiting"].problem == "SystemExit: 0"
    assert not known["paper"].problem and not known["robust"].problem

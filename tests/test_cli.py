import json

import pytest
from commands import QUICK, cases, dockctl, write


def test_validate_five_mistakes_exits_2_with_five_lines(tmp_path):
    from test_campaign import FIVE_MISTAKES

    f = write(tmp_path, FIVE_MISTAKES)
    r = dockctl("validate", f)
    assert r.returncode == 2
    lines = r.stderr.splitlines()
    assert len(lines) == 5 and all(line.startswith(f"{f}:") for line in lines)
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_validate_ok(tmp_path):
    r = dockctl("validate", write(tmp_path, QUICK))
    assert r.returncode == 0
    assert r.stdout.strip().endswith("c.yaml: ok, 6 cases")


def test_jobs_do_not_change_a_single_byte_of_the_cases(tmp_path):
    f = write(tmp_path, QUICK)
    r1 = dockctl("run", "--no-report", f, "-o", tmp_path / "j1", "-j", 1, "--logs", "none")
    r2 = dockctl("run", "--no-report", f, "-o", tmp_path / "j2", "-j", 2, "--logs", "none")
    assert r1.returncode == r2.returncode == 0, r1.stderr + r2.stderr
    s1 = json.loads((tmp_path / "j1" / "summary.json").read_text())
    rows = cases(tmp_path / "j1")
    assert (tmp_path / "j1" / "cases.parquet").read_bytes() == (
        tmp_path / "j2" / "cases.parquet"
    ).read_bytes()
    assert len(rows) == 6 and s1["campaign"]["complete"]
    assert {c["outcome"] for c in rows} == {"timeout"}
    assert not (tmp_path / "j2" / "journal").exists()  # merged into the table


def test_run_writes_every_output_and_the_summary_adds_up(tmp_path):
    f = write(tmp_path, QUICK)
    out = tmp_path / "run"
    r = dockctl("run", "--no-report", f, "-o", out, "--logs", "none", "-j", 1)
    assert r.returncode == 0, r.stderr
    for name in ("campaign.yaml", "cases.parquet", "summary.json", "summary.md"):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["campaign"] == {
        "name": "quick",
        "file": str(f),
        "seed": 3,
        "dockctl_version": s["campaign"]["dockctl_version"],
        "controllers": {"paper": f"dockctl {s['campaign']['dockctl_version']}"},
        "case_count": 6,
        "complete": True,
    }
    agg = s["aggregate"]
    assert agg["cases"] == 6 and agg["succeeded"] == 0 and agg["outcomes"] == {"timeout": 6}
    assert set(agg["by_axis"]["start.x"]) == {"-0.3", "0.3"}
    assert s["table"] == "cases.parquet" and s["failed_total"] == 6
    assert s["failed_cases"] == cases(out)
    case = cases(out)[0]
    assert set(case["saturation"]) == {"tau_u", "tau_w", "tau_p", "tau_r"}
    assert case["params"]["start.x"] == -0.3 and -0.4 <= case["params"]["start.y"] <= 0.4
    r = dockctl("report", out, "--csv", tmp_path / "cases.csv")
    assert r.returncode == 0 and r.stdout.endswith(f"csv: {tmp_path / 'cases.csv'}\n")
    csv_lines = (tmp_path / "cases.csv").read_text().splitlines()
    assert len(csv_lines) == 7 and csv_lines[0].startswith("id,seed,success,outcome")
    assert "param.start.x" in csv_lines[0].split(",") and csv_lines[1].startswith("c0000_x-0.3,")
    # the resolved campaign is itself a valid campaign that expands to the same cases
    again = dockctl("cases", out / "campaign.yaml")
    first = dockctl("cases", f)
    assert again.returncode == 0 and again.stdout == first.stdout


def test_failing_expectation_exits_1_and_says_by_how_much(tmp_path):
    f = write(tmp_path, QUICK + "expect:\n  min_success_rate: 0.9\n")
    r = dockctl("run", "--no-report", f, "-o", tmp_path / "out", "--logs", "none")
    assert r.returncode == 1
    assert "expectation FAILED: success_rate = 0 should be at least 0.9 (off by 0.9)" in r.stdout


def test_smoke_campaign_docks(tmp_path):
    r = dockctl(
        "run", "--no-report", "scenarios/smoke.yaml", "-o", tmp_path / "smoke", "--logs", "none"
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4/4 succeeded" in r.stdout
    assert "expectation ok: p90_time_to_dock_s" in r.stdout


def test_non_empty_output_directory_is_refused_without_force(tmp_path):
    f = write(tmp_path, QUICK)
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    r = dockctl("run", f, "-o", out)
    assert r.returncode == 2
    assert r.stderr.strip() == f"{out}: not empty; use --force to write into it"
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


@pytest.mark.parametrize(
    "args, message",
    [
        (("run", "missing.yaml"), "missing.yaml: no such file"),
        (
            ("run", "scenarios/smoke.yaml", "--logs", "some"),
            "Invalid value for '--logs': 'some' is not one of 'all', 'failures', 'none'. "
            "(see dockctl run --help)",
        ),
        (
            ("run", "--seed", "-3", "scenarios/smoke.yaml"),
            "Invalid value for '--seed': -3 is not in 0 to 2^63-1 (see dockctl run --help)",
        ),
        (("run",), "run: name a campaign FILE (or an earlier run with --failed-from DIR)"),
        (("nope",), "No such command 'nope'. (see dockctl --help)"),
    ],
)
def test_bad_usage_exits_2_without_a_traceback(tmp_path, args, message):
    r = dockctl(*args, cwd=None)
    assert r.returncode == 2
    assert r.stderr.strip() == message
    assert "Traceback" not in r.stderr


@pytest.mark.slow
def test_report_rerenders_a_finished_run(tmp_path):
    f = write(tmp_path, QUICK)
    out = tmp_path / "run"
    assert dockctl("run", f, "-o", out, "--logs", "none").returncode == 0
    md = (out / "summary.md").read_text()
    (out / "summary.md").unlink()
    r = dockctl("report", out)
    assert r.returncode == 0 and "0/6 succeeded" in r.stdout
    assert not (out / "summary.md").exists()  # read-only unless asked
    r = dockctl("report", out / "summary.json", "--write")  # the file or its directory
    assert r.returncode == 0 and "0/6 succeeded" in r.stdout
    assert (out / "summary.md").read_text() == md


def test_cases_lists_ids_seeds_and_values(tmp_path):
    r = dockctl("cases", write(tmp_path, QUICK))
    lines = r.stdout.splitlines()
    assert lines[0] == "id\tseed\tstart.x\tstart.y"
    assert len(lines) == 7 and lines[1].startswith("c0000_x-0.3\t")

"""Bounded logs (--logs failures --max-logs N): the first N failed cases by index have a log,
whatever the order in which cases finish; the summary and the terminal say how many were left
out; resume writes the missing ones and gives the same rows. And a bounded summary.md."""

from __future__ import annotations

import json

import pytest
from commands import cases, dockctl, edited_table, write

from dockctl.report.table import Table

pytestmark = pytest.mark.slow  # campaigns of failures and their logs

# every case times out: a mission of 0.5 s cannot dock
FAILING = """\
name: allfail
base:
  time_limit_s: 0.5
monte_carlo:
  cases: {n}
  params:
    current.speed: {{dist: uniform, low: 0, high: 0.3}}
"""


def _run(tmp_path, name, n, *args):
    f = write(tmp_path, FAILING.format(n=n), f"{name}.yaml")
    out = tmp_path / name
    r = dockctl("run", f, "-o", out, "--no-report", *args)
    return r, out, json.loads((out / "summary.json").read_text())


def _logs(out) -> list[str]:
    return sorted(p.name for p in (out / "logs").glob("*.mcap"))


def test_the_first_n_failed_cases_by_index_have_a_log_at_any_worker_count(tmp_path):
    r, out, summary = _run(tmp_path, "two", 300, "--logs", "failures", "--max-logs", "5")
    assert r.returncode == 0  # no expectation to fail
    assert _logs(out) == [f"c{i:04d}.mcap" for i in range(5)]
    logged = [c["log"] for c in cases(out)]
    assert logged[:5] == [f"logs/c{i:04d}.mcap" for i in range(5)] and set(logged[5:]) == {None}
    assert (summary["campaign"]["max_logs"], summary["campaign"]["logs_left_out"]) == (5, 295)
    assert "logs: of the first 5 failed cases; 295 left out (--max-logs 5)\n" in r.stdout
    md = (out / "summary.md").read_text()
    assert "\nLogs: of the first 5 failed cases; 295 left out (--max-logs 5).\n" in md
    assert json.loads((out / "run.json").read_text())["max_logs"] == 5
    _run(tmp_path, "one", 300, "--logs", "failures", "--max-logs", "5", "-j", "1")
    assert (tmp_path / "one" / "cases.parquet").read_bytes() == (out / "cases.parquet").read_bytes()


def test_by_default_a_campaign_of_failures_keeps_100_logs_and_0_keeps_none(tmp_path):
    r, out, summary = _run(tmp_path, "many", 130)
    assert len(_logs(out)) == 100 and summary["campaign"]["logs_left_out"] == 30
    r, out, summary = _run(tmp_path, "none", 130, "--max-logs", "0")
    assert _logs(out) == [] and summary["campaign"]["logs_left_out"] == 130
    assert all(c["log"] is None for c in cases(out))


def test_a_run_interrupted_before_its_logs_resumes_to_the_same_rows_and_bytes(tmp_path):
    """A run whose cases all finished but whose logs were not written yet (the table holds
    only the unrecorded rows): resume writes the logs, the table and log bytes as
    uninterrupted."""
    f = write(tmp_path, FAILING.format(n=40), "c.yaml")
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert (
        dockctl(
            "run", "--no-report", f, "-o", whole, "--logs", "failures", "--max-logs", "3"
        ).returncode
        == 0
    )
    assert (
        dockctl(
            "run", "--no-report", f, "-o", cut, "--logs", "failures", "--max-logs", "3"
        ).returncode
        == 0
    )
    for k in range(3):  # the rows as they were before the logs were written
        edited_table(cut, k, log=None)
    for p in (cut / "logs").glob("*.mcap"):
        p.unlink()
    (cut / "tracks.jsonl").write_text("")
    refused = dockctl("run", "--no-report", f, "-o", cut, "--resume", "--max-logs", "4")
    assert (refused.returncode, refused.stderr) == (
        2,
        f"--max-logs: the run in {cut} was started with 3\n",
    )
    assert dockctl("run", "--no-report", f, "-o", cut, "--resume").returncode == 0
    assert (whole / "cases.parquet").read_bytes() == (cut / "cases.parquet").read_bytes()
    assert _logs(cut) == _logs(whole) == ["c0000.mcap", "c0001.mcap", "c0002.mcap"]
    for name in _logs(whole):
        assert (whole / "logs" / name).read_bytes() == (cut / "logs" / name).read_bytes()


def test_summary_md_lists_the_first_cases_and_says_how_many_more(tmp_path, monkeypatch):
    """summary.md's case table stops at CASES_SHOWN rows (1000; 100 here), saying how many
    more the table holds; a run within the bound lists all."""
    from dockctl.report import summary as md

    _, out, summary = _run(tmp_path, "many", 130, "--logs", "none")
    assert (out / "summary.md").read_text().count("\n| c0") == 130
    monkeypatch.setattr(md, "CASES_SHOWN", 100)
    text = md.to_markdown(summary, Table(out / "cases.parquet"), out, out / "campaign.yaml")
    assert text.count("\n| c0") == 100 and "| c0099 |" in text and "| c0100 |" not in text
    assert text.endswith("\nAnd 30 more cases (cases.parquet has every case).\n")

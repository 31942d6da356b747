"""JUnit XML of runs, as CI systems read it: a test per case and one per expectation."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any
from xml.etree import ElementTree as ET

from dockctl.report.table import Table
from dockctl.sim.row import CaseRow, failure_reason


def to_junit(runs: list[tuple[dict[str, Any], Table]]) -> str:
    """JUnit XML of one or more runs (summary and cases table), as CI systems read it: for
    each run one test case per case (failed with its reason) and one per expectation (failed
    with how far off it is)."""
    suites = ET.Element("testsuites", name=runs[0][0]["campaign"]["name"])
    for summary, table in runs:
        _junit_suites(suites, summary, table)
    ET.indent(suites)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suites, "unicode") + "\n"


def _rows(table: Table) -> Iterator[CaseRow]:
    for b in table.batches():
        yield from (r for _, r in table.layout.rows(b))


def _junit_suites(suites: Any, summary: dict[str, Any], table: Table) -> None:
    name = summary["campaign"]["name"]
    agg, expectations = summary["aggregate"], summary["expectations"]
    counts = {
        "cases": (agg["cases"], agg["cases"] - agg["succeeded"], _rows(table)),
        "expectations": (len(expectations), sum(not e["ok"] for e in expectations), expectations),
    }
    for suite_name, (n, n_failed, items) in counts.items():
        suite = ET.SubElement(
            suites,
            "testsuite",
            name=f"{name}.{suite_name}",
            tests=str(n),
            failures=str(n_failed),
            errors="0",
        )
        for x in items:
            bad = not (x["success"] if suite_name == "cases" else x["ok"])
            test = ET.SubElement(suite, "testcase", classname=f"{name}.{suite_name}")
            if suite_name == "cases":
                test.set("name", x["id"])
                test.set("time", f"{x['end_time_s'] or 0:.3f}")
                message = f"{x['outcome']}: {failure_reason(x)}" if bad else ""
            else:
                test.set("name", x["name"])
                message = x["reason"]
            if bad:
                ET.SubElement(
                    test, "failure", message=message, type=x.get("outcome", "expectation")
                )

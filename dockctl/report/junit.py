"""JUnit XML of runs, as CI systems read it: a test per case and one per expectation."""

from __future__ import annotations

from typing import Any
from xml.etree import ElementTree as ET

from dockctl.sim.row import failure_reason


def to_junit(summaries: list[dict[str, Any]]) -> str:
    """JUnit XML of one or more runs, as CI systems read it: for each run one test case per
    case (failed with its reason) and one per expectation (failed with how far off it is)."""
    suites = ET.Element("testsuites", name=summaries[0]["campaign"]["name"])
    for summary in summaries:
        _junit_suites(suites, summary)
    ET.indent(suites)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suites, "unicode") + "\n"


def _junit_suites(suites: Any, summary: dict[str, Any]) -> None:
    name = summary["campaign"]["name"]
    cases, expectations = summary["cases"], summary["expectations"]
    for suite_name, items in (("cases", cases), ("expectations", expectations)):
        failed = [not (x["success"] if suite_name == "cases" else x["ok"]) for x in items]
        suite = ET.SubElement(
            suites,
            "testsuite",
            name=f"{name}.{suite_name}",
            tests=str(len(items)),
            failures=str(sum(failed)),
            errors="0",
        )
        for x, bad in zip(items, failed, strict=True):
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

"""The summary of a run (its aggregate and expectations) and its files: summary.json and
summary.md, with the failed cases and the command that reruns each. Both stay bounded
whatever the campaign's size: every case is in the cases table (report.table)."""

from __future__ import annotations

import html
import json
import shlex
from pathlib import Path
from typing import Any

import numpy as np

from dockctl.campaign import Expect, MonteCarlo
from dockctl.errors import printable
from dockctl.fsutil import atomic_write_text
from dockctl.report import sequential
from dockctl.report.drivers import drivers_note, failure_drivers
from dockctl.report.metrics import Columns, aggregate, attempt_lines, by_axis, logs_lines
from dockctl.report.sobol import independent, interaction_lines, sobol_indices, sobol_note
from dockctl.report.sobol import table as sobol_table
from dockctl.report.table import Table
from dockctl.rundir import SUMMARY_JSON, SUMMARY_MD, TABLE
from dockctl.sim.row import failure_reason

SUMMARY_FILES = (SUMMARY_JSON, SUMMARY_MD)
FAILED_SHOWN = 20  # failed cases listed on the terminal and in summary.md
FAILED_KEPT = 1000  # failed cases in summary.json, the first by index (the table has all)
CASES_SHOWN = 1000  # cases in summary.md's table (the table has all)


DRIVERS_NOTE = (
    "D is the two-sample Kolmogorov-Smirnov distance between a drawn parameter's values in "
    "the failed and the successful cases (total variation for parameters drawn from a set): "
    "0 when they are alike, 1 when they do not overlap. Its 95% interval is a bootstrap "
    "over the cases. Chance 95% is the largest D over all the drawn parameters that 95% of "
    "random relabellings of which cases failed stay below, so a D under it is what the "
    "strongest of that many parameters with no effect would show; p is the family-wise "
    "adjusted p-value (Westfall and Young), and a parameter explains failures when p <= 0.05."
)


# Expect field, reported name, (aggregate key, statistic), a minimum (not a maximum)?, unit
_LIMITS = (
    ("min_success_rate", "success_rate", ("success_rate", None), True, ""),
    ("max_p90_time_to_dock_s", "p90_time_to_dock_s", ("time_to_dock_s", "p90"), False, " s"),
    ("max_mean_time_to_dock_s", "mean_time_to_dock_s", ("time_to_dock_s", "mean"), False, " s"),
    ("min_success_rate_ci95_low", "success_rate_ci95_low", ("success_rate_ci95", 0), True, ""),
    ("max_landing_offset_m", "max_landing_offset_m", ("landing_offset_m", "max"), False, " m"),
    ("max_p99_landing_offset_m", "p99_landing_offset_m", ("landing_offset_m", "p99"), False, " m"),
    (
        "max_saturated_fraction_p95",
        "p95_worst_saturated_fraction",
        ("saturated_fraction_worst", "p95"),
        False,
        "",
    ),
)


def check_expectations(expect: Expect | None, agg: dict[str, Any]) -> list[dict[str, Any]]:
    """Each expectation with its measured value, ok and a reason that says by how much."""
    if expect is None:
        return []
    out = []

    def add(
        name: str, limit: float, actual: float | None, at_least: bool, unit: str = "", none=""
    ) -> None:
        if actual is None:
            none = none or ("no case finished" if not agg["cases"] else "no case docked")
            ok, reason = False, f"{name}: no value to compare ({none})"
        else:
            ok = actual >= limit if at_least else actual <= limit
            rel = "at least" if at_least else "at most"
            if ok:
                reason = f"{name} = {actual:.4g}{unit}, {rel} {limit:g}{unit}"
            else:
                reason = (
                    f"{name} = {actual:.4g}{unit} should be {rel} {limit:g}{unit} "
                    f"(off by {abs(actual - limit):.4g}{unit})"
                )
        out.append(
            {"name": name, "limit": limit, "actual": actual, "ok": bool(ok), "reason": reason}
        )

    for field, name, (key, stat), at_least, unit in _LIMITS:
        limit = getattr(expect, field)
        if limit is None:
            continue
        actual = agg[key] if stat is None else agg[key][stat]
        if field == "min_success_rate" and "until" in agg:  # the rate shown, not the estimate
            name, actual = "success_rate_lower_bound", agg["until"]["lower_bound"]
        add(name, limit, actual, at_least, unit)
    for a, limit in (expect.max_saturated_fraction or {}).items():
        sat = agg["saturation"].get(a)
        none = "" if sat else f"no case has {a}: its propulsion has fewer thrusters or none"
        add(f"{a}_saturated_fraction", limit, sat and sat["max_fraction"], False, none=none)
    for outcome, limit in (expect.max_outcome_count or {}).items():
        add(f"{outcome}_cases", limit, agg["outcomes"].get(outcome, 0), False)
    return out


def build_summary(
    meta: dict[str, Any],
    table: Table,
    axes: list[str],
    expect: Expect | None,
    mc: MonteCarlo | None = None,
    sobol: list[str] = (),
) -> dict[str, Any]:
    """The summary of a run's cases table: the aggregate (by swept axis too), the failure
    drivers among the drawn parameters (of Saltelli's design, its independent rows), the
    expectations judged, the first FAILED_KEPT failed cases, and the Sobol indices of the
    metrics sobol names."""
    c = Columns(table)
    agg = aggregate(c)
    agg["by_axis"] = by_axis(c, axes)
    if mc is not None and mc.until is not None:
        _until(agg, c, mc)
    drawn = list(mc.params) if mc else []
    design = mc is not None and mc.sampler == "saltelli"
    ranked = c.where(independent(c, mc)) if design else c
    agg["drivers"] = failure_drivers(ranked, drawn)
    if note := drivers_note(ranked, drawn):
        agg["drivers_note"] = note
    failed = np.flatnonzero(~c["success"])
    out = {
        "campaign": meta,
        "aggregate": agg,
        "expectations": check_expectations(expect, agg),
        "table": TABLE,
        "failed_total": len(failed),
        "failed_cases": [r for _, r in table.rows(failed[:FAILED_KEPT])],
    }
    if sobol:
        out["sobol"] = sobol_indices(c, mc, list(sobol))
    return out


def _until(agg: dict[str, Any], c: Columns, mc: MonteCarlo) -> None:
    """A run that stops when its answer is known: its verdict on the cases in order from the
    first (those of an interrupted run up to the first missing), and the success rate's
    interval the always-valid one (a Wilson interval does not hold when the number of cases
    depends on what they showed)."""
    index, success = c["index"], c["success"]
    in_order = index == np.arange(len(index))
    prefix = len(index) if in_order.all() else int(np.argmin(in_order))
    agg["until"] = sequential.verdict(success[:prefix], mc.until, mc.cases)
    k = int(np.count_nonzero(success))
    agg["success_rate_ci95"] = list(sequential.interval(k, len(success) - k, 0.95))
    agg["success_rate_ci95_kind"] = "always-valid (confidence sequence)"


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _md(text: str) -> str:
    """Text from a plugin or a file, as Markdown shows it: its control characters escaped
    (errors.printable) and its HTML as text (a Markdown viewer would render it)."""
    return html.escape(printable(text), quote=False)


def _md_table(headers: list[str], rows: list[list[Any]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    return lines + ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]


CASE_COLUMNS = (
    ("id", "id"),
    ("outcome", "outcome"),
    ("time to dock [s]", "time_to_dock_s"),
    ("switch [s]", "switch_time_s"),
    ("landing offset [m]", "landing_offset_m"),
    ("touchdown speed [m/s]", "touchdown_speed_mps"),
    ("max roll [rad]", "max_roll_rad"),
    ("max pitch [rad]", "max_pitch_rad"),
    ("energy [J]", "energy_j"),
    ("descents", "attempts"),
)


def failed_cases(summary: dict[str, Any], run_dir: Path, rerun_file: Path) -> list[dict[str, Any]]:
    """The failed cases with what a user needs to act: values, reason, log, the command that
    reruns the case alone from rerun_file (the run's resolved campaign, so that its seed and
    overrides hold)."""
    out = []
    for r in summary["failed_cases"]:
        rerun = ["dockctl", "run", str(rerun_file), "--only", r["id"].split("_")[0]]
        out.append(
            {
                "id": r["id"],
                "values": ", ".join(f"{p}={_fmt(v, 6)}" for p, v in r["params"].items()),
                "outcome": r["outcome"],
                "reason": failure_reason(r),
                "log": str(run_dir / r["log"]) if r["log"] else None,
                "command": shlex.join(rerun),
            }
        )
    return out


def controllers_line(c: dict[str, Any]) -> list[str]:
    """The controllers flown, when one is a plugin's (the built-in two are dockctl's own)."""
    flown = c.get("controllers") or {}
    if all(v.startswith("dockctl ") for v in flown.values()):
        return []
    return ["Controllers: " + ", ".join(f"{k} ({v})" for k, v in flown.items()) + "."]


def _headline(agg: dict[str, Any]) -> list[str]:
    """The campaign's success, time to dock and energy, as a one-row table."""
    lo, hi = agg["success_rate_ci95"]
    spread = [
        " / ".join(_fmt(agg[key][q]) for q in ("p50", "p90", "max"))
        for key in ("time_to_dock_s", "energy_j")
    ]
    spread.append(" / ".join(_fmt(agg["margin"][q]) for q in ("min", "p5", "p50")))
    return _md_table(
        [
            "cases",
            "succeeded",
            "success rate",
            "95% CI",
            "time to dock p50 / p90 / max [s]",
            "energy p50 / p90 / max [J]",
            "least margin min / p5 / p50",
        ],
        [
            [
                agg["cases"],
                agg["succeeded"],
                agg["success_rate"],
                f"{_fmt(lo)} - {_fmt(hi)}",
                *spread,
            ]
        ],
    )


def to_markdown(summary: dict[str, Any], table: Table, run_dir: Path, rerun_file: Path) -> str:
    c, agg = summary["campaign"], summary["aggregate"]
    state = "Complete" if c["complete"] else "INCOMPLETE"
    lines = [
        f"# {c['name']}",
        "",
        f"{state} run of `{c['file']}`: {agg['cases']} of {c['case_count']} cases, "
        f"seed {c['seed']}, dockctl {c['dockctl_version']}.",
        *map(_md, controllers_line(c)),
        "",
        *_headline(agg),
        *(["", *sequential.lines(agg["until"])] if "until" in agg else []),
        "",
        "Outcomes: " + ", ".join(f"{k} {v}" for k, v in agg["outcomes"].items()),
        *(f"\n{line}." for line in attempt_lines(agg)),
        *(f"\n{line.capitalize()}." for line in logs_lines(c)),
        "",
        *_md_table(
            ["actuator", "mean saturated fraction", "max fraction", "cases saturated", "max peak"],
            [
                [
                    a,
                    s["mean_fraction"],
                    s["max_fraction"],
                    s["cases_saturated"],
                    s["max_peak_command"],
                ]
                for a, s in agg["saturation"].items()
            ],
        ),
    ]
    for path, groups in agg["by_axis"].items():
        rows = [
            [v, g["cases"], g["success_rate"], g["time_to_dock_s"]["p90"]]
            for v, g in groups.items()
        ]
        lines += ["", f"## By {path}", ""]
        lines += _md_table(["value", "cases", "success rate", "time to dock p90 [s]"], rows)
    if summary["expectations"]:
        lines += ["", "## Expectations", ""]
        lines += [
            f"- {'ok' if e['ok'] else 'FAILED'}: {e['reason']}" for e in summary["expectations"]
        ]
    agg = summary["aggregate"]
    lines += _md_drivers(agg.get("drivers") or [], agg.get("drivers_note", ""))
    lines += _md_sobol(summary.get("sobol"))
    lines += _md_failed(failed_cases(summary, run_dir, rerun_file), summary["failed_total"])
    shown = [r for _, r in table.rows(np.arange(min(len(table), CASES_SHOWN)))]
    lines += ["", "## Cases", ""]
    lines += _md_table(
        [h for h, _ in CASE_COLUMNS], [[r[k] for _, k in CASE_COLUMNS] for r in shown]
    )
    if len(table) > CASES_SHOWN:  # so that the file stays one a person opens
        lines += ["", f"And {len(table) - CASES_SHOWN} more cases ({TABLE} has every case)."]
    return "\n".join(lines) + "\n"


def _md_drivers(drivers: list[dict[str, Any]], note: str = "") -> list[str]:
    if note:
        return ["", "## Failure drivers", "", f"Not ranked: {note}."]
    if not drivers:
        return []
    rows = [
        [d["param"], d["measure"], d["distance"], f"{_fmt(d['ci95'][0])} - {_fmt(d['ci95'][1])}"]
        + [d["chance95"], d["p_adjusted"], explains(d)]
        for d in drivers
    ]
    header = ["parameter", "measure", "D", "95% CI", "chance 95%", "p", ""]
    return ["", "## Failure drivers", "", DRIVERS_NOTE, "", *_md_table(header, rows)]


def explains(d: dict[str, Any]) -> str:
    """The verdict on one driver, at 5% for the family of drawn parameters."""
    return "explains failures" if d["p_adjusted"] <= 0.05 else "within chance"


def _md_sobol(sobol: dict[str, Any] | None) -> list[str]:
    if sobol is None:
        return []
    lines = ["", "## Sobol indices", "", sobol_note(sobol)]
    for metric, entry in sobol["metrics"].items():
        lines += ["", f"### {metric}", ""]
        if "why_none" in entry:
            lines.append(f"None: {entry['why_none']}.")
            continue
        lines += _md_table(*sobol_table(entry))
        lines += [f"\n- {line}." for line in interaction_lines(metric, entry)]
    return lines


def _md_failed(failed: list[dict[str, Any]], total: int) -> list[str]:
    """The first FAILED_SHOWN failed cases with reason, log and rerun command."""
    if not failed:
        return []
    lines = ["", f"## Failed cases ({total})", ""]
    for f in failed[:FAILED_SHOWN]:
        why, values = _md(f["reason"]), _md(f["values"] or "base")
        lines.append(f"- `{f['id']}` {f['outcome']}: {why} ({values})")
        if f["log"]:
            lines.append(f"  log `{f['log']}`")
        lines.append(f"  rerun `{f['command']}`")
    if total > FAILED_SHOWN:
        lines.append(f"- and {total - FAILED_SHOWN} more ({TABLE} has every case)")
    return lines


def write_summary(out_dir: Path, summary: dict[str, Any], table: Table, rerun_file: Path) -> None:
    """Write the two summary files, each atomically; failed cases rerun from rerun_file."""
    atomic_write_text(out_dir / SUMMARY_JSON, json.dumps(summary, indent=1, allow_nan=False) + "\n")
    atomic_write_text(out_dir / SUMMARY_MD, to_markdown(summary, table, out_dir, rerun_file))

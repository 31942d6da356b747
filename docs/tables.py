"""The guide's measured tables, from the campaigns behind them (`make tables`).

    .venv/bin/python docs/tables.py [--write] [-j N]

Runs at_sea.yaml, moving_sea.yaml, rough_sea.yaml and harsh_sea.yaml with their own seeds and
three others (the last three under the paper's laws too) and on seeds nobody tuned on,
current_limit.yaml, monte_carlo.yaml under both controller variants and paper_vs_robust.yaml
(the at-sea draws under both, then `dockctl compare` of its two variants case by case),
prints the tables in Markdown and, with --write, records them in docs/tables.md, one block
under each `<!-- name -->` line (--only NAME: that block alone, the others kept); the guide's
pages quote every block verbatim (tests/test_layout.py checks that it does). About twelve
minutes on two cores.
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import tempfile
from collections import Counter, defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dockctl.report import compare
from dockctl.report.metrics import wilson_interval
from dockctl.report.table import rows_of

ROOT = Path(__file__).resolve().parent.parent
RECORDED = ROOT / "docs" / "tables.md"
SEEDS = (2025, 1, 2, 3)  # at_sea.yaml's own, then three others
MOVING_SEA_SEEDS = (2024, 1, 2, 3)  # moving_sea.yaml's own, then three others
ROUGH_SEA_SEEDS = (2025, 1, 2, 3)  # rough_sea.yaml's own, then three others
HARSH_SEA_SEEDS = (2026, 1, 2, 3)  # harsh_sea.yaml's own, then three others
UNTUNED_SEEDS = (31, 32, 33, 34)  # no campaign's gains were tried on these
# Docked of 1000 a seed on UNTUNED_SEEDS, measured with dockctl at b7a22f0: the filter
# driven by the thrust delivered and tuned to each case's noise, step 1 seeing by geometry,
# the lost clock at the frame rate, and the judge of a vertical speed and 0.25 m.
BEFORE = {
    "at_sea.yaml": (997, 999, 999, 994),
    "moving_sea.yaml": (997, 997, 994, 996),
    "rough_sea.yaml": (995, 989, 995, 991),
}
AXES = ("tau_u", "tau_w", "tau_p", "tau_r")
HEADER = (
    "| campaign | variant | docked (95% CI) | outcomes | p90 time to dock [s] "
    "| landing offset p50 / p99 [mm] "
    "| max saturated fraction tau_u / tau_w / tau_p / tau_r [%] |"
)


def _run(file: str, out: Path, jobs: int, *sets: str) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "dockctl", "run", str(ROOT / "scenarios" / file), "-o", str(out)]
    cmd += ["--logs", "none", "--no-report", "-q", "-j", str(jobs)]
    for s in sets:
        cmd += ["--set", s]
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    subprocess.run(cmd, check=False, **quiet)  # exit 1 is an expectation that failed
    summary = json.loads((out / "summary.json").read_text())
    return {**summary, "cases": rows_of(out)}  # every row, from the cases table


def _row(campaign: str, variant: str, agg: dict[str, Any]) -> str:
    lo, hi = agg["success_rate_ci95"]
    outcomes = _outcomes(agg)
    off = agg["landing_offset_m"]
    sat = " / ".join(f"{100 * agg['saturation'][a]['max_fraction']:.1f}" for a in AXES)
    return (
        f"| {campaign} | {variant} | {100 * agg['success_rate']:.1f}% "
        f"({100 * lo:.1f}-{100 * hi:.1f}) | {outcomes} | {agg['time_to_dock_s']['p90']:.1f} "
        f"| {1000 * off['p50']:.1f} / {1000 * off['p99']:.1f} | {sat} |"
    )


def _tumbles(rows: list[dict[str, Any]]) -> str:
    """How the paper's laws fail on monte_carlo.yaml: tumbles in step 1 (pitch over before
    the switch) and near touchdown (roll), and tilted landings."""
    tumbled = [r for r in rows if r["outcome"] == "tumbled"]
    pitch = sum(r["switch_time_s"] is None for r in tumbled)
    tilted = sum(r["outcome"] == "tilted_landing" for r in rows)
    return (
        f"Under the paper's laws, {len(tumbled)} cases of monte_carlo.yaml tumble: {pitch} "
        f"pitch over in step 1 and {len(tumbled) - pitch} roll past the envelope in step 2; "
        f"{tilted} land tilted."
    )


def _outcomes(agg: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in agg["outcomes"].items())


def at_sea_by_seed(tmp: Path, jobs: int) -> str:
    """at_sea.yaml's bars under other seeds: the robustness claim holds for the campaign."""
    lines = [
        "| seed | docked (95% CI low) | outcomes | p90 time to dock [s] "
        "| landing offset p50 / p99 [mm] | max roll p99 [rad] |",
        "|---|---|---|---|---|---|",
    ]
    for seed in SEEDS:
        summary = _run("at_sea.yaml", tmp / f"at_sea_{seed}", jobs, f"seed={seed}")
        agg, off = summary["aggregate"], summary["aggregate"]["landing_offset_m"]
        rolls = sorted(r["max_roll_rad"] for r in summary["cases"])
        lines.append(
            f"| {seed} | {100 * agg['success_rate']:.1f}% "
            f"({100 * agg['success_rate_ci95'][0]:.1f}) | {_outcomes(agg)} "
            f"| {agg['time_to_dock_s']['p90']:.1f} "
            f"| {1000 * off['p50']:.1f} / {1000 * off['p99']:.1f} "
            f"| {rolls[int(0.99 * (len(rolls) - 1))]:.3f} |"
        )
    return "\n".join(lines) + "\n"


def by_seed_and_variant(file: str, seeds: tuple[int, ...]) -> Callable[[Path, int], str]:
    """The campaign under the robust variant with its own seed and three others, and under
    the paper's laws with its own: docked in all and on the first descent (R11)."""

    def table(tmp: Path, jobs: int) -> str:
        lines = [
            "| seed | variant | docked (95% CI low) | on the first descent | outcomes "
            "| p90 time to dock [s] | landing offset p50 / p99 [mm] "
            "| max saturated fraction, thrusters 1-4 [%] |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for seed, variant in [(s, "robust") for s in seeds] + [(seeds[0], "paper")]:
            out = tmp / f"{file}_{seed}_{variant}"
            sets = (f"seed={seed}", f"control.variant={variant}")
            agg = _run(file, out, jobs, *sets)["aggregate"]
            off, ttd = agg["landing_offset_m"], agg["time_to_dock_s"]
            first = agg["docked_by_attempt"].get("1", 0) / agg["cases"]
            thrusters = [s["max_fraction"] for a, s in agg["saturation"].items() if a not in AXES]
            lines.append(
                f"| {seed} | {variant} | {100 * agg['success_rate']:.1f}% "
                f"({100 * agg['success_rate_ci95'][0]:.1f}) | {100 * first:.1f}% "
                f"| {_outcomes(agg)} | {_mm_or_dash(ttd['p90'], 1)} "
                f"| {_mm_or_dash(off['p50'], 1000)} / {_mm_or_dash(off['p99'], 1000)} "
                f"| {' / '.join(f'{100 * f:.1f}' for f in thrusters)} |"
            )
        return "\n".join(lines) + "\n"

    return table


def honest_judge(tmp: Path, jobs: int) -> str:
    """Every at-sea campaign on seeds nobody tuned on: before the oracles went and the judge
    became a platform's (BEFORE, as recorded), and as shipped."""
    lines = [
        "| campaign | before: docked by seed (pooled) | as shipped: docked by seed "
        "| pooled (95% CI) | outcomes, pooled |",
        "|---|---|---|---|---|",
    ]
    for file, before in BEFORE.items():
        docked, outcomes, n = [], Counter(), 0
        for seed in UNTUNED_SEEDS:
            agg = _run(file, tmp / f"{file}_honest_{seed}", jobs, f"seed={seed}")["aggregate"]
            docked.append(agg["succeeded"])
            outcomes.update(agg["outcomes"])
            n += agg["cases"]
        lo, hi = wilson_interval(sum(docked), n)
        lines.append(
            f"| {file} | {' / '.join(map(str, before))} ({100 * sum(before) / n:.2f}%) "
            f"| {' / '.join(map(str, docked))} | {100 * sum(docked) / n:.2f}% "
            f"({100 * lo:.1f}-{100 * hi:.1f}) | {_outcomes({'outcomes': outcomes})} |"
        )
    return "\n".join(lines) + "\n"


def _mm_or_dash(v: float | None, scale: float) -> str:
    return "-" if v is None else f"{scale * v:.1f}"


def current_limit(tmp: Path, jobs: int) -> str:
    """current_limit.yaml: success by current speed, where it falls below 99% and 50%, and
    by direction at the first speed below 99%."""
    rows = _run("current_limit.yaml", tmp / "current_limit", jobs)["cases"]
    by_speed: dict[float, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        by_speed[r["params"]["current.speed"]].append(r)
    lines = ["| current speed [m/s] | docked | outcomes |", "|---|---|---|"]
    rate = {}
    for v, rs in sorted(by_speed.items()):
        rate[v] = sum(r["success"] for r in rs) / len(rs)
        outcomes = ", ".join(f"{k} {n}" for k, n in Counter(r["outcome"] for r in rs).items())
        lines.append(f"| {v:g} | {100 * rate[v]:.1f}% of {len(rs)} | {outcomes} |")
    speeds = sorted(rate)
    text = "\n".join(lines) + "\n\n"
    for bar in (0.99, 0.5):
        below = next((v for v in speeds if rate[v] < bar), None)
        if below is None:
            text += f"Success stays at or above {100 * bar:g}% up to {speeds[-1]:g} m/s. "
            continue
        last = max((v for v in speeds if v < below), default=0.0)
        text += f"Success falls below {100 * bar:g}% between {last:g} and {below:g} m/s. "
    first = next((v for v in speeds if rate[v] < 0.99), None)
    if first is not None:
        ok: Counter[float] = Counter()
        n: Counter[float] = Counter()
        for r in by_speed[first]:
            n[r["params"]["current.direction_deg"]] += 1
            ok[r["params"]["current.direction_deg"]] += r["success"]
        text += f"At {first:g} m/s, docked by `direction_deg`: " + ", ".join(
            f"{d:g}: {ok[d]} of {n[d]}" for d in n
        )
        text += "."
    return text.rstrip() + "\n"


def paper_against_robust(tmp: Path, jobs: int) -> str:
    paper = _run("monte_carlo.yaml", tmp / "paper", jobs)
    robust = _run("monte_carlo.yaml", tmp / "robust", jobs, "control.variant=robust")
    at_sea = _run("paper_vs_robust.yaml", tmp / "at_sea", jobs)
    by_variant = at_sea["aggregate"]["by_axis"]["control.variant"]
    lines = [HEADER, "|---|---|---|---|---|---|---|"]
    lines.append(_row("monte_carlo.yaml", "paper", paper["aggregate"]))
    lines.append(_row("monte_carlo.yaml", "robust", robust["aggregate"]))
    for variant in ("paper", "robust"):
        lines.append(_row("at_sea.yaml draws", variant, by_variant[variant]))
    return "\n".join(lines) + "\n\n" + _tumbles(paper["cases"]) + "\n"


def _grid_crossing(rates: dict[float, float], level: float) -> float | None:
    """Where a grid's success rates (by speed) first fall below level, interpolated."""
    speeds = sorted(rates)
    for v0, v1 in itertools.pairwise(speeds):
        r0, r1 = rates[v0], rates[v1]
        if r0 >= level > r1:
            return v0 + (v1 - v0) * (r0 - level) / (r0 - r1)
    return None


def current_limit_found(tmp: Path, jobs: int) -> str:
    """`dockctl boundary current_limit.yaml --axis current.speed` beside the grid's crossings
    (interpolated between its speeds), by direction."""
    grid = tmp / "current_limit"
    if not (grid / "cases.parquet").exists():  # run by the block before, unless --only
        _run("current_limit.yaml", grid, jobs)
    cmd = [
        sys.executable,
        "-m",
        "dockctl",
        "boundary",
        str(ROOT / "scenarios" / "current_limit.yaml"),
    ]
    cmd += ["--axis", "current.speed", "--json", "-j", str(jobs)]
    doc = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    by = defaultdict(lambda: defaultdict(list))
    for r in rows_of(grid):
        by[r["params"]["current.direction_deg"]][r["params"]["current.speed"]].append(r["success"])
    lines = [
        "| direction [deg] | p 0.9: found (95% CI) | grid | p 0.5: found (95% CI) | grid | runs |",
        "|---|---|---|---|---|---|",
    ]
    inside = 0
    for point in doc["points"]:
        d = point["at"]["current.direction_deg"]
        rates = {v: sum(s) / len(s) for v, s in by[d].items()}
        cells = []
        for c in sorted(point["crossings"], key=lambda c: -c["level"]):
            g = _grid_crossing(rates, c["level"])
            lo, hi = c["ci95"]
            held = c["beyond"] == "above" if g is None else lo <= g <= hi
            inside += held
            found = (
                "above 0.8" if c["beyond"] == "above" else f"{c['value']:.3f} ({lo:.3f}-{hi:.3f})"
            )
            cells += [found, "above 0.8" if g is None else f"{g:.3f}"]
        lines.append(f"| {d:g} | " + " | ".join(cells) + f" | {point['runs']} |")
    n = 2 * len(doc["points"])
    lines += [
        "",
        f"{doc['runs']} runs against the grid's {doc['grid_runs']}; the grid's crossing (its "
        f"success rates interpolated between speeds) is inside the interval found in {inside} "
        f"of {n}.",
    ]
    return "\n".join(lines) + "\n"


def case_by_case(tmp: Path, jobs: int) -> str:
    """`dockctl compare DIR --axis control.variant` of paper_vs_robust.yaml, as Markdown."""
    if not (tmp / "at_sea" / "cases.parquet").exists():  # run by the block before, unless --only
        _run("paper_vs_robust.yaml", tmp / "at_sea", jobs)
    cmd = [sys.executable, "-m", "dockctl", "compare", str(tmp / "at_sea")]
    cmd += ["--axis", "control.variant", "--json"]
    doc = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    s, a, b = doc["success"], doc["a"], doc["b"]
    lo, hi = s["ci95"]
    lines = [
        "| A | B | pairs | docked A | docked B | B - A [points] (95% CI) "
        "| docked under B only / A only | exact McNemar p |",
        "|---|---|---|---|---|---|---|---|",
        f"| {a['label']} | {b['label']} | {a['cases']} | {100 * a['success_rate']:.1f}% "
        f"| {100 * b['success_rate']:.1f}% | {100 * s['difference']:+.1f} "
        f"({100 * lo:+.1f} to {100 * hi:+.1f}) | {s['only_b']} / {s['only_a']} "
        f"| {s['p_value']:.3g} |",
        "",
    ]
    for head, rows in (compare.transition_table(doc), compare.metric_table(doc)):
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        lines.append("")
    return "\n".join(lines)


WAVY_SEA_SEEDS = (2049, 1, 2, 3)  # wavy_sea.yaml's own, then three others


def wavy_sea(tmp: Path, jobs: int) -> str:
    """wavy_sea.yaml by seed: docked in all, and where the bar is set (sea states up to 3
    at sites 15 m deep or more), with its Wilson interval and the tumbles."""
    lines = [
        "| seed | docked, all | docked, sea state <= 3 at >= 15 m (95% CI) | outcomes there |",
        "|---|---|---|---|",
    ]
    for seed in WAVY_SEA_SEEDS:
        rows = _run("wavy_sea.yaml", tmp / f"wavy_{seed}", jobs, f"seed={seed}")["cases"]
        bar = [
            r
            for r in rows
            if r["params"]["waves.sea_state"] <= 3 and r["params"]["site.depth_m"] >= 15
        ]
        k = sum(r["success"] for r in bar)
        lo, hi = wilson_interval(k, len(bar))
        outcomes = ", ".join(f"{o} {n}" for o, n in Counter(r["outcome"] for r in bar).items())
        docked = sum(r["success"] for r in rows)
        lines.append(
            f"| {seed} | {docked} of {len(rows)} | {k} of {len(bar)}, {100 * k / len(bar):.1f}% "
            f"({100 * lo:.1f}-{100 * hi:.1f}%) | {outcomes} |"
        )
    return "\n".join(lines) + "\n"


def docking_window(tmp: Path, jobs: int) -> str:
    """docking_window.yaml: success with its Wilson 95% interval in each cell of sea state by
    site depth, and by depth the sea state where it falls below 90% and 50%."""
    rows = _run("docking_window.yaml", tmp / "window", jobs)["cases"]
    cells: dict[tuple[int, float], list[bool]] = defaultdict(list)
    for r in rows:
        cells[r["params"]["waves.sea_state"], r["params"]["site.depth_m"]].append(r["success"])
    states = sorted({s for s, _ in cells})
    depths = sorted({d for _, d in cells})
    lines = ["| sea state | " + " | ".join(f"{d:g} m" for d in depths) + " |"]
    lines.append("|---|" + "---|" * len(depths))
    rate = {key: sum(v) / len(v) for key, v in cells.items()}
    for s in states:
        row = []
        for d in depths:
            v = cells[s, d]
            lo, hi = wilson_interval(sum(v), len(v))
            row.append(f"{100 * rate[s, d]:.0f}% ({100 * lo:.0f}-{100 * hi:.0f})")
        lines.append(f"| {s} | " + " | ".join(row) + " |")
    text = "\n".join(lines) + "\n\n"
    for bar in (0.9, 0.5):
        first = [next((s for s in states if rate[s, d] < bar), None) for d in depths]
        text += f"Below {100 * bar:g}% from sea state: " + ", ".join(
            f"{d:g} m: {'none' if s is None else s}" for d, s in zip(depths, first, strict=True)
        )
        text += ". "
    return text.rstrip() + "\n"


TABLES = {
    "at_sea.yaml by seed": at_sea_by_seed,
    "current_limit.yaml": current_limit,
    "current limit, found adaptively": current_limit_found,
    "moving_sea.yaml": by_seed_and_variant("moving_sea.yaml", MOVING_SEA_SEEDS),
    "rough_sea.yaml": by_seed_and_variant("rough_sea.yaml", ROUGH_SEA_SEEDS),
    "harsh_sea.yaml": by_seed_and_variant("harsh_sea.yaml", HARSH_SEA_SEEDS),
    "at sea, judged as a platform would": honest_judge,
    "paper against robust": paper_against_robust,
    "paper against robust, case by case": case_by_case,
    "wavy_sea.yaml": wavy_sea,
    "docking window": docking_window,
}


def tables(jobs: int, only: list[str]) -> str:
    """Every block (or those of only, the others as recorded), in TABLES' order."""
    recorded = blocks(RECORDED.read_text()) if only else {}
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, table in TABLES.items():
            body = table(Path(tmp), jobs) if not only or name in only else recorded[name]
            out.append(f"<!-- {name} -->\n" + body)
    return "\n".join(out)


def blocks(text: str) -> dict[str, str]:
    """The recorded blocks by name, each without its `<!-- name -->` line."""
    out = {}
    for part in text.split("<!-- ")[1:]:
        name, _, body = part.partition(" -->\n")
        out[name] = body.rstrip("\n") + "\n"
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"record them in {RECORDED.name}")
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--only", action="append", default=[], choices=list(TABLES), metavar="NAME")
    args = ap.parse_args()
    text = tables(args.jobs, args.only)
    print(text, end="")
    if args.write:
        RECORDED.write_text(text)


if __name__ == "__main__":
    main()

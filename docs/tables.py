"""The README's measured tables, from the campaigns behind them (`make tables`).

    .venv/bin/python docs/tables.py [--write] [-j N]

Runs monte_carlo.yaml under both controller variants and paper_vs_robust.yaml (the at-sea
draws under both), prints the tables in Markdown and, with --write, records them in
docs/tables.md, which the README quotes verbatim (tests/test_layout.py checks that it does).
About a minute on two cores.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RECORDED = ROOT / "docs" / "tables.md"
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
    return json.loads((out / "summary.json").read_text())


def _row(campaign: str, variant: str, agg: dict[str, Any]) -> str:
    lo, hi = agg["success_rate_ci95"]
    outcomes = ", ".join(f"{k} {v}" for k, v in agg["outcomes"].items())
    off = agg["landing_offset_m"]
    sat = " / ".join(f"{100 * s['max_fraction']:.1f}" for s in agg["saturation"].values())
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


def tables(jobs: int) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        paper = _run("monte_carlo.yaml", Path(tmp) / "paper", jobs)
        robust = _run("monte_carlo.yaml", Path(tmp) / "robust", jobs, "control.variant=robust")
        at_sea = _run("paper_vs_robust.yaml", Path(tmp) / "at_sea", jobs)
    by_variant = at_sea["aggregate"]["by_axis"]["control.variant"]
    lines = [HEADER, "|---|---|---|---|---|---|---|"]
    lines.append(_row("monte_carlo.yaml", "paper", paper["aggregate"]))
    lines.append(_row("monte_carlo.yaml", "robust", robust["aggregate"]))
    for variant in ("paper", "robust"):
        lines.append(_row("at_sea.yaml draws", variant, by_variant[variant]))
    return "\n".join(lines) + "\n\n" + _tumbles(paper["cases"]) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"record them in {RECORDED.name}")
    ap.add_argument("-j", "--jobs", type=int, default=2)
    args = ap.parse_args()
    text = tables(args.jobs)
    print(text, end="")
    if args.write:
        RECORDED.write_text(text)


if __name__ == "__main__":
    main()

"""dockctl command line: the only place that prints for users and picks exit codes.

Exit codes: 0 all expectations met (or none given), 1 an expectation failed, 2 bad input or
usage, 3 an internal error (or a case ended in error), 130 interrupted.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer
import yaml
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dockctl import __version__, mcaplog
from dockctl import campaign as campaign_mod
from dockctl.errors import DockctlError, LogError, ScenarioError
from dockctl.executor import LOG_MODES, Plan, default_jobs, execute
from dockctl.fsutil import atomic_write_text
from dockctl.report import build_summary, read_summary, write_summary

EXIT_OK, EXIT_EXPECTATION, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
JOURNAL = "cases.jsonl"
RESOLVED = "campaign.yaml"

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Batch scenario runner for the two-step planar docking of the HOME-I AUV.",
    pretty_exceptions_enable=False,
)
out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)


def _fail(lines: list[str] | str, code: int = EXIT_INPUT) -> typer.Exit:
    for line in [lines] if isinstance(lines, str) else lines:
        err.print(line, markup=False)
    return typer.Exit(code)


def _load(file: Path) -> campaign_mod.Loaded:
    try:
        return campaign_mod.load(file)
    except ScenarioError as exc:
        raise _fail(exc.problems) from None


@app.command()
def validate(files: Annotated[list[Path], typer.Argument(help="Campaign YAML files.")]) -> None:
    """Check campaign files; print every problem with its file, line and field."""
    bad = False
    for f in files:
        try:
            loaded = campaign_mod.load(f)
        except ScenarioError as exc:
            bad = True
            for line in exc.problems:
                err.print(line, markup=False)
            continue
        n = campaign_mod.case_count(loaded.campaign)
        out.print(f"{f}: ok, {n} case{'s' if n != 1 else ''}", markup=False)
    if bad:
        raise typer.Exit(EXIT_INPUT)


@app.command()
def schema() -> None:
    """Print the JSON Schema of campaign files (every field, its units and default)."""
    doc = campaign_mod.Campaign.model_json_schema()
    out.print(json.dumps(doc, indent=1), markup=False)


@app.command()
def cases(file: Annotated[Path, typer.Argument(help="Campaign YAML file.")]) -> None:
    """List the expanded cases, tab-separated: id, seed and the swept and drawn values."""
    loaded = _load(file)
    table = campaign_mod.Cases(loaded.campaign)
    paths = list(loaded.campaign.sweep) + list(table.draws)
    typer.echo("\t".join(["id", "seed", *paths]))
    for c in table:
        typer.echo("\t".join([c.id, str(c.seed), *(_short(c.overrides[p]) for p in paths)]))


def _short(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _output_dir(name: str, output: Path | None, force: bool) -> Path:
    """The run's directory, created and proven writable before anything is simulated."""
    if output is None:
        stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        output = Path("runs") / f"{name}-{stamp}"
    if output.exists() and not output.is_dir():
        raise _fail(f"{output}: exists and is not a directory")
    if output.is_dir() and any(output.iterdir()) and not force:
        raise _fail(f"{output}: not empty; use --force to write into it")
    try:
        output.mkdir(parents=True, exist_ok=True)
        probe = output / ".dockctl-write-test"
        probe.write_bytes(b"x" * 65536)
        probe.unlink()
    except OSError as exc:
        raise _fail(f"{output}: cannot write there ({exc.strerror})") from None
    return output


class _Progress:
    """A live bar on a terminal; plain periodic lines otherwise (CI logs)."""

    def __init__(self, total: int):
        self.total, self.done, self.ok, self.t0, self.last = total, 0, 0, time.monotonic(), 0.0
        self.bar = None
        if err.is_terminal:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(
                TextColumn("simulating"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[ok]} succeeded"),
                TimeRemainingColumn(),
                console=err,
                transient=True,
            )
            self.task = self.bar.add_task("run", total=total, ok=0)
            self.bar.start()

    def update(self, rows: list[dict]) -> None:
        self.done += len(rows)
        self.ok += sum(r["success"] for r in rows)
        if self.bar is not None:
            self.bar.update(self.task, completed=self.done, ok=self.ok)
            return
        now = time.monotonic()
        if now - self.last >= 5.0 or self.done == self.total:
            self.last = now
            el = now - self.t0
            eta = el / self.done * (self.total - self.done) if self.done else 0.0
            err.print(
                f"[{self.done}/{self.total}] {self.ok} succeeded, "
                f"{el:.0f} s elapsed, about {eta:.0f} s to go",
                markup=False,
            )

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _print_summary(summary: dict[str, Any], out_dir: Path) -> None:
    agg = summary["aggregate"]
    rows = summary["cases"]
    if 0 < len(rows) <= 60:
        t = Table(title=summary["campaign"]["name"], title_justify="left")
        t.add_column("case", no_wrap=True, min_width=max(len(r["id"]) for r in rows))
        t.add_column("outcome", no_wrap=True)
        for h in ("dock [s]", "switch [s]", "offset [m]", "speed [m/s]"):
            t.add_column(escape(h), justify="right")
        for r in rows:
            t.add_row(
                r["id"],
                r["outcome"],
                *(
                    "-" if r[k] is None else f"{r[k]:.{d}f}"
                    for k, d in (
                        ("time_to_dock_s", 2),
                        ("switch_time_s", 2),
                        ("landing_offset_m", 4),
                        ("touchdown_speed_mps", 3),
                    )
                ),
                style=None if r["success"] else "red",
            )
        out.print(t)
    lo, hi = agg["success_rate_ci95"]
    ttd = agg["time_to_dock_s"]
    rate = agg["success_rate"] or 0.0
    out.print(
        f"{agg['succeeded']}/{agg['cases']} succeeded ({100 * rate:.1f}%, "
        f"95% CI {100 * lo:.1f}-{100 * hi:.1f}%)",
        markup=False,
    )
    if ttd["p50"] is not None:
        out.print(
            f"time to dock: p50 {ttd['p50']:.2f} s, p90 {ttd['p90']:.2f} s, max {ttd['max']:.2f} s",
            markup=False,
        )
    fails = {k: v for k, v in agg["outcomes"].items() if k not in ("docked", "positioned")}
    if fails:
        out.print("failures: " + ", ".join(f"{k} {v}" for k, v in fails.items()), markup=False)
    sat = ", ".join(
        f"{a} {100 * (s['max_fraction'] or 0):.1f}%" for a, s in agg["saturation"].items()
    )
    out.print(f"max saturated fraction: {sat}", markup=False)
    for e in summary["expectations"]:
        out.print(f"expectation {'ok' if e['ok'] else 'FAILED'}: {e['reason']}", markup=False)
    if not summary["campaign"]["complete"]:
        out.print("INCOMPLETE: the summary covers the cases that finished", markup=False)
    out.print(f"summary: {out_dir / 'summary.md'}", markup=False)


def _exit_code(summary: dict[str, Any]) -> int:
    if any(r["outcome"] == "error" for r in summary["cases"]):
        return EXIT_INTERNAL
    return EXIT_EXPECTATION if any(not e["ok"] for e in summary["expectations"]) else EXIT_OK


@app.command()
def run(
    file: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Output directory.")] = None,
    jobs: Annotated[
        int | None,
        typer.Option("-j", "--jobs", min=1, help="Worker processes (default: all cores)."),
    ] = None,
    logs: Annotated[
        str | None,
        typer.Option(help="MCAP logs: all | failures | none (default: all up to 100 cases)."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(min=0, max=2**63 - 1, help="Override the campaign seed.")
    ] = None,
    force: Annotated[bool, typer.Option(help="Write into a non-empty output directory.")] = False,
) -> None:
    """Run a campaign: simulate every case, write logs and summaries, judge expectations."""
    loaded = _load(file)
    c = loaded.campaign
    if seed is not None:
        c = c.model_copy(update={"seed": seed})
    n = campaign_mod.case_count(c)
    if logs is not None and logs not in LOG_MODES:
        raise _fail(f"--logs: {logs!r} is not one of {', '.join(LOG_MODES)}")
    logs = logs or ("all" if n <= 100 else "failures")
    out_dir = _output_dir(c.name, output, force)
    atomic_write_text(
        out_dir / RESOLVED, yaml.safe_dump(c.model_dump(mode="json"), sort_keys=False)
    )
    plan = Plan(campaign=c, logs=logs, log_dir=out_dir / "logs", source_name=str(file))
    if logs != "none":
        plan.log_dir.mkdir(exist_ok=True)
    meta = {
        "name": c.name,
        "file": str(file),
        "seed": c.seed,
        "dockctl_version": __version__,
        "case_count": n,
        "complete": False,
    }
    rows: dict[int, dict[str, Any]] = {}
    progress = _Progress(n)
    journal = open(out_dir / JOURNAL, "a", encoding="utf-8")  # noqa: SIM115 - closed below

    def on_batch(batch: list[tuple[int, dict[str, Any]]]) -> None:
        for i, row in batch:
            rows[i] = row
            journal.write(json.dumps({"index": i, **row}, allow_nan=False) + "\n")
        journal.flush()
        os.fsync(journal.fileno())
        progress.update([r for _, r in batch])

    code = EXIT_OK
    try:
        execute(plan, plan.batches(n), jobs or default_jobs(), on_batch)
        meta["complete"] = True
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    finally:
        progress.stop()
        journal.close()
    ordered = [rows[i] for i in sorted(rows)]
    summary = build_summary(meta, ordered, list(c.sweep), c.expect)
    write_summary(out_dir, summary)
    _print_summary(summary, out_dir)
    raise typer.Exit(code or _exit_code(summary))


@app.command()
def inspect(
    file: Annotated[Path, typer.Argument(help="A case's MCAP log.")],
    extract_scenario: Annotated[
        Path | None,
        typer.Option(help="Write the embedded reproduction file (a one-case campaign) here."),
    ] = None,
) -> None:
    """Show a log's channels (message counts, time range) and outcome."""
    try:
        info = mcaplog.inspect(file)
    except LogError as exc:
        raise _fail(str(exc)) from None
    t = Table(title=f"{file} ({info['messages']} messages)", title_justify="left")
    for h in ("topic", "schema", "messages", "from [s]", "to [s]"):
        t.add_column(
            escape(h), justify="right" if h in ("messages", "from [s]", "to [s]") else "left"
        )
    for c in info["channels"]:
        t.add_row(
            c["topic"], c["schema"], str(c["messages"]), f"{c['start_s']:.2f}", f"{c['end_s']:.2f}"
        )
    out.print(t)
    outcome = {k: json.loads(v) for k, v in info["metadata"].get("outcome", {}).items()}
    case = info["metadata"].get("case", {})
    if outcome:
        ttd = outcome.get("time_to_dock_s")
        out.print(
            f"case {case.get('id', '?')} (seed {case.get('seed', '?')}): {outcome['outcome']}"
            + (f", docked at {ttd:.2f} s" if ttd is not None else "")
            + (
                f", landing offset {outcome['landing_offset_m']:.4f} m"
                if outcome.get("landing_offset_m") is not None
                else ""
            ),
            markup=False,
        )
    if extract_scenario is not None:
        data = info["attachments"].get(mcaplog.ATTACHMENT)
        if data is None:
            raise _fail(f"{file}: has no {mcaplog.ATTACHMENT} attachment")
        try:
            atomic_write_text(extract_scenario, data.decode("utf-8"))
        except OSError as exc:
            raise _fail(f"{extract_scenario}: cannot write ({exc.strerror})") from None
        out.print(f"scenario written to {extract_scenario}", markup=False)


@app.command()
def report(
    directory: Annotated[Path, typer.Argument(help="A finished run's output directory.")],
) -> None:
    """Re-render a run's summary files and terminal summary from its summary.json."""
    try:
        summary = read_summary(directory)
    except FileNotFoundError:
        raise _fail(f"{directory}: no summary.json (is it a dockctl run directory?)") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise _fail(f"{directory / 'summary.json'}: cannot be read ({exc})") from None
    write_summary(directory, summary)
    _print_summary(summary, directory)
    raise typer.Exit(_exit_code(summary))


def main() -> None:
    """Console entry point: user mistakes exit 2 with a message, bugs exit 3."""
    try:
        app()
    except DockctlError as exc:
        err.print(str(exc), markup=False)
        sys.exit(EXIT_INPUT)
    except KeyboardInterrupt:
        sys.exit(EXIT_INTERRUPTED)
    except Exception as exc:  # noqa: BLE001 - the boundary: a bug, reported briefly
        if os.environ.get("DOCKCTL_DEBUG"):
            raise
        err.print(
            f"internal error: {type(exc).__name__}: {exc} (DOCKCTL_DEBUG=1 shows the traceback)",
            markup=False,
        )
        sys.exit(EXIT_INTERNAL)


if __name__ == "__main__":
    main()

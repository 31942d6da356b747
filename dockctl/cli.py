"""dockctl command line: the only place that prints for users and picks exit codes.

Exit codes: 0 all expectations met (or none given), 1 an expectation failed, 2 bad input or
usage, 3 an internal error (or a case ended in error), 130 interrupted.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import os
import signal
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
from dockctl.executor import LOG_MODES, Plan, StopRequests, default_jobs, execute
from dockctl.fsutil import atomic_write_text
from dockctl.report import build_summary, read_summary, to_junit, write_summary

EXIT_OK, EXIT_EXPECTATION, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
JOURNAL = "cases.jsonl"
RESOLVED = "campaign.yaml"
MANIFEST = "run.json"


def _version(value: bool) -> None:
    if value:
        out.print(f"dockctl {__version__}", markup=False)
        raise typer.Exit()


app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    help="Batch scenario runner for the two-step planar docking of the HOME-I AUV.",
    pretty_exceptions_enable=False,
)
out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Batch scenario runner for the two-step planar docking of the HOME-I AUV."""


def _fail(lines: list[str] | str, code: int = EXIT_INPUT) -> typer.Exit:
    for line in [lines] if isinstance(lines, str) else lines:
        err.print(line, markup=False)
    return typer.Exit(code)


def _load(file: Path) -> campaign_mod.Loaded:
    try:
        return campaign_mod.load(file)
    except ScenarioError as exc:
        raise _fail(exc.problems) from None


JSON_HELP = "Print one JSON document on stdout instead, for scripts."


@app.command()
def validate(
    files: Annotated[list[Path], typer.Argument(help="Campaign YAML files.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Check campaign files; print every problem with its file, line and field."""
    report_ = []
    for f in files:
        try:
            loaded = campaign_mod.load(f)
        except ScenarioError as exc:
            report_.append({"file": str(f), "ok": False, "cases": None, "problems": exc.problems})
            if not as_json:
                for line in exc.problems:
                    err.print(line, markup=False)
            continue
        n = campaign_mod.case_count(loaded.campaign)
        report_.append({"file": str(f), "ok": True, "cases": n, "problems": []})
        if not as_json:
            out.print(f"{f}: ok, {n} case{'s' if n != 1 else ''}", markup=False)
    if as_json:
        typer.echo(json.dumps({"files": report_}, indent=1))
    if not all(r["ok"] for r in report_):
        raise typer.Exit(EXIT_INPUT)


@app.command()
def schema() -> None:
    """Print the JSON Schema of campaign files (every field, its units and default)."""
    doc = campaign_mod.Campaign.model_json_schema()
    out.print(json.dumps(doc, indent=1), markup=False)


@app.command()
def cases(
    file: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """List the expanded cases, tab-separated: id, seed and the swept and drawn values."""
    loaded = _load(file)
    table = campaign_mod.Cases(loaded.campaign)
    paths = list(loaded.campaign.sweep) + list(table.draws)
    if as_json:
        rows = [
            {"id": c.id, "seed": c.seed, "values": {p: c.overrides[p] for p in paths}}
            for c in table
        ]
        typer.echo(json.dumps({"paths": paths, "cases": rows}, indent=1))
        return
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
        probe_write(output)
    except OSError as exc:
        raise _fail(f"{output}: cannot write there ({exc.strerror})") from None
    return output


def probe_write(directory: Path) -> None:
    """Write and remove a small file: a full or read-only disk shows before any simulation."""
    probe = directory / ".dockctl-write-test"
    try:
        with open(probe, "wb") as f:
            f.write(b"x" * 65536)
            f.flush()
            os.fsync(f.fileno())
    finally:
        probe.unlink(missing_ok=True)


class _Progress:
    """A live bar on a terminal; plain periodic lines otherwise (CI logs)."""

    def __init__(self, total: int, already: int = 0, succeeded: int = 0):
        self.total, self.done, self.ok = total, already, succeeded
        self.t0, self.last, self.start_done = time.monotonic(), 0.0, already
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
            self.task = self.bar.add_task("run", total=total, ok=succeeded, completed=already)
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
            ran = self.done - self.start_done
            eta = el / ran * (self.total - self.done) if ran else 0.0
            err.print(
                f"[{self.done}/{self.total}] {self.ok} succeeded, "
                f"{el:.0f} s elapsed, about {eta:.0f} s to go",
                markup=False,
            )

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _table(
    title: str,
    headers: list[str],
    rows: list[list[str]],
    right_from: int,
    failed: list[bool] | None = None,
) -> None:
    """A table on stdout: boxed on a terminal (failed rows red); off one (a CI log, a pipe, a
    file) plain, at full width, columns from right_from on right-aligned."""
    if out.is_terminal:
        t = Table(title=title, title_justify="left")
        for j, h in enumerate(headers):
            t.add_column(escape(h), justify="right" if j >= right_from else "left", no_wrap=True)
        for i, r in enumerate(rows):
            t.add_row(*(escape(v) for v in r), style="red" if failed and failed[i] else None)
        out.print(t)
        return
    widths = [max(len(x) for x in col) for col in zip(headers, *rows, strict=True)]

    def line(cells: list[str]) -> str:
        padded = [
            c.rjust(w) if j >= right_from else c.ljust(w)
            for j, (c, w) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(padded).rstrip()

    out.print(title, markup=False)
    for cells in [headers, *rows]:
        out.print(line(cells), markup=False)


def _print_summary(summary: dict[str, Any], out_dir: Path) -> None:
    agg = summary["aggregate"]
    rows = summary["cases"]
    if 0 < len(rows) <= 60:
        numbers = (
            ("time_to_dock_s", 2),
            ("switch_time_s", 2),
            ("landing_offset_m", 4),
            ("touchdown_speed_mps", 3),
        )
        _table(
            summary["campaign"]["name"],
            ["case", "outcome", "dock [s]", "switch [s]", "offset [m]", "speed [m/s]"],
            [
                [r["id"], r["outcome"]]
                + ["-" if r[k] is None else f"{r[k]:.{d}f}" for k, d in numbers]
                for r in rows
            ],
            right_from=2,
            failed=[not r["success"] for r in rows],
        )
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


def _campaign_hash(c: campaign_mod.Campaign) -> str:
    return hashlib.sha256(c.model_dump_json().encode()).hexdigest()


def read_journal(out_dir: Path) -> dict[int, dict[str, Any]]:
    """Rows of the cases a run finished, by index; a line cut off by a crash is skipped."""
    rows: dict[int, dict[str, Any]] = {}
    try:
        lines = (out_dir / JOURNAL).read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        return rows
    for line in lines:
        try:
            row = json.loads(line)
            rows[int(row.pop("index"))] = row
        except (ValueError, KeyError, TypeError):
            continue
    return rows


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
    resume: Annotated[
        bool, typer.Option(help="Continue the interrupted run in -o DIR: only missing cases.")
    ] = False,
    junit: Annotated[
        Path | None,
        typer.Option(help="Also write JUnit XML here: a test per case and per expectation."),
    ] = None,
) -> None:
    """Run a campaign: simulate every case, write logs and summaries, judge expectations."""
    loaded = _load(file)
    c = loaded.campaign
    if seed is not None:
        c = c.model_copy(update={"seed": seed})
    n = campaign_mod.case_count(c)
    if logs is not None and logs not in LOG_MODES:
        raise _fail(f"--logs: {logs!r} is not one of {', '.join(LOG_MODES)}")
    if resume:
        out_dir, logs, rows = _resume(file, c, output, logs)
    else:
        logs = logs or ("all" if n <= 100 else "failures")
        out_dir, rows = _new_run(c, output, force, logs, n), {}
    plan = Plan(campaign=c, logs=logs, log_dir=out_dir / "logs")
    if logs != "none":
        plan.log_dir.mkdir(exist_ok=True)
    todo = _pending_batches(plan, n, rows)
    meta = {
        "name": c.name,
        "file": str(file),
        "seed": c.seed,
        "dockctl_version": __version__,
        "case_count": n,
        "complete": False,
    }
    code = _journalled(plan, todo, jobs or default_jobs(), rows, out_dir / JOURNAL, n)
    meta["complete"] = len(rows) == n
    ordered = [rows[i] for i in sorted(rows)]
    summary = build_summary(meta, ordered, list(c.sweep), c.expect)
    write_summary(out_dir, summary)
    if junit is not None:
        _write_junit(junit, summary)
    _print_summary(summary, out_dir)
    if code == EXIT_INTERRUPTED:
        err.print(
            f"interrupted: {len(rows)} of {n} cases finished; continue with "
            f"dockctl run {file} -o {out_dir} --resume",
            markup=False,
        )
    raise typer.Exit(code or _exit_code(summary))


def _pending_batches(plan: Plan, n: int, rows: dict[int, Any]) -> list[list[int]]:
    """The batches still to run. A batch counts as finished only when all its cases are: a
    partly journalled batch runs again whole (its rows are dropped), as after a crash."""
    todo = [b for b in plan.batches(n) if not all(i in rows for i in b)]
    for b in todo:
        for i in b:
            rows.pop(i, None)
    return todo


def _journalled(
    plan: Plan, todo: list[list[int]], jobs: int, rows: dict[int, Any], path: Path, n: int
) -> int:
    """Run the batches, each finished batch's rows into rows and fsynced to the journal at
    path, with the progress shown; the exit code of _execute."""
    progress = _Progress(n, already=len(rows), succeeded=sum(r["success"] for r in rows.values()))
    with open(path, "a", encoding="utf-8") as journal:

        def on_batch(batch: list[tuple[int, dict[str, Any]]]) -> None:
            for i, row in batch:
                rows[i] = row
                journal.write(json.dumps({"index": i, **row}, allow_nan=False) + "\n")
            journal.flush()
            os.fsync(journal.fileno())
            progress.update([r for _, r in batch])

        try:
            return _execute(plan, todo, jobs, on_batch)
        finally:
            progress.stop()


def _new_run(c: campaign_mod.Campaign, output: Path | None, force: bool, logs: str, n: int):
    """A fresh run directory with the resolved campaign and the manifest that --resume checks."""
    out_dir = _output_dir(c.name, output, force)
    resolved = yaml.safe_dump(c.model_dump(mode="json"), sort_keys=False)
    atomic_write_text(out_dir / RESOLVED, resolved)
    manifest = {"campaign_sha256": _campaign_hash(c), "logs": logs, "cases": n}
    atomic_write_text(out_dir / MANIFEST, json.dumps(manifest, indent=1) + "\n")
    (out_dir / JOURNAL).unlink(missing_ok=True)
    return out_dir


def _execute(plan: Plan, todo: list[list[int]], jobs: int, on_batch) -> int:
    """Run the batches with SIGINT and SIGTERM counted as requests to stop: EXIT_OK, or
    EXIT_INTERRUPTED when the run was stopped."""
    stops = StopRequests(immediate=jobs <= 1)
    previous = {sig: signal.signal(sig, stops) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        execute(plan, todo, jobs, on_batch, _notify, lambda: stops.count)
        return EXIT_OK
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _write_junit(path: Path, summary: dict[str, Any]) -> None:
    try:
        atomic_write_text(path, to_junit(summary))
    except OSError as exc:
        raise _fail(f"{path}: cannot write the JUnit file ({exc.strerror})") from None


def _notify(message: str) -> None:
    err.print(message, markup=False)


def _resume(file: Path, c: campaign_mod.Campaign, output: Path | None, logs: str | None):
    if output is None:
        raise _fail("--resume: name the run's directory with -o DIR")
    try:
        manifest = json.loads((output / MANIFEST).read_text())
    except FileNotFoundError:
        raise _fail(f"{output}: no run to resume (no {MANIFEST})") from None
    except (OSError, ValueError) as exc:
        raise _fail(f"{output / MANIFEST}: cannot be read ({exc})") from None
    if manifest.get("campaign_sha256") != _campaign_hash(c):
        raise _fail(
            f"{file}: not the campaign of the run in {output} (its content hash differs); "
            "resume with the same file and --seed"
        )
    if logs is not None and logs != manifest.get("logs"):
        raise _fail(f"--logs: the run in {output} was started with --logs {manifest.get('logs')}")
    return output, manifest["logs"], read_journal(output)


@app.command()
def inspect(
    file: Annotated[Path, typer.Argument(help="A case's MCAP log.")],
    extract_scenario: Annotated[
        Path | None,
        typer.Option(help="Write the embedded reproduction file (a one-case campaign) here."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Show a log's channels (message counts, time range) and outcome."""
    try:
        info = mcaplog.inspect(file)
    except LogError as exc:
        raise _fail(str(exc)) from None
    if as_json:
        doc = {"file": str(file), **info, "attachments": sorted(info["attachments"])}
        typer.echo(json.dumps(doc, indent=1))
    else:
        _print_log(file, info)
    if extract_scenario is not None:
        _extract(file, info, extract_scenario, quiet=as_json)


def _print_log(file: Path, info: dict[str, Any]) -> None:
    _table(
        f"{file} ({info['messages']} messages)",
        ["topic", "schema", "messages", "from [s]", "to [s]"],
        [
            [
                c["topic"],
                c["schema"],
                str(c["messages"]),
                f"{c['start_s']:.2f}",
                f"{c['end_s']:.2f}",
            ]
            for c in info["channels"]
        ],
        right_from=2,
    )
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


def _extract(file: Path, info: dict[str, Any], to: Path, quiet: bool) -> None:
    data = info["attachments"].get(mcaplog.ATTACHMENT)
    if data is None:
        raise _fail(f"{file}: has no {mcaplog.ATTACHMENT} attachment")
    try:
        atomic_write_text(to, data.decode("utf-8"))
    except OSError as exc:
        raise _fail(f"{to}: cannot write ({exc.strerror})") from None
    if not quiet:
        out.print(f"scenario written to {to}", markup=False)


@app.command()
def report(
    run_dir: Annotated[
        Path, typer.Argument(help="A finished run's output directory, or its summary.json.")
    ],
    write: Annotated[
        bool, typer.Option("--write", help="Also re-render summary.csv and summary.md.")
    ] = False,
) -> None:
    """Print a run's summary from its summary.json (the run's files are left as they are
    unless --write)."""
    directory = run_dir.parent if run_dir.name == "summary.json" else run_dir
    try:
        summary = read_summary(directory)
    except FileNotFoundError:
        raise _fail(f"{directory}: no summary.json (is it a dockctl run directory?)") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise _fail(f"{directory / 'summary.json'}: cannot be read ({exc})") from None
    if write:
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

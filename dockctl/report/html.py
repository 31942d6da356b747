"""report.html: one self-contained page per run (figures inline as PNG, no script, no network)
that shows a campaign's result: verdict, outcomes, the swept space, the failure drivers, the
distributions, the plan view of the logged cases and the failed cases with their reruns.
"""

from __future__ import annotations

import base64
import html
import multiprocessing as mp
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

from dockctl.campaign import case_index
from dockctl.child import as_child
from dockctl.errors import LogError
from dockctl.fsutil import atomic_write_text
from dockctl.report import figures, sequential, sobol, window
from dockctl.report.metrics import attempt_lines
from dockctl.report.summary import DRIVERS_NOTE, controllers_line, explains, failed_cases
from dockctl.report.table import Table
from dockctl.rundir import REPORT, TABLE

MAX_TRACKS = 100  # trajectories in the plan view
MAX_FAILED_ROWS = 1000  # rows of the failed-case table (the cases table has them all)
DRAWN_ROWS = 10_000  # cases the scatter and distribution figures draw, evenly spaced

_CSS = """
body{font:14px/1.45 system-ui,sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;
  color:#222}
h1{font-size:1.6em;margin-bottom:.2em}
h2{font-size:1.2em;margin-top:1.8em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.6em 0;font-size:13px}
td,th{padding:3px 8px;border-bottom:1px solid #eee;text-align:left;vertical-align:top}
th{background:#f4f4f4}.ok{color:#1e7b3c;font-weight:600}.bad{color:#b0281a;font-weight:600}
.badge{display:inline-block;padding:2px 8px;border-radius:4px;font-weight:600}
.incomplete{background:#fbe3b5;color:#7a4b00}.complete{background:#d7f0dc;color:#1e5b2c}
img{max-width:100%;height:auto;display:block;margin:.6em 0}
code{font-size:12px;background:#f6f6f6;padding:1px 3px}.note{color:#555;max-width:60em}
"""


def preload() -> None:
    figures.preload()


def write_report(
    run_dir: Path,
    summary: dict[str, Any],
    table: Table,
    tracks: list[dict[str, Any]],
    rerun_file: Path,
    detail: list[str] = (),
    to: Path | None = None,
) -> Path:
    """Write the run's report (to run_dir/report.html unless to is given); its path. detail
    names the cases (ids or cNNNN) whose own figures it shows, from their logs; failed cases
    rerun from rerun_file."""
    path = to if to is not None else run_dir / REPORT
    atomic_write_text(path, render(summary, table, tracks, run_dir, rerun_file, list(detail)))
    return path


def detail_rows(table: Table, detail: list[str]) -> list[dict[str, Any]]:
    """The logged cases named in detail (every case of a one-case campaign)."""
    if len(table) == 1:
        chosen = [r for _, r in table.rows()]
    else:
        named = set(detail)
        at = table.positions(case_index(d) for d in detail)
        chosen = [r for _, r in table.rows(at)]
        chosen = [r for r in chosen if r["id"] in named or r["id"].split("_")[0] in named]
    return [r for r in chosen if r["log"]]


@dataclass(frozen=True, eq=False)
class _Figure:
    """A figure still to draw: figures.<name>(*args), shown with alt text."""

    name: str
    args: tuple
    alt: str = ""


Part = str | _Figure


def render(
    summary: dict[str, Any],
    table: Table,
    tracks: list[dict[str, Any]],
    run_dir: Path,
    rerun_file: Path,
    detail: list[str] = (),
) -> str:
    c, agg = summary["campaign"], summary["aggregate"]
    parts: list[Part] = [_header(c, agg), _expectations(summary["expectations"])]
    if len(table) > 1:  # one case's counts and distributions are its row of the table
        rows = table.sample(DRAWN_ROWS)
        parts.append(_Figure("outcomes", (agg,), "Outcome counts"))
        parts += _sweep(agg["by_axis"], rows)
        parts += _drivers(agg.get("drivers") or [], rows, agg.get("drivers_note", ""))
        parts += _sobol(summary.get("sobol"))
        parts += _distributions(rows, len(table))
    if len(table):
        parts += _plan_view(tracks, table)
        for r in detail_rows(table, list(detail)):
            parts.append(f"<h2>Case {_e(r['id'])}</h2>")
            parts += _case_figures(run_dir / r["log"], r["id"])
        parts.append(_failed(summary, run_dir, rerun_file))
    todo = [p for p in parts if isinstance(p, _Figure)]
    try:
        drawn = dict(zip((id(f) for f in todo), _draw(todo), strict=True))
    finally:
        _CASES.clear()
    body = "\n".join(p if isinstance(p, str) else img(drawn[id(p)], p.alt) for p in parts)
    title = html.escape(f"{c['name']} - dockctl report")
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<meta name="viewport" content="width=device-width,initial-scale=1">'
        f"<title>{title}</title><style>{_CSS}</style></head><body>\n{body}\n</body></html>\n"
    )


def _distributions(rows: list[dict[str, Any]], cases: int) -> list[Part]:
    parts: list[Part] = ["<h2>Distributions</h2>"]
    if len(rows) < cases:
        parts.append(
            f'<p class="note">The scatter, the heat maps and the distributions draw '
            f"{len(rows):,} of the {cases:,} cases, evenly spaced by index; the tables and the "
            "other figures count every case.</p>"
        )
    alt = "Time to dock, landing offset, least margin, saturation"
    return [*parts, _Figure("distributions", (rows,), alt)]


def compare_page(doc: dict[str, Any], margins: tuple[Any, Any]) -> str:
    """`dockctl compare --html`: the comparison's lines and tables, and the least margins."""
    from dockctl.report import compare

    lines = compare.text_lines(doc)
    head = "".join(f"<p>{_e(line)}</p>" for line in lines[: lines.index("")])
    tables = [
        compare.transition_table(doc) if doc["paired"] else compare.outcome_table(doc),
        compare.metric_table(doc),
    ]
    figure = compare.margins_figure(*margins, doc["paired"], (doc["a"]["label"], doc["b"]["label"]))
    body = f"<h1>{_e(doc['a']['label'])} against {_e(doc['b']['label'])}</h1>{head}"
    for cols, rows in tables:
        body += "<table><tr>" + "".join(f"<th>{_e(c)}</th>" for c in cols) + "</tr>"
        body += "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in r) + "</tr>" for r in rows)
        body += "</table>"
    body += img(figure, "Least margin, A against B")
    return page("dockctl compare", body)


def page(title: str, body: str) -> str:
    """A self-contained page of a command's result (compare, boundary), the report's style."""
    return (
        f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{_e(title)}'
        f"</title><style>{_CSS}</style></head><body>\n{body}\n</body></html>\n"
    )


def _e(v: Any) -> str:
    return html.escape(str(v))


def _draw(todo: list[_Figure]) -> list[bytes]:
    """Each figure's PNG. On a machine with several cores the figures are drawn in forked
    processes at once (matplotlib is imported here already: forking costs milliseconds)."""
    procs = min(len(todo), len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)
    if procs < 2 or "fork" not in mp.get_all_start_methods():
        return [_draw_one(f.name, f.args) for f in todo]
    # a figure process leaves a Ctrl-C (a terminal's reaches the whole process group) to the
    # parent (a pool whose worker ended on one would wait for its figure for ever), whose
    # pool then ends it by SIGTERM, which must not be the handler it inherited
    parent = (os.getpid(),)
    with mp.get_context("fork").Pool(procs, initializer=as_child, initargs=parent) as pool:
        return pool.starmap(_draw_one, [(f.name, f.args) for f in todo], chunksize=1)


# the series of the logged cases whose figures are being drawn, read before the figure
# processes fork (which see them) rather than once a figure or sent to each
_CASES: dict[str, tuple[Any, dict]] = {}


def _case_figures(log: Path, case_id: str) -> list[Part]:
    """A logged case's figures, each drawn on its own, or why its log cannot give them."""
    from dockctl.report import caseplots

    try:
        _CASES[case_id] = caseplots.read_series(log)
    except LogError as exc:  # deleted or damaged since the run: the rest of the report
        return [f'<p class="note">No figures: {_e(exc)}.</p>']
    names = caseplots.figures_for(_CASES[case_id][0])
    return [_Figure("case_figure", (case_id, name), f"{case_id}: {name}") for name in names]


def _draw_one(name: str, args: tuple) -> bytes:
    """A figure's PNG."""
    if name == "case_figure":
        from dockctl.report import caseplots

        series, scenario = _CASES[args[0]]
        return caseplots.image(caseplots.figures_for(series)[args[1]], series, scenario)
    if name == "window":
        return window.sweep_heatmaps(*args)
    return getattr(figures, name)(*args)


def img(data: bytes, alt: str) -> str:
    b64 = base64.b64encode(data).decode("ascii")
    return f'<img alt="{_e(alt)}" src="data:image/png;base64,{b64}">'


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f}%"


def _header(c: dict[str, Any], agg: dict[str, Any]) -> str:
    state = "complete" if c["complete"] else "incomplete"
    label = "complete" if c["complete"] else "INCOMPLETE: the report covers the cases that finished"
    lo, hi = agg["success_rate_ci95"]
    ttd = agg["time_to_dock_s"]
    lines = [
        f"<h1>{_e(c['name'])}</h1>",
        f'<p><span class="badge {state}">{_e(label)}</span> '
        f"<code>{_e(c['file'])}</code>, seed {_e(c['seed'])}, {agg['cases']} of "
        f"{c['case_count']} cases, dockctl {_e(c['dockctl_version'])}.</p>",
        *(f"<p>{_e(line)}</p>" for line in controllers_line(c)),
        f"<p><b>{agg['succeeded']}/{agg['cases']} succeeded</b> ({_pct(agg['success_rate'])}, "
        f"95% {'always-valid' if 'until' in agg else 'Wilson'} interval {_pct(lo)} to "
        f"{_pct(hi)})",
    ]
    if ttd["p50"] is not None:
        lines[-1] += (
            f"; time to dock p50 {ttd['p50']:.2f} s, p90 {ttd['p90']:.2f} s, max {ttd['max']:.2f} s"
        )
    if (energy := agg.get("energy_j", {})).get("p50") is not None:
        lines[-1] += (
            f"; propulsive energy p50 {energy['p50'] / 1000:.2f} kJ, "
            f"p90 {energy['p90'] / 1000:.2f} kJ"
        )
    lines[-1] += ".</p>"
    lines += [f"<p>{_e(line.capitalize())}.</p>" for line in attempt_lines(agg)]
    if "until" in agg:
        lines.append("<p>" + "<br>".join(map(_e, sequential.lines(agg["until"]))) + "</p>")
    return "\n".join(lines)


def _expectations(expectations: list[dict[str, Any]]) -> str:
    if not expectations:
        return "<p>No expectations: the exit code does not judge this campaign.</p>"
    rows = []
    for e in expectations:
        verdict = '<td class="ok">ok</td>' if e["ok"] else '<td class="bad">FAILED</td>'
        actual = "-" if e["actual"] is None else f"{e['actual']:.4g}"
        margin = "-"
        if e["actual"] is not None:
            margin = f"{abs(e['actual'] - e['limit']):.4g}"
        rows.append(
            f"<tr>{verdict}<td>{_e(e['name'])}</td><td>{e['limit']:g}</td><td>{actual}</td>"
            f"<td>{margin}</td><td>{_e(e['reason'])}</td></tr>"
        )
    head = "<tr><th></th><th>expectation</th><th>limit</th><th>actual</th><th>margin</th>"
    return f"<h2>Expectations</h2><table>{head}<th>reason</th></tr>{''.join(rows)}</table>"


def _sweep(by_axis: dict[str, Any], rows: list[dict[str, Any]]) -> list[Part]:
    if not by_axis:
        return []
    out: list[Part] = ["<h2>Across the swept space</h2>"]
    if len(by_axis) == 2:
        out.append(_Figure("window", (rows, list(by_axis)), "Sweep heat maps"))
    out.append(_Figure("sweep_lines", (by_axis,), "Success rate and time to dock per axis"))
    return out


def _drivers(drivers: list[dict[str, Any]], rows: list[dict[str, Any]], note: str) -> list[Part]:
    if note:
        return ["<h2>Failure drivers</h2>", f'<p class="note">Not ranked: {_e(note)}.</p>']
    if not drivers:
        return []
    table = [
        "<tr><th>rank</th><th>drawn parameter</th><th>measure</th><th>D</th><th>95% CI</th>"
        "<th>chance 95%</th><th>p</th><th></th></tr>"
    ]
    for k, d in enumerate(drivers, 1):
        verdict = explains(d)
        table.append(
            f"<tr><td>{k}</td><td>{_e(d['param'])}</td><td>{_e(d['measure'].upper())}</td>"
            f"<td>{d['distance']:.3f}</td><td>{d['ci95'][0]:.3f} - {d['ci95'][1]:.3f}</td>"
            f"<td>{d['chance95']:.3f}</td><td>{d['p_adjusted']:.3f}</td>"
            f'<td class="{"bad" if verdict == "explains failures" else ""}">{verdict}</td></tr>'
        )
    out: list[Part] = [
        "<h2>Failure drivers</h2>",
        f'<p class="note">{_e(DRIVERS_NOTE)}</p>',
        f"<table>{''.join(table)}</table>",
        _Figure("driver_bins", (drivers,), "Failure rate by bin of the top drivers"),
    ]
    if len(drivers) >= 2:
        out.append(_Figure("driver_scatter", (rows, drivers[:2]), "Top two drivers"))
    return out


def _sobol(s: dict[str, Any] | None) -> list[Part]:
    if s is None:
        return []
    out: list[Part] = ["<h2>Sobol indices</h2>", f'<p class="note">{_e(sobol.sobol_note(s))}</p>']
    for metric, entry in s["metrics"].items():
        if "why_none" in entry:
            out.append(f"<p>{_e(metric)}: none ({_e(entry['why_none'])}).</p>")
            continue
        head, rows = sobol.table(entry)
        cells = "".join(f"<th>{_e(h)}</th>" for h in head)
        cells += "".join("<tr>" + "".join(f"<td>{_e(v)}</td>" for v in r) + "</tr>" for r in rows)
        out.append(f"<h3>{_e(metric)}</h3><table><tr>{cells}</table>")
        out += [
            f'<p class="bad">{_e(line)}.</p>' for line in sobol.interaction_lines(metric, entry)
        ]
    if any(e.get("params") for e in s["metrics"].values()):
        out.append(_Figure("sobol_bars", (s["metrics"],), "Sobol indices, S1 and ST"))
    return out


def _plan_view(tracks: list[dict[str, Any]], table: Table) -> list[Part]:
    if not tracks:
        return [
            "<h2>Plan view</h2><p>No case was logged (<code>--logs none</code>), so there "
            "are no trajectories to draw.</p>"
        ]
    shown = tracks[:MAX_TRACKS]
    more = len(tracks) - len(shown)
    note = f" (the first {MAX_TRACKS} of {len(tracks)} logged cases)" if more else ""
    outcome = {r["id"]: r["outcome"] for _, r in table.rows(table.positions(_indices(shown)))}
    return [f"<h2>Plan view{note}</h2>", _Figure("plan_view", (shown, outcome), "Plan view")]


def _failed(summary: dict[str, Any], run_dir: Path, rerun_file: Path) -> str:
    failed = failed_cases(summary, run_dir, rerun_file)
    if not failed:
        return "<h2>Failed cases</h2><p>None.</p>"
    head = (
        "<tr><th>case</th><th>values</th><th>outcome</th><th>reason</th><th>log</th>"
        "<th>rerun</th></tr>"
    )
    rows = []
    for f in failed[:MAX_FAILED_ROWS]:
        log = "-"
        if f["log"]:
            href = Path(f["log"]).relative_to(run_dir).as_posix()
            log = f'<a href="{_e(quote(href))}">{_e(href)}</a>'
        rows.append(
            f"<tr><td>{_e(f['id'])}</td><td>{_e(f['values'] or 'base')}</td>"
            f"<td>{_e(f['outcome'])}</td><td>{_e(f['reason'])}</td><td>{log}</td>"
            f"<td><code>{_e(f['command'])}</code></td></tr>"
        )
    total = summary["failed_total"]
    more = total - min(len(failed), MAX_FAILED_ROWS)
    tail = f"<p>and {more} more ({TABLE} has every case).</p>" if more > 0 else ""
    return f"<h2>Failed cases ({total})</h2><table>{head}{''.join(rows)}</table>{tail}"


def _indices(tracks: list[dict[str, Any]]) -> list[int]:
    return [case_index(t["id"]) for t in tracks]

"""Reading a run directory's state back, checked: nothing in it is trusted.

runner.lifetime writes these files; this module reads them for --resume, --failed-from and report:

- run.json, the manifest: the campaign's hash, the log mode, the case count, the selection;
- tracks.jsonl, the logged cases' plan-view tracks: a line each, tied to its run by the
  campaign's hash (`run`), and to its case by index, id and seed;
- summary.json.

The journal of rows (cases.parquet and journal/) is runner.journal's to read.

Each is read from a regular file only and at most its bound. A malformed manifest or summary
is a StateError naming the file (exit 2). A journal line that does not belong to the run is
skipped with a notice naming its line, and its case runs again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import yaml
from pydantic import TypeAdapter, ValidationError

from dockctl.campaign import Campaign, Cases, yamlsrc
from dockctl.campaign.vehicle import campaign_vehicles, vehicle_model
from dockctl.errors import DockctlError
from dockctl.fsutil import RefusedError, open_regular, read_bounded
from dockctl.report.table import Table, TableError
from dockctl.report.types import Summary
from dockctl.rundir import MANIFEST, RESOLVED, SUMMARY_JSON, TABLE, TRACKS
from dockctl.runner.batch import LOG_FORMATS, LOG_MODES
from dockctl.runner.directory import MANIFEST_BYTES, RunError
from dockctl.runner.recording import MAX_LOGS
from dockctl.sim.row import row_problem, saturation_problem, validation_problem

SUMMARY_BYTES = 1 << 28  # summary.json: aggregates and at most FAILED_KEPT rows
LINE_BYTES = 1 << 20  # one line of tracks.jsonl
NOTICES_SHOWN = 5  # skipped journal lines named one by one; the rest are counted

_SUMMARY = TypeAdapter(Summary)


def campaign_hash(c: Campaign) -> str:
    """The content hash that ties a run directory to its campaign (after --seed and --set)
    and to the numbers of the vehicle files it names (a file edited between a run and its
    resume would mix two vehicles)."""
    h = hashlib.sha256(c.model_dump_json().encode())
    for ref in campaign_vehicles(c):
        h.update(vehicle_model(ref).model_dump_json().encode())
    return h.hexdigest()


class StateError(DockctlError):
    """A run directory's state file that cannot be used (malformed, too large, not a file)."""


@contextlib.contextmanager
def _reading(path: Path) -> Iterator[None]:
    """Reading path: a file that cannot be read (or is refused) is a StateError naming it; a
    missing file is the caller's to handle (FileNotFoundError)."""
    try:
        yield
    except FileNotFoundError:
        raise
    except RefusedError as exc:
        raise StateError(str(exc)) from None
    except OSError as exc:
        raise StateError(f"{path}: cannot be read ({exc.strerror})") from None


def read_json(path: Path, limit: int) -> Any:
    """A JSON document from a regular file of at most limit bytes; StateError otherwise."""
    with _reading(path):
        data = read_bounded(path, limit)
    try:
        return json.loads(data)
    except (ValueError, RecursionError) as exc:  # JSON, UTF-8, or nesting too deep
        raise StateError(f"{path}: not valid JSON ({exc})") from None


def read_manifest(out_dir: Path, log_modes: tuple[str, ...]) -> dict[str, Any]:
    path = out_dir / MANIFEST
    m = read_json(path, MANIFEST_BYTES)
    problem = None
    if not isinstance(m, dict):
        problem = f"a {type(m).__name__}, not an object"
    elif not isinstance(m.get("campaign_sha256"), str):
        problem = "no campaign_sha256"
    elif m.get("logs") not in log_modes:
        problem = f"logs is {m.get('logs')!r}, not one of {', '.join(log_modes)}"
    elif type(m.get("cases")) is not int:
        problem = "no case count"
    elif "selected" in m and not _int_list(m["selected"]):
        problem = "selected is not a list of case indices"
    elif "max_logs" in m and not (type(m["max_logs"]) is int and m["max_logs"] >= 0):
        problem = "max_logs is not a count"
    elif m.get("log_format", LOG_FORMATS[0]) not in LOG_FORMATS:
        problem = f"log_format is {m['log_format']!r}, not one of {', '.join(LOG_FORMATS)}"
    if problem:
        raise StateError(f"{path}: not a dockctl run manifest ({problem})")
    return m


def checked_manifest(
    output: Path, campaign: Campaign, file: str | Path, options: Any
) -> dict[str, Any]:
    """The manifest of the run in output, if it was started from this campaign, selection
    and log options (runner.lifetime.Options); a RunError saying what differs otherwise."""
    try:
        manifest = read_manifest(output, LOG_MODES)
    except FileNotFoundError:
        raise RunError(f"{output}: no run to resume (no {MANIFEST})") from None
    if manifest["campaign_sha256"] != campaign_hash(campaign):
        raise RunError(
            f"{file}: not the campaign of the run in {output} (its content hash differs); "
            "resume with the same file, --seed, --set and vehicle files"
        )
    if manifest.get("selected") != options.selected:
        raise RunError(
            f"{output}: the run was started with other cases selected (--only, "
            "--failed-from); resume with the same selection"
        )
    if checked_logs(options.logs) not in (None, manifest["logs"]):
        raise RunError(f"--logs: the run in {output} was started with --logs {manifest['logs']}")
    if options.max_logs is not None and manifest["logs"] != "failures":
        raise RunError(
            f"--max-logs: the run in {output} keeps --logs {manifest['logs']}, not failures; "
            "resume without --max-logs"
        )
    if options.max_logs not in (None, manifest.get("max_logs", MAX_LOGS)):
        raise RunError(f"--max-logs: the run in {output} was started with {manifest['max_logs']}")
    started = manifest.get("log_format", LOG_FORMATS[0])
    if options.log_format not in (None, started):
        raise RunError(f"--log-format: the run in {output} was started with --log-format {started}")
    return manifest


def checked_format(log_format: str | None) -> str:
    if log_format is not None and log_format not in LOG_FORMATS:
        raise RunError(f"--log-format: {log_format!r} is not one of {', '.join(LOG_FORMATS)}")
    return log_format or LOG_FORMATS[0]


def checked_logs(logs: str | None) -> str | None:
    if logs is not None and logs not in LOG_MODES:
        raise RunError(f"--logs: {logs!r} is not one of {', '.join(LOG_MODES)}")
    return logs


def _int_list(v: Any) -> bool:
    return isinstance(v, list) and all(type(i) is int for i in v)


@dataclass(frozen=True)
class Owner:
    """What a line of tracks.jsonl must carry to count: its run's campaign hash (unless run
    is None) and the id and seed of the case at its index; case(i) is (id, seed) of this
    run's case i, None if it has no such case."""

    run: str | None
    case: Callable[[int], tuple[str, int] | None]

    @classmethod
    def of(cls, run: str, cases: Cases, selected: list[int] | None = None) -> Owner:
        keep = None if selected is None else frozenset(selected)

        def case(i: int) -> tuple[str, int] | None:
            if not 0 <= i < len(cases) or (keep is not None and i not in keep):
                return None
            return cases.id(i), cases.seed(i)

        return cls(run, case)

    def problem(self, entry: Any) -> str | None:
        if not isinstance(entry, dict):
            return f"a JSON {type(entry).__name__}, not an object"
        i = entry.get("index")
        if type(i) is not int:
            return f"index {i!r} is not a case index"
        if self.run is not None and entry.get("run") != self.run:
            return "written by another run (its campaign, --seed or --set differ)"
        expected = self.case(i)
        if expected is None:
            return f"index {i} is not a case of this run"
        if (entry.get("id"), entry.get("seed")) != expected:
            return f"not case {expected[0]} (seed {expected[1]}), which has index {i}"
        return None


RUN_AGAIN = "the cases of skipped lines run again"


def read_lines(
    path: Path, owner: Owner, then: str = RUN_AGAIN, raw: dict[int, bytes] | None = None
) -> tuple[dict[int, Any], list[str]]:
    """The tracks of tracks.jsonl that belong to owner's run, by index (a later line for a
    case replaces an earlier one), and a notice for the lines skipped, ending with what then
    happens to their cases; raw, if given, gets the line of each track as it is in the file."""
    entries: dict[int, Any] = {}
    skipped: list[str] = []
    try:
        with _reading(path):
            for n, line in _lines(path):
                got = _entry(line, owner)
                if isinstance(got, str):
                    skipped.append(f"{path}:{n}: skipped, {got}")
                else:
                    entries[got[0]] = got[1]
                    if raw is not None:
                        raw[got[0]] = line if line.endswith(b"\n") else line + b"\n"
    except FileNotFoundError:
        pass
    return entries, _summarised(skipped, then)


def _entry(line: bytes | None, owner: Owner) -> tuple[int, dict] | str:
    """A line's (index, track), or why it does not count."""
    if line is None:
        return f"longer than {LINE_BYTES:,} bytes"
    try:
        entry = json.loads(line)
    except ValueError:
        return "not JSON (cut off by a crash?)"
    except RecursionError:
        return "nested too deep to be a row"
    why = owner.problem(entry)
    if why is not None:
        return why
    entry = dict(entry)
    i = entry.pop("index")
    entry.pop("run", None)
    entry.pop("seed")  # a track is stored as {"id": ..., **track}
    why = _track_problem(entry)
    return (i, entry) if why is None else why


def _lines(path: Path) -> Iterator[tuple[int, bytes | None]]:
    """(line number, line) of a file, None for a line over LINE_BYTES (read no further)."""
    with open_regular(path) as f:
        n = 0
        while line := f.readline(LINE_BYTES + 1):
            n += 1
            if len(line) > LINE_BYTES:
                while line and not line.endswith(b"\n"):  # the rest of it
                    line = f.readline(LINE_BYTES)
                yield n, None
                continue
            yield n, line


def _summarised(skipped: list[str], then: str) -> list[str]:
    if not skipped:
        return []
    more = len(skipped) - NOTICES_SHOWN
    tail = [f"... and {more} more lines skipped"] if more > 0 else []
    return [*skipped[:NOTICES_SHOWN], *tail, then]


def _track_problem(track: dict[str, Any]) -> str | None:
    keys = ("t", "x", "y", "psi", "current", "platform")
    for k in keys:
        v = track.get(k)
        if not isinstance(v, list) or not all(type(a) in (int, float) for a in v):
            return f"not a track ({k} is not a list of numbers)"
    if len({len(track[k]) for k in keys[:4]}) != 1:
        return "not a track (t, x, y and psi differ in length)"
    return None


def drop_cut_line(path: Path) -> str | None:
    """Truncate a file of lines whose last line was cut off by a crash (no final newline) to its
    last whole line, so that the next row is not glued onto it; a notice if it was."""
    try:
        with _reading(path), open_regular(path) as f:
            size = os.fstat(f.fileno()).st_size
            if size == 0:
                return None
            f.seek(size - 1)
            if f.read(1) == b"\n":
                return None
            end = size
            while end > 0:  # back to the last newline, a block at a time
                start = max(0, end - 65536)
                f.seek(start)
                k = f.read(end - start).rfind(b"\n")
                if k >= 0:
                    end = start + k + 1
                    break
                end = start
    except FileNotFoundError:
        return None
    os.truncate(path, end)
    return f"{path}: its last line was cut off (a crash while writing); dropped"


def read_summary(out_dir: Path) -> Summary:
    """summary.json, checked to have the shape dockctl writes, key by key, its rows included
    (StateError otherwise): nothing in it reaches a report unchecked."""
    path = out_dir / SUMMARY_JSON
    with _reading(path):
        data = read_bounded(path, SUMMARY_BYTES)
    try:
        s = _SUMMARY.validate_json(data)
    except ValidationError as exc:
        e = exc.errors(include_url=False)[0]
        if e["type"] == "json_invalid":
            raise StateError(f"{path}: not valid JSON ({e['msg']})") from None
        problem = validation_problem(exc)
        if before := _earlier(data):
            problem = f"written by an earlier dockctl, before {before}: run it again"
    else:
        problem = _summary_problem(s)
    if problem:
        raise StateError(f"{path}: not a dockctl summary ({problem})")
    return s


def _earlier(data: bytes) -> str | None:
    """What an earlier dockctl's summary predates: the cases table (it kept every row in a
    list of `cases`) or the margins (its aggregate has none); None for any other file."""
    try:
        doc = json.loads(data)
    except (ValueError, RecursionError):
        return None
    if not isinstance(doc, dict):
        return None
    if isinstance(doc.get("cases"), list) and "table" not in doc:
        return "the cases table"
    aggregate = doc.get("aggregate")
    if "table" in doc and isinstance(aggregate, dict) and "margin" not in aggregate:
        return "the margins"
    return None


def _summary_problem(s: Summary) -> str | None:
    bad = ((k, row_problem(r)) for k, r in enumerate(s["failed_cases"]))
    problem = next((f"failed_cases.{k}: {p}" for k, p in bad if p), None)
    groups = [s["aggregate"], *(g for a in s["aggregate"]["by_axis"].values() for g in a.values())]
    for g in groups if problem is None else ():
        if p := saturation_problem(g["saturation"]):
            return f"aggregate: {p}"
    return problem


def read_table(out_dir: Path) -> Table:
    """A run's cases table, checked to be one dockctl wrote for a campaign (its schema and
    metadata): a StateError naming it otherwise; FileNotFoundError when there is none."""
    path = out_dir / TABLE
    with _reading(path), open_regular(path):
        pass  # a regular file, not a link to one
    try:
        table = Table(path)
        problem = table.problem()
    except TableError as exc:
        problem = str(exc)
    except (OSError, pa.ArrowException) as exc:
        problem = f"not readable as Parquet: {exc}"
    if problem:
        raise StateError(f"{path}: not a dockctl cases table ({problem})")
    return table


def read_report_tracks(out_dir: Path, table: Table) -> tuple[list[dict[str, Any]], list[str]]:
    """The tracks of a finished run's logged cases, in index order, for `dockctl report`,
    and a notice for the lines left out (that match no logged case, or are no track)."""
    logged = table.file.read(columns=["index", "id", "seed", "log"])
    logged = logged.filter(pc.is_valid(logged.column("log")))
    cols = [logged.column(k).to_pylist() for k in ("index", "id", "seed")]
    by_index = {i: (case_id, seed) for i, case_id, seed in zip(*cols, strict=True)}
    owner = Owner(None, by_index.get)
    left_out = "the plan view leaves out the cases of skipped lines"
    tracks, skipped = read_lines(out_dir / TRACKS, owner, then=left_out)
    return [tracks[i] for i in sorted(tracks)], skipped


def read_detail_cases(out_dir: Path) -> list[str]:
    """The cases a run's report details, from its resolved campaign (none if unreadable)."""
    try:
        doc = yaml.safe_load(read_bounded(out_dir / RESOLVED, yamlsrc.MAX_BYTES))
        return [str(c) for c in doc["report"]["detail_cases"]]
    except (OSError, ValueError, RecursionError, yaml.YAMLError, KeyError, TypeError):
        return []

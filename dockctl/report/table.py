"""The cases table: every case's summary row as one row of `cases.parquet` (Apache Parquet,
zstd), a typed column each, so that a campaign of a million cases is read by column and in
row groups, never as a million Python objects.

Columns, in order: `index`, `id`, `seed`, `success`, `outcome`, the row's numbers
(`time_to_dock_s`, ...), `param.PATH` for each swept and drawn parameter (its scenario
field's type; a list or mapping as JSON text), `ACTUATOR.fraction`, `.duration_s` and
`.peak_command` for each axis (then each thruster, where the campaign may use them), and
`log`, `error`, `log_error`. A missing number is null. `dockctl report DIR --csv` exports
the table with these names (runner.finished.write_csv).

The schema carries, under the key `dockctl`, the run's campaign hash and each parameter's
kind, so that a table (or a part of the journal, runner.journal) is tied to its run.
"""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from dockctl.campaign import Campaign
from dockctl.campaign.models import MAX_CASES
from dockctl.campaign.paths import SCENARIO_LEAVES
from dockctl.limits import THRUSTER_NAMES
from dockctl.rundir import TABLE
from dockctl.sim.core.vehicle import ACTUATORS
from dockctl.sim.result import MARGINS, SUCCESS_OUTCOMES
from dockctl.sim.row import ALL_OUTCOMES, CaseRow, Margins, Saturation, value_range


class _PandasAbsent:
    """A finder on sys.meta_path that answers `import pandas` with ImportError."""

    @staticmethod
    def find_spec(name: str, path: Any = None, target: Any = None) -> None:
        if name.partition(".")[0] == "pandas":
            raise ImportError("pandas left unloaded by dockctl")


def _pandas_unprobed() -> None:
    """pyarrow asks once a process whether pandas can be imported, at its first conversion
    (any pa.array), and imports it where it is installed (SALib needs it): 54 MB and a few
    tenths of a second in every dockctl process, for nothing dockctl asks of pandas. Asked
    while pandas cannot be imported, its answer is no; pandas stays importable (SALib
    imports it for itself, and pyarrow would where a conversion to pandas asked for it)."""
    if "pandas" in sys.modules:
        return
    sys.meta_path.insert(0, _PandasAbsent)
    try:
        pa.array([0])
    finally:
        sys.meta_path.remove(_PandasAbsent)


_pandas_unprobed()

ROW_GROUP = 16_384  # rows a row group: what a merge or a read holds at a time (5 MB)
ROW_BYTES = 4096  # a row's uncompressed bytes at most, on average (dockctl's: about 600)
CASES_AT_MOST = 100 * MAX_CASES  # the largest campaign max_cases allows
FORMAT = 3  # of the schema's dockctl metadata (2: the margins; 3: the controller)
NUMBERS = (
    "time_to_dock_s",
    "switch_time_s",
    "end_time_s",
    "landing_offset_m",
    "touchdown_speed_mps",
    "max_roll_rad",
    "max_pitch_rad",
    "max_lateral_deviation_m",
    "energy_j",
    "margin",
)
COUNTS = ("attempts", "diverged_step")
SATURATION = ("fraction", "duration_s", "peak_command")
TEXTS = ("controller", "log", "error", "log_error")
# what the report's figures draw of a row (Table.sample), beside its params and saturation
DRAWN = (
    *("id", "success", "outcome", "time_to_dock_s", "landing_offset_m", "energy_j", "margin"),
    "log",
)
_KINDS = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "str": pa.string()}


def _kind(path: str) -> str:
    """How a parameter's values are stored: float, int, bool, str, or json (anything else)."""
    leaf = SCENARIO_LEAVES.get(path)
    if leaf is None:
        return "json"
    types = set(get_args(leaf.annotation)) - {type(None)} or {leaf.annotation}
    if types == {bool}:
        return "bool"
    if types <= {int, float} and get_origin(leaf.annotation) is not tuple:
        return "float" if float in types else "int"
    if types == {str} or get_origin(leaf.annotation) is Literal:
        return "str"
    return "json"


def _may_use_thrusters(c: Campaign) -> bool:
    path = "propulsion.model"
    values = {c.base.propulsion.model, *c.sweep.get(path, [])}
    if c.monte_carlo and (d := c.monte_carlo.params.get(path)) is not None:
        values |= set(getattr(d, "values", ()))
    return "thrusters" in values


@dataclass(frozen=True)
class Layout:
    """The columns of a campaign's table: its parameters with their kinds, the actuators
    (then thrusters) with a saturation, and the run they belong to (its campaign hash)."""

    params: tuple[tuple[str, str], ...]
    saturation: tuple[str, ...]
    run: str

    @classmethod
    def of(cls, campaign: Campaign, run: str) -> Layout:
        drawn = list(campaign.monte_carlo.params) if campaign.monte_carlo else []
        paths = dict.fromkeys([*campaign.sweep, *drawn])  # a case's params, in their order
        thrusters = THRUSTER_NAMES if _may_use_thrusters(campaign) else ()
        return cls(tuple((p, _kind(p)) for p in paths), (*ACTUATORS, *thrusters), run)

    @functools.cached_property
    def schema(self) -> pa.Schema:
        fields = [
            ("index", pa.int64()),
            ("id", pa.string()),
            ("seed", pa.uint64()),
            ("success", pa.bool_()),
            ("outcome", pa.string()),
            *((n, pa.float64()) for n in NUMBERS),
            *((n, pa.int64()) for n in COUNTS),
            *((f"margin.{m}", pa.float64()) for m in MARGINS),
            *((f"param.{p}", _KINDS.get(k, pa.string())) for p, k in self.params),
            *((f"{a}.{s}", pa.float64()) for a in self.saturation for s in SATURATION),
            *((n, pa.string()) for n in TEXTS),
        ]
        meta = {"format": FORMAT, "run": self.run, "params": dict(self.params)}
        return pa.schema(fields, metadata={"dockctl": json.dumps(meta)})

    def batch(self, finished: Iterable[tuple[int, CaseRow]]) -> pa.RecordBatch:
        """The rows of finished (index, row) pairs as a record batch of this layout."""
        pairs = list(finished)
        rows = [r for _, r in pairs]
        cols: list[list[Any]] = [[i for i, _ in pairs]]
        cols += [[r[k] for r in rows] for k in ("id", "seed", "success", "outcome")]
        cols += [[r[k] for r in rows] for k in (*NUMBERS, *COUNTS)]
        cols += [[r["margins"][m] for r in rows] for m in MARGINS]
        for p, kind in self.params:
            values = [r["params"].get(p) for r in rows]
            cols.append([stored(v) for v in values] if kind == "json" else values)
        for a in self.saturation:
            sat = [r["saturation"].get(a) or {} for r in rows]
            cols += [[s.get(k) for s in sat] for k in SATURATION]
        cols += [[r.get(k) for r in rows] for k in TEXTS]
        return self.assembled(cols)

    def assembled(self, cols: list[list[Any]]) -> pa.RecordBatch:
        """A record batch of this layout from its columns' values, in the schema's order (a
        parameter of kind json as its JSON text)."""
        return pa.RecordBatch.from_arrays(
            [pa.array(c, f.type) for c, f in zip(cols, self.schema, strict=True)],
            schema=self.schema,
        )

    def rows(self, table: pa.Table | pa.RecordBatch) -> list[tuple[int, CaseRow]]:
        """(index, row) of each row of a table of this layout, as dockctl's rows are."""
        json_params = {p for p, k in self.params if k == "json"}
        out = []
        for d in table.to_pylist():
            params = {
                p: json.loads(v) if p in json_params and v is not None else v
                for p, v in ((p, d[f"param.{p}"]) for p, _ in self.params)
            }
            sat = {}
            for a in self.saturation:
                s = Saturation(**{k: d[f"{a}.{k}"] for k in SATURATION})
                if a in ACTUATORS or s["fraction"] is not None:  # a thruster the case has
                    sat[a] = s
            row = {"id": d["id"], "params": params, "seed": d["seed"]}
            row |= {k: d[k] for k in ("success", "outcome", *NUMBERS, *COUNTS)}
            margins = Margins(**{m: d[f"margin.{m}"] for m in MARGINS})
            row |= {"saturation": sat, "margins": margins, **{k: d[k] for k in TEXTS}}
            out.append((d["index"], CaseRow(**row)))
        return out


def stored(v: Any) -> str | None:
    """A parameter of kind json as the table holds it."""
    return None if v is None else json.dumps(v)


def layout_of(schema: pa.Schema) -> Layout | None:
    """The layout a table's schema was written with (None: not a dockctl table of this
    format); its saturation names read from its columns."""
    try:
        meta = json.loads(schema.metadata[b"dockctl"])
        params = tuple((str(p), str(k)) for p, k in meta["params"].items())
        run = str(meta["run"])
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    if meta.get("format") != FORMAT:
        return None
    names = [n.removesuffix(".fraction") for n in schema.names if n.endswith(".fraction")]
    layout = Layout(params, tuple(names), run)
    return layout if layout.schema.equals(schema, check_metadata=True) else None


class TableError(ValueError):
    """A Parquet file whose columns or metadata are not those of a dockctl cases table."""


def _not_a_table(schema: pa.Schema) -> str:
    """Why a Parquet file's schema is not a cases table this dockctl reads."""
    try:
        written = json.loads(schema.metadata[b"dockctl"]).get("format")
    except (KeyError, TypeError, ValueError, AttributeError):
        written = None
    if isinstance(written, int) and written != FORMAT:
        return f"written by another dockctl (table format {written}, this one reads {FORMAT})"
    return "its columns or metadata"


class Table:
    """A run's cases table read back by column (the cases in index order)."""

    def __init__(self, path: Path):
        self.path = path
        self.file = pq.ParquetFile(path)
        layout = layout_of(self.file.schema_arrow)
        if layout is None:
            raise TableError(_not_a_table(self.file.schema_arrow))
        self.layout = layout

    def __len__(self) -> int:
        return self.file.metadata.num_rows

    def close(self) -> None:
        self.file.close()

    def column(self, name: str) -> np.ndarray:
        """A column as numpy: numbers as float64 with NaN for null (counts too, when any is
        null), flags as bool, text as objects (None for null; one object per distinct text,
        not per row)."""
        if pa.types.is_string(self.file.schema_arrow.field(name).type):
            # read as the dictionary Parquet holds it: a million short texts (or nulls) are
            # never each made, which takes several times the column's size at its peak
            col = pq.ParquetFile(self.path, read_dictionary=[name]).read(columns=[name])
            d = col.column(0).unify_dictionaries().combine_chunks()
            values = np.array([*d.dictionary.to_pylist(), None], dtype=object)
            out = values[d.indices.fill_null(len(values) - 1).to_numpy()]
        else:
            col = self.file.read(columns=[name]).column(0)
            out = col.to_numpy()
        del col
        pa.default_memory_pool().release_unused()  # the pages read: not kept by the allocator
        return out

    def rows(self, positions: np.ndarray | list[int] | None = None) -> list[tuple[int, CaseRow]]:
        """(index, row) of the rows at positions (all rows when None), in that order, reading
        only the row groups that hold them."""
        if positions is None:
            return self.layout.rows(self.file.read())
        return self.layout.rows(self.take(positions))

    def take(self, positions: np.ndarray | list[int], columns: list[str] | None = None) -> pa.Table:
        """The rows at positions, in that order (with columns, those columns alone), read a
        row group at a time (the groups that hold them), so that memory holds one group and
        the rows taken."""
        at = np.asarray(positions, dtype=np.int64)
        if not len(at):
            empty = self.layout.schema.empty_table()
            return empty if columns is None else empty.select(columns)
        meta = self.file.metadata
        sizes = np.array([meta.row_group(g).num_rows for g in range(meta.num_row_groups)])
        starts = np.concatenate([[0], np.cumsum(sizes)])
        order = np.argsort(at, kind="stable")
        ordered = at[order]
        group = np.searchsorted(starts, ordered, side="right") - 1
        pieces = []
        for g in np.unique(group):
            local = ordered[group == g] - starts[g]
            group_rows = self.file.read_row_group(int(g), columns=columns)
            pieces.append(group_rows.take(pa.array(local)))
        back = np.empty(len(at), np.int64)
        back[order] = np.arange(len(at))
        return pa.concat_tables(pieces).take(pa.array(back))

    def problem(self, cases: int = CASES_AT_MOST) -> str | None:
        """Why the rows are not as dockctl writes them, or None: ids that are case ids of
        their index, each case once, outcomes dockctl's and success theirs, finite numbers, a
        log only at its case's own path; no more rows than cases, nor bytes than a row's
        share (checked on the metadata before a column is read: a few kilobytes of
        compressed Parquet can hold gigabytes). Read a column at a time."""
        meta = self.file.metadata
        n = meta.num_rows
        if n > cases:
            return f"{n:,} rows, more than a campaign of {cases:,} cases has"
        groups = (meta.row_group(g) for g in range(meta.num_row_groups))
        chunks = (g.column(k) for g in groups for k in range(g.num_columns))
        size = sum(chunk.total_uncompressed_size for chunk in chunks)
        if size > ROW_BYTES * (n + 256):
            return f"{size:,} bytes uncompressed, more than dockctl writes in {n:,} rows"
        t = self.file.read(columns=["index", "id", "success", "outcome", "log"])
        index, case_id = t.column("index"), t.column("id")
        if len(pc.unique(index)) != len(index):
            return "a case appears twice"
        if not _all(pc.match_substring_regex(case_id, _CASE_ID)):
            return "an id is not a case id (cNNNN and its swept values)"
        if not _all(
            pc.equal(pc.cast(pc.replace_substring_regex(case_id, _INDEX, r"\1"), pa.int64()), index)
        ):
            return "an id is not its index's case"
        outcome = t.column("outcome")
        if not _all(pc.is_in(outcome, pa.array(ALL_OUTCOMES))):
            return "an outcome is not one of dockctl's"
        won = pc.is_in(outcome, pa.array(sorted(SUCCESS_OUTCOMES)))
        if not _all(pc.equal(won, t.column("success"))):
            return "a success does not match its outcome"
        own = pc.binary_join_element_wise("logs/", case_id, ".mcap", "")
        if not _all(pc.or_kleene(pc.is_null(t.column("log")), pc.equal(t.column("log"), own))):
            return "a log is not its case's own (logs/ID.mcap)"
        for name in self.layout.schema.names:
            bounds = value_range(name)
            if self.layout.schema.field(name).type == pa.float64() or bounds:
                problem = _column_problem(name, self.file.read(columns=[name]).column(0), bounds)
                if problem:
                    return problem
        return None

    def sample(self, limit: int) -> list[dict[str, Any]]:
        """Every row, or limit of them evenly spaced when there are more (bounded work), with
        what the report's figures draw of a row: the fields DRAWN, its params and each axis's
        saturation fraction, as its CaseRow holds them (only those columns read: a row
        drawn is a third of a whole one)."""
        n = len(self)
        at = np.arange(n) if n <= limit else np.linspace(0, n - 1, limit).round().astype(int)
        params = [p for p, _ in self.layout.params]
        json_params = {p for p, k in self.layout.params if k == "json"}
        fractions = [f"{a}.fraction" for a in ACTUATORS]
        t = self.take(at, [*DRAWN, *(f"param.{p}" for p in params), *fractions])
        out = []
        for d in t.to_pylist():
            row = {k: d[k] for k in DRAWN}
            row["params"] = {
                p: json.loads(v) if p in json_params and v is not None else v
                for p, v in ((p, d[f"param.{p}"]) for p in params)
            }
            row["saturation"] = {a: {"fraction": d[f"{a}.fraction"]} for a in ACTUATORS}
            out.append(row)
        return out

    def positions(self, indices: Iterable[int]) -> np.ndarray:
        """Where the rows of these case indices are (those the table has), in index order."""
        index = self.column("index")
        want = np.unique(np.fromiter(indices, np.int64))
        at = np.searchsorted(index, want)
        at = at[at < len(index)]
        return at[np.isin(index[at], want)]

    def batches(self, size: int = ROW_GROUP) -> Iterator[pa.RecordBatch]:
        return self.file.iter_batches(batch_size=size)


_CASE_ID = r"^c\d{1,18}(_[A-Za-z0-9._+-]*)*$"  # what campaign.Cases names
_INDEX = r"^c(\d{1,18}).*$"


def _column_problem(
    name: str, col: pa.ChunkedArray, bounds: tuple[float, float] | None
) -> str | None:
    """A number column's: not finite, or outside bounds (what dockctl writes there)."""
    if col.type == pa.float64() and not _all(pc.or_kleene(pc.is_null(col), pc.is_finite(col))):
        return f"{name} is not a finite number"
    if bounds is None:
        return None
    lo, hi = (v.as_py() for v in pc.min_max(col).values())
    if lo is not None and not bounds[0] <= lo <= hi <= bounds[1]:
        return f"{name} holds a number dockctl does not write ({bounds[0]:g} to {bounds[1]:g})"
    return None


def _all(flags: pa.ChunkedArray | pa.Array) -> bool:
    """Every flag holds (a null does not)."""
    return pc.all(pc.fill_null(flags, False)).as_py() is not False


def rows_of(run_dir: Path) -> list[CaseRow]:
    """Every row of a run's table, in index order (for small runs, tests and scripts)."""
    return [r for _, r in Table(run_dir / TABLE).rows()]

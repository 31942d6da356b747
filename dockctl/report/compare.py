"""Two sets of cases compared (`dockctl compare`): two runs, or two values of a run's swept
axis (`scenarios/paper_vs_robust.yaml`: control.variant paper and robust).

They are paired by case when the pairing holds: two runs' cases of the same index with the
same id, seed and swept and drawn values; an axis's cases with the same seed and the same
values of every other parameter (a campaign with common random numbers). Then the comparison
is case by case (report.paired): the outcome transitions, the exact McNemar test, the paired
differences. Otherwise they are two samples, and the comparison says why.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from dockctl.errors import DockctlError
from dockctl.report import paired as stats
from dockctl.report.figures import figure, png, tidy
from dockctl.report.metrics import Columns, axis_groups
from dockctl.report.table import Table
from dockctl.sim.row import ALL_OUTCOMES

ALPHA = 0.05  # the level at which a difference in success counts (--alpha)
# the metrics compared, each over the cases where both sides have it: (key, label, docked only)
METRICS = (
    ("time_to_dock_s", "time to dock [s]", True),
    ("landing_offset_m", "landing offset [m]", True),
    ("energy_j", "energy [J]", False),
    ("margin", "least margin", False),
)


class CompareError(DockctlError):
    """Sides that cannot be compared as asked (an axis the run lacks, --paired that fails)."""


@dataclass(frozen=True)
class Side:
    """One side's cases: their identity, parameters, outcomes and metrics, as arrays."""

    label: str
    index: np.ndarray
    id: np.ndarray
    seed: np.ndarray
    params: dict[str, np.ndarray]  # by path
    outcome: np.ndarray
    success: np.ndarray
    metrics: dict[str, np.ndarray]  # by METRICS key, NaN where a case has none

    @classmethod
    def of(cls, table: Table, label: str, at: np.ndarray | None = None, drop: str = "") -> Side:
        """The cases of table at positions at (all when None), without parameter drop."""
        c = Columns(table, at)
        params = {p: c[f"param.{p}"] for p in c.params if p != drop}
        metrics = {k: c[k].astype(float) for k, _, _ in METRICS}
        return cls(
            label, c["index"], c["id"], c["seed"], params, c["outcome"], c["success"], metrics
        )

    def __len__(self) -> int:
        return len(self.index)

    def take(self, at: np.ndarray) -> Side:
        return Side(
            self.label,
            self.index[at],
            self.id[at],
            self.seed[at],
            {p: v[at] for p, v in self.params.items()},
            self.outcome[at],
            self.success[at],
            {k: v[at] for k, v in self.metrics.items()},
        )


def axis_sides(table: Table, label: str, path: str, values: list[str]) -> tuple[Side, Side]:
    """The cases of two values of a swept (or drawn from a set) parameter: those named, or
    the axis's two when it has two."""
    if path not in dict(table.layout.params):
        have = ", ".join(p for p, _ in table.layout.params) or "none"
        raise CompareError(f"{label}: {path} is not a parameter of this run (it has: {have})")
    groups = axis_groups(Columns(table), path)
    if not values:
        if len(groups) != 2:
            raise CompareError(
                f"{label}: {path} has {len(groups)} values ({', '.join(groups)}): name two, "
                f"--axis {path}=A,B"
            )
        values = list(groups)
    if len(values) != 2 or values[0] == values[1]:
        raise CompareError(f"--axis {path}=A,B: name two values of it")
    missing = [v for v in values if v not in groups]
    if missing:
        raise CompareError(
            f"{label}: {path} has no value {missing[0]} (it has: {', '.join(groups)})"
        )
    a, b = (np.flatnonzero(groups[v]) for v in values)
    return (
        Side.of(table, f"{path}={values[0]}", a, drop=path),
        Side.of(table, f"{path}={values[1]}", b, drop=path),
    )


@dataclass(frozen=True)
class Pairing:
    """Which case of B each paired case of A meets (positions), or why there is no pairing."""

    a: np.ndarray
    b: np.ndarray
    why_not: str | None = None

    @property
    def holds(self) -> bool:
        return self.why_not is None


def pair_runs(a: Side, b: Side) -> Pairing:
    """Two runs' cases of the same index, which must have the same id, seed and values."""
    if sorted(a.params) != sorted(b.params):
        return _none("their swept and drawn parameters differ")
    _, at_a, at_b = np.intersect1d(a.index, b.index, assume_unique=True, return_indices=True)
    if not len(at_a):
        return _none("they have no case index in common")
    checks = [("id", a.id, b.id), ("seed", a.seed, b.seed)]
    checks += [(p, a.params[p], b.params[p]) for p in a.params]
    for name, va, vb in checks:
        differs = np.flatnonzero(va[at_a] != vb[at_b])
        if len(differs):
            k = differs[0]
            what = "id" if name == "id" else "seed" if name == "seed" else f"value of {name}"
            return _none(
                f"case {a.id[at_a[k]]}: its {what} differs ({va[at_a[k]]} against "
                f"{vb[at_b[k]]}), so the draws are not the same"
            )
    return Pairing(at_a, at_b)


def pair_draws(a: Side, b: Side) -> Pairing:
    """Cases of two axis values with the same seed and the same other values."""
    keys_a, keys_b = _keys(a), _keys(b)
    if len(set(keys_a)) < len(keys_a) or len(set(keys_b)) < len(keys_b):
        return _none("cases of one value share a seed and values, which pairs none for sure")
    where_b = {k: j for j, k in enumerate(keys_b)}
    found = [(i, where_b[k]) for i, k in enumerate(keys_a) if k in where_b]
    if not found:
        return _none(
            "no case of one value has the seed and values of a case of the other (a "
            "campaign with common_random_numbers: true gives them the same)"
        )
    at_a, at_b = (np.array(x, dtype=np.int64) for x in zip(*found, strict=True))
    return Pairing(at_a, at_b)


def _keys(s: Side) -> list[tuple]:
    return list(zip(s.seed.tolist(), *(v.tolist() for v in s.params.values()), strict=True))


def _none(why: str) -> Pairing:
    return Pairing(np.empty(0, np.int64), np.empty(0, np.int64), why)


def compare(a: Side, b: Side, pairing: Pairing, alpha: float = ALPHA) -> dict[str, Any]:
    """The comparison of B against A: paired when pairing holds, else two samples."""
    if pairing.holds:
        left_out = (len(a) - len(pairing.a), len(b) - len(pairing.b))
        a, b = a.take(pairing.a), b.take(pairing.b)
        doc = _paired(a, b)
        doc["left_out"] = list(left_out)
    else:
        doc = _unpaired(a, b)
        doc["why_unpaired"] = pairing.why_not
    d, p = doc["success"]["difference"], doc["success"]["p_value"]
    verdict = "no significant difference" if p >= alpha else "better" if d > 0 else "worse"
    return {
        "a": _summary(a),
        "b": _summary(b),
        "paired": pairing.holds,
        **doc,
        "alpha": alpha,
        "verdict": verdict,
    }


def margins(a: Side, b: Side, pairing: Pairing) -> tuple[np.ndarray, np.ndarray]:
    """The least margins to draw: of the pairs that have both, or each side's own."""
    ma, mb = a.metrics["margin"], b.metrics["margin"]
    if not pairing.holds:
        return ma[np.isfinite(ma)], mb[np.isfinite(mb)]
    ma, mb = ma[pairing.a], mb[pairing.b]
    both = np.isfinite(ma) & np.isfinite(mb)
    return ma[both], mb[both]


def margins_figure(a: np.ndarray, b: np.ndarray, paired: bool, labels: tuple[str, str]) -> bytes:
    """The least margin under A against B, case by case (paired), or each side's histogram."""
    fig, ax = figure(5.0, 4.2 if paired else 3.0)
    if paired:
        for name, keep, colour in (
            ("docked under both", (a >= 0) & (b >= 0), "#2a9d55"),
            ("under B only", (a < 0) & (b >= 0), "#4c72b0"),
            ("under A only", (a >= 0) & (b < 0), "#e69f00"),
            ("under neither", (a < 0) & (b < 0), "#c0392b"),
        ):
            ax.scatter(a[keep], b[keep], s=6, color=colour, label=f"{name} ({keep.sum()})")
        ax.axhline(0.0, color="#555", lw=0.8, ls="--")
        ax.axvline(0.0, color="#555", lw=0.8, ls="--")
        ax.set(xlabel=f"least margin, A: {labels[0]}", ylabel=f"least margin, B: {labels[1]}")
        ax.legend(fontsize=7, loc="best")
    else:
        edges = np.histogram_bin_edges(np.concatenate([a, b]), bins=30)
        for values, label, colour in ((a, "A", "#e69f00"), (b, "B", "#4c72b0")):
            ax.hist(values, bins=edges, alpha=0.55, color=colour, label=f"{label} ({len(values)})")
        ax.axvline(0.0, color="#555", lw=0.8, ls="--")
        ax.set(xlabel="least margin (below 0: failed)", ylabel="cases")
        ax.legend(fontsize=7)
    ax.set_title("Least margin to a limit", loc="left", fontsize=10)
    tidy(ax)
    fig.tight_layout()
    return png(fig)


def _summary(s: Side) -> dict[str, Any]:
    k = int(s.success.sum())
    counts = Counter(s.outcome.tolist())
    return {
        "label": s.label,
        "cases": len(s),
        "succeeded": k,
        "success_rate": k / len(s) if len(s) else None,
        "outcomes": {o: counts[o] for o in ALL_OUTCOMES if counts[o]},
    }


def _paired(a: Side, b: Side) -> dict[str, Any]:
    n = len(a)
    sa, sb = a.success, b.success
    both, only_a = int(np.sum(sa & sb)), int(np.sum(sa & ~sb))
    only_b, neither = int(np.sum(~sa & sb)), int(np.sum(~sa & ~sb))
    d, ci = stats.rate_difference(
        both + only_a, n, both + only_b, n, stats.phi(both, only_a, only_b, neither)
    )
    transitions: dict[str, dict[str, int]] = {}
    for (oa, ob), k in sorted(
        Counter(zip(a.outcome.tolist(), b.outcome.tolist(), strict=True)).items()
    ):
        transitions.setdefault(oa, {})[ob] = k
    metrics = {}
    for key, _, docked in METRICS:
        va, vb = a.metrics[key], b.metrics[key]
        has = _has(va, a, docked) & _has(vb, b, docked)
        metrics[key] = stats.paired_difference(va[has], vb[has])
    return {
        "success": {
            "difference": d,
            "ci95": list(ci),
            "test": "exact McNemar",
            "p_value": stats.mcnemar_exact(only_a, only_b),
            "only_a": only_a,
            "only_b": only_b,
        },
        "transitions": transitions,
        "metrics": metrics,
    }


def _unpaired(a: Side, b: Side) -> dict[str, Any]:
    ka, kb = int(a.success.sum()), int(b.success.sum())
    if not len(a) or not len(b):
        raise CompareError(f"{a.label if not len(a) else b.label}: no case to compare")
    d, ci = stats.rate_difference(ka, len(a), kb, len(b))
    metrics = {}
    for key, _, docked in METRICS:
        va, vb = a.metrics[key], b.metrics[key]
        metrics[key] = stats.sample_difference(va[_has(va, a, docked)], vb[_has(vb, b, docked)])
    return {
        "success": {
            "difference": d,
            "ci95": list(ci),
            "test": "Fisher exact",
            "p_value": stats.fisher_exact(ka, len(a), kb, len(b)),
        },
        "metrics": metrics,
    }


def _has(values: np.ndarray, s: Side, docked: bool) -> np.ndarray:
    finite = np.isfinite(values)
    return finite & (s.outcome == "docked") if docked else finite


# --- the comparison as text (the terminal; the HTML page has the same tables) ---------------


def text_lines(doc: dict[str, Any]) -> list[str]:
    """The comparison for a terminal: what was compared and how, success, the verdict, the
    outcome transitions (paired) and the metrics' differences."""
    a, b, s = doc["a"], doc["b"], doc["success"]
    lines = [f"A: {a['label']} ({a['cases']} cases); B: {b['label']} ({b['cases']} cases)"]
    if doc["paired"]:
        skipped = doc["left_out"]
        lines.append(
            f"paired by case: {a['cases']} cases with the same seeds and values (common random "
            "numbers)"
            + (
                f"; left out, with no partner: {skipped[0]} of A, {skipped[1]} of B"
                if any(skipped)
                else ""
            )
        )
    else:
        lines.append(f"not paired: {doc['why_unpaired']}; compared as two samples")
    lo, hi = s["ci95"]
    lines.append(
        f"success: A {_pct(a['success_rate'])} ({a['succeeded']} of {a['cases']}), B "
        f"{_pct(b['success_rate'])} ({b['succeeded']} of {b['cases']}); B - A "
        f"{100 * s['difference']:+.1f} points (95% CI {100 * lo:+.1f} to {100 * hi:+.1f})"
    )
    if doc["paired"]:
        lines.append(
            f"exact McNemar test: {s['only_b']} succeeded under B only, {s['only_a']} under A "
            f"only: p = {_p(s['p_value'])}"
        )
    else:
        lines.append(f"Fisher's exact test: p = {_p(s['p_value'])}")
    lines.append(verdict_line(doc))
    lines += ["", *table_lines(*transition_table(doc) if doc["paired"] else outcome_table(doc))]
    lines += ["", *table_lines(*metric_table(doc))]
    return lines


def verdict_line(doc: dict[str, Any]) -> str:
    v, alpha = doc["verdict"], doc["alpha"]
    if v == "no significant difference":
        return f"no significant difference in success at the {alpha:g} level"
    return f"B is {v} than A (p < {alpha:g})"


def transition_table(doc: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Paired cases by their outcome under A (rows) and under B (columns)."""
    t = doc["transitions"]
    cols = [o for o in ALL_OUTCOMES if any(o in row for row in t.values())]
    rows = [[oa, *(str(t[oa].get(ob, 0)) for ob in cols)] for oa in ALL_OUTCOMES if oa in t]
    return ["outcome A \\ B", *cols], rows


def outcome_table(doc: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Each side's outcome counts (two samples have no transitions)."""
    oa, ob = doc["a"]["outcomes"], doc["b"]["outcomes"]
    names = [o for o in ALL_OUTCOMES if o in oa or o in ob]
    return ["outcome", "A", "B"], [[o, str(oa.get(o, 0)), str(ob.get(o, 0))] for o in names]


def metric_table(doc: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Each metric's difference B - A with its interval (over the cases both sides have)."""
    rows = []
    for key, label, docked in METRICS:
        m = doc["metrics"][key]
        ci = "-" if m["ci95"] is None else f"{_num(m['ci95'][0])} to {_num(m['ci95'][1])}"
        name = label + (" *" if docked else "")
        if doc["paired"]:
            rows.append([name, str(m["pairs"]), _num(m["mean"]), ci, _num(m["median"])])
        else:
            cases = " / ".join(map(str, m["cases"]))
            rows.append([name, cases, _num(m["mean"]), ci, _p(m["p_value"])])
    if doc["paired"]:
        head = ["B - A over pairs (* both docked)", "pairs", "mean", "95% CI", "median"]
    else:
        head = ["B - A, two samples (* docked)", "cases A / B", "mean", "95% CI", "Mann-Whitney p"]
    return head, rows


def table_lines(head: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[j]) for r in [head, *rows]) for j in range(len(head))]
    return [
        "  ".join(
            c.ljust(w) if j == 0 else c.rjust(w)
            for j, (c, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in [head, *rows]
    ]


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f}%"


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:+.4g}"


def _p(v: float | None) -> str:
    return "-" if v is None else f"{v:.3g}"

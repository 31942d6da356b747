"""Two runs, or two values of a swept axis, compared case by case (dockctl.compare)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dockctl.api.results import RunResult, checked_table
from dockctl.errors import DockctlError
from dockctl.fsutil import atomic_write_text, check_output
from dockctl.report import compare as compare_
from dockctl.runner.directory import refuse_overwriting


def compare(
    a: str | Path | RunResult,
    b: str | Path | RunResult | None = None,
    *,
    axis: str | None = None,
    paired: bool | None = None,
    alpha: float = compare_.ALPHA,
    html: str | Path | None = None,
) -> dict[str, Any]:
    """Compare run B against run A, or two values of one run's swept axis, as
    ``dockctl compare`` does: success (exact McNemar test on pairs, Fisher's on two samples),
    outcome transitions, and the metrics' differences.

    Parameters
    ----------
    a, b : str, Path or RunResult
        Two run directories; or only ``a`` with ``axis``.
    axis : str, optional
        ``PATH`` (an axis of two values) or ``PATH=V1,V2``: those values of a's axis.
    paired : bool, optional
        True: the cases must pair up (a DockctlError if they do not); False: compare as two
        samples; None: paired when they pair up.
    alpha : float
        The level at which a difference in success counts.
    html : str or Path, optional
        Also write the comparison's page there.

    Returns
    -------
    dict
        The comparison, as ``dockctl compare --json`` prints it: ``a``, ``b``, ``pairing``,
        ``success``, ``verdict``, ``metrics``, ...

    Raises
    ------
    DockctlError
        A directory that holds no run, an axis it does not have, cases that do not pair up
        when paired is True, or an html file that cannot be written.
    """
    if (axis is None) == (b is None):
        raise DockctlError("compare: give DIR_A and DIR_B, or one DIR with --axis PATH")
    dirs = [Path(getattr(x, "dir", x)) for x in (a, b) if x is not None]
    if html is not None:
        refuse_overwriting(Path(html), [], dirs)
    side_a, side_b, pairing = _sides(dirs, axis)
    if paired and not pairing.holds:
        raise DockctlError(f"--paired: the cases do not pair up: {pairing.why_not}")
    if paired is False:
        pairing = compare_.Pairing(pairing.a[:0], pairing.b[:0], "--unpaired")
    doc = compare_.compare(side_a, side_b, pairing, alpha)
    if html is not None:
        from dockctl.report.html import compare_page

        page = compare_page(doc, compare_.margins(side_a, side_b, pairing))
        _write(Path(html), page)
    return doc


def _sides(
    dirs: list[Path], axis: str | None
) -> tuple[compare_.Side, compare_.Side, compare_.Pairing]:
    """The two sides and how they pair: two runs by case index, an axis's values by draw."""
    if axis is not None:
        path, _, values = axis.partition("=")
        picked = [v for v in values.split(",") if v]
        a, b = compare_.axis_sides(checked_table(dirs[0]), str(dirs[0]), path, picked)
        return a, b, compare_.pair_draws(a, b)
    a, b = (compare_.Side.of(checked_table(d), str(d)) for d in dirs)
    return a, b, compare_.pair_runs(a, b)


def _write(path: Path, text: str) -> None:
    """A file the caller asked for: new, or an existing regular file (never a link)."""
    try:
        check_output(path)
        atomic_write_text(path, text)
    except OSError as exc:
        why = str(exc) if exc.strerror is None else f"{path}: cannot write ({exc.strerror})"
        raise DockctlError(why) from None

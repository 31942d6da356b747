"""Which cases a run runs: --only's ids, --failed-from's failed cases (with their exact seeds)."""

from __future__ import annotations

from pathlib import Path

import pyarrow.compute as pc

from dockctl.campaign import Campaign, Cases, Loaded, case_index, check_draws, load
from dockctl.campaign.controllers import BUILTIN, version_of
from dockctl.errors import ScenarioError
from dockctl.rundir import RESOLVED, SUMMARY_JSON
from dockctl.runner import state
from dockctl.runner.directory import RunError


def select_ids(campaign: Campaign, ids: list[str]) -> list[int]:
    """Indices of the cases named by id or by their cNNNN prefix (repeated or comma-separated
    arguments), in campaign order."""
    cases = Cases(campaign)
    wanted = [w.strip() for arg in ids for w in arg.split(",") if w.strip()]
    if not wanted:
        raise RunError("--only: names no case (ids or cNNNN prefixes, see dockctl cases)")
    for w in wanted:
        if cases.names_none(w):
            shown = w if len(w) <= 40 else f"{w[:40]}..."
            raise RunError(f"--only {shown}: no such case in {campaign.name} ({cases.id_range()})")
    return sorted({case_index(w) for w in wanted})


def select_failed(run_dir: Path, campaign: Campaign) -> list[int]:
    """Indices of the cases that failed in the run in run_dir, checked to be the same cases
    (id and seed) in campaign, so that they rerun with their exact seeds."""
    try:
        state.read_summary(run_dir)
        table = state.read_table(run_dir)
    except FileNotFoundError as exc:
        missing = Path(exc.filename or SUMMARY_JSON).name
        raise RunError(f"--failed-from {run_dir}: no {missing} (not a run directory?)") from None
    except state.StateError as exc:
        raise RunError(f"--failed-from: {exc}") from None
    t = table.file.read(columns=["id", "seed", "success"])
    t = t.filter(pc.invert(t.column("success")))
    failed = list(zip(t.column("id").to_pylist(), t.column("seed").to_pylist(), strict=True))
    cases = Cases(campaign)
    out = []
    for case_id, seed in failed:
        i = case_index(str(case_id))
        here = (cases.id(i), cases.seed(i)) if 0 <= i < len(cases) else None
        if here != (case_id, seed):
            raise RunError(
                f"--failed-from {run_dir}: case {case_id} (seed {seed}) is not a case of "
                f"{campaign.name} (another campaign or seed); rerun with the run's {RESOLVED}"
            )
        out.append(i)
    return sorted(out)


Request = tuple[str, Campaign, list[int] | None]  # file, campaign, selected case indices


def requests(
    files: list[Path],
    sets: list[str],
    seed: int | None = None,
    failed_from: Path | None = None,
    only: list[str] = (),
) -> list[Request]:
    """Every file loaded (with --set) and every selection resolved before anything runs: a
    mistake in the last file stops the whole command, with nothing written. Without files,
    --failed-from's run's resolved campaign. Raises ScenarioError (every problem of every
    file, each once) or another DockctlError."""
    files = list(files) or ([failed_from / RESOLVED] if failed_from is not None else [])
    problems: list[str] = []
    loaded = []
    for f in files:
        try:
            loaded.append(load(f, sets))
        except ScenarioError as exc:
            problems += [p for p in exc.problems if p not in problems]  # --set lines once
    for ld in loaded:
        problems += controller_problems(ld)
    if problems:
        raise ScenarioError(problems)
    out = []
    for f, ld in zip(files, loaded, strict=True):
        campaign = ld.campaign if seed is None else ld.campaign.model_copy(update={"seed": seed})
        if seed is not None:
            check_draws(campaign, ld.source)  # other draws
        selected = None if failed_from is None else select_failed(failed_from, campaign)
        if only:
            chosen = select_ids(campaign, list(only))
            selected = chosen if selected is None else sorted(set(selected) & set(chosen))
        out.append((str(f), campaign, selected))
    return out


def variants_flown(campaign: Campaign) -> dict[str, tuple[str, ...]]:
    """The controllers a campaign's cases fly, each with the first field that chooses it."""
    d = campaign.monte_carlo.params.get("control.variant") if campaign.monte_carlo else None
    chosen: dict[str, tuple[str, ...]] = {}
    for v in campaign.sweep.get("control.variant", []):
        chosen.setdefault(v, ("sweep", "control.variant"))
    for v in getattr(d, "values", None) or []:
        chosen.setdefault(v, ("monte_carlo", "params", "control.variant"))
    return chosen or {campaign.base.control.variant: ("base", "control", "variant")}


def plugins_flown(campaign: Campaign) -> list[str]:
    """The controllers a campaign's cases fly that are plugins, not the built-in two."""
    return [name for name in variants_flown(campaign) if name not in BUILTIN]


def controller_versions(campaign: Campaign) -> dict[str, str]:
    """Each controller the campaign flies, with its package and version (the summary's)."""
    return {name: version_of(name) for name in variants_flown(campaign)}


def controller_problems(ld: Loaded) -> list[str]:
    """The plugin controllers a campaign flies, each refused before any case runs when it
    does not conform (runner.conformance.preflight), located at the field that chooses it."""
    from dockctl.runner.conformance import preflight

    out = []
    flown = variants_flown(ld.campaign)
    for name in plugins_flown(ld.campaign):
        out += [ld.source.locate(flown[name], f"controller {name!r}: {p}") for p in preflight(name)]
    return out

"""Campaign files loaded and validated, and the shipped ones (dockctl.load, dockctl.examples)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dockctl import campaign as campaign_
from dockctl.campaign import examples as examples_
from dockctl.runner.select import requests


@dataclass(frozen=True)
class Campaign:
    """A campaign file loaded and validated, with its --set overrides, seed and selection.

    Attributes
    ----------
    file : str
        The file as named (``example:NAME`` for a shipped campaign).
    model : dockctl.campaign.Campaign
        The validated campaign (pydantic), every default filled in.
    selected : list of int or None
        The indices of the cases to run (``only``, ``failed_from``); None: all.
    """

    file: str
    model: campaign_.Campaign
    selected: list[int] | None = None
    _request: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def name(self) -> str:
        """The campaign's name (its run directory's default prefix)."""
        return self.model.name

    @property
    def case_count(self) -> int:
        """The cases it runs: the selected ones, or every case of the campaign."""
        if self.selected is not None:
            return len(self.selected)
        return campaign_.case_count(self.model)


def examples() -> dict[str, str]:
    """The campaigns shipped with dockctl, each with what it is for.

    Returns
    -------
    dict of str to str
        Name to the first sentence of its description; ``load("example:NAME")`` reads one.
    """
    return {name: examples_.summary(name) for name in examples_.names()}


def load(
    path: str | Path,
    *,
    set: Sequence[str] | None = None,  # noqa: A002 - the command's --set
    seed: int | None = None,
    only: Sequence[str] | None = None,
    failed_from: str | Path | None = None,
) -> Campaign:
    """Load and validate a campaign file, as ``dockctl validate`` and ``dockctl run`` do.

    Parameters
    ----------
    path : str or Path
        A campaign YAML file, or ``example:NAME`` for a shipped one.
    set : sequence of str, optional
        ``PATH=VALUE`` overrides (``dockctl run --set``), VALUE in YAML.
    seed : int, optional
        Another campaign seed.
    only : sequence of str, optional
        The case ids (or their ``cNNNN`` prefixes) to run.
    failed_from : str or Path, optional
        An earlier run's directory: only its failed cases, with their seeds.

    Returns
    -------
    Campaign
        The validated campaign and its selection.

    Raises
    ------
    ScenarioError
        Every problem of the file, one located line each (``file:line:col: field: message``).
    """
    return campaigns([path], set=set, seed=seed, only=only, failed_from=failed_from)[0]


def campaigns(
    paths: Sequence[str | Path],
    *,
    set: Sequence[str] | None = None,  # noqa: A002
    seed: int | None = None,
    only: Sequence[str] | None = None,
    failed_from: str | Path | None = None,
) -> list[Campaign]:
    """Several campaign files loaded at once, every problem of every file in one ScenarioError
    (the command refuses them all before anything runs); without paths, failed_from's own
    campaign. The other parameters are load's."""
    asked = {"set": list(set or []), "seed": seed, "only": list(only or [])}
    earlier = None if failed_from is None else Path(failed_from)
    files = [Path(p) for p in paths]  # example:NAME too: campaign.examples reads it
    loaded = requests(files, asked["set"], seed, earlier, asked["only"])
    request = {**asked, "failed_from": earlier}
    return [Campaign(f, c, s, {**request, "path": f}) for f, c, s in loaded]

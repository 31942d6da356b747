"""The notebook of examples/notebooks runs as it is, so that it cannot rot: executed cell by
cell in a fresh kernel, its figures drawn and its numbers the runs' own."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parent.parent / "examples" / "notebooks" / "campaign_tour.ipynb"


def test_the_notebook_runs_and_shows_its_campaign(tmp_path):
    shutil.copy(NOTEBOOK, tmp_path)
    nb = nbformat.read(tmp_path / NOTEBOOK.name, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert [o for o in outputs if o.output_type == "error"] == []
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(figures) == 3
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    summary = json.loads((tmp_path / "runs/notebook-paper/summary.json").read_text())
    agg = summary["aggregate"]
    assert f"docked {agg['succeeded']} of 200: {agg['success_rate']:.1%}" in text
    assert "paired: True | verdict: better" in text
    robust = json.loads((tmp_path / "runs/notebook-robust/summary.json").read_text())
    assert robust["campaign"]["controllers"] == {
        "robust": f"dockctl {summary['campaign']['dockctl_version']}"
    }


def test_the_notebook_is_kept_without_outputs():
    """Its outputs are made by running it, never committed stale."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")

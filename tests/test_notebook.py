"""``docs/notebooks/explore.ipynb`` runs from top to bottom (so it cannot rot) and is kept without outputs."""

from pathlib import Path

import nbformat
import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "notebooks" / "explore.ipynb"


def _code_cells(notebook):
    return [c for c in notebook.cells if c.cell_type == "code"]


def test_the_notebook_is_kept_without_outputs():
    cells = _code_cells(nbformat.read(NOTEBOOK, as_version=4))
    assert cells
    assert all(not c.outputs and c.execution_count is None for c in cells), \
        "strip the outputs: jupyter nbconvert --clear-output --inplace docs/notebooks/explore.ipynb"


@pytest.mark.slow
def test_the_notebook_runs(tmp_path):
    from nbclient import NotebookClient

    notebook = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(notebook, timeout=900, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()  # raises on a failing cell
    outputs = [o for c in _code_cells(notebook) for o in c.outputs]
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(figures) == 3  # the map, the scatter, the two maps
    printed = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "8 of 8 points, 0 failed" in printed
    scores = next(o["data"]["text/plain"] for o in outputs if "'map_score'" in o.get("data", {}).get("text/plain", ""))
    assert "'vsdns'" in scores and "'heldout_auc'" in scores

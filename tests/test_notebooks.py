"""The example notebooks (examples/*.ipynb) run from a clean kernel (nbclient), in an empty folder, and show
their figures; a cell that raises fails the test. The notebooks are committed without outputs."""

from __future__ import annotations

import nbformat
import pytest
from conftest import ROOT
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

NOTEBOOKS = sorted((ROOT / "examples").glob("*.ipynb"))


def execute(nb, cwd):
    """Run every cell in a fresh python3 kernel started in ``cwd``; raises CellExecutionError on a cell that raises."""
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    return nb


def test_the_three_notebooks_are_there():
    assert [p.name for p in NOTEBOOKS] == [
        "01_paper_machine.ipynb",
        "02_your_machine.ipynb",
        "03_optimize_and_compare.ipynb",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_and_shows_its_figures(path, tmp_path):
    nb = execute(nbformat.read(path, as_version=4), tmp_path)  # an empty folder: the packaged examples only
    plots = [c for c in nb.cells if c.cell_type == "code" and c.source.startswith("vsopt.plot_")]
    assert plots, "every example notebook draws at least one figure"
    for cell in plots:
        kinds = {k for out in cell.outputs for k in out.get("data", {})}
        assert "image/png" in kinds, (cell.source, kinds)  # the returned Figure is shown, not only its repr
    assert list(tmp_path.iterdir()) == []  # a notebook writes nothing unless asked


def test_a_cell_that_raises_fails_the_run(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("raise ValueError('cell 2 fails')")]
    with pytest.raises(CellExecutionError, match="cell 2 fails"):
        execute(nb, tmp_path)

"""Every tutorial notebook executes from top to bottom (they are committed without outputs) and asserts the numbers
its prose explains, so a regression fails the run instead of only changing a picture."""

import ast
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "tutorials").glob("*.ipynb"))
MIN_ASSERTS = 3


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    import nbclient
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    assert not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code"), "commit notebooks without outputs"
    nbclient.NotebookClient(notebook, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_asserts_its_results(path):
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    asserts = sum(isinstance(node, ast.Assert)
                  for cell in notebook.cells if cell.cell_type == "code"
                  for node in ast.walk(ast.parse(cell.source)))
    assert asserts >= MIN_ASSERTS, f"{path.name} has {asserts} assert statements in its code cells, fewer than {MIN_ASSERTS}"

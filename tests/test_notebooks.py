"""The notebooks in ``notebooks/`` run top to bottom without errors (each has its own asserts).

Executed with nbclient in a fresh kernel, in a temporary working directory, with a
non-interactive matplotlib backend.
"""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


def test_the_seven_notebooks_exist():
    assert [p.stem for p in NOTEBOOKS] == [
        "dem_loop",
        "gimbal_lock",
        "identify_inertia",
        "lecture_examples",
        "quickstart",
        "tennis_racket",
        "work_precision",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(path, as_version=4)
    assert notebook.cells[0].cell_type == "markdown" and "**Purpose.**" in notebook.cells[0].source
    client = NotebookClient(
        notebook,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute(env={**os.environ, "MPLBACKEND": "Agg"})
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors

"""The documentation's code: every Python block of a page runs, in order, in one namespace."""

import pathlib
import re

import pytest

DOCS = pathlib.Path(__file__).resolve().parent.parent / "docs"
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def _run_blocks(page):
    blocks = BLOCK.findall((DOCS / page).read_text())
    assert blocks
    namespace: dict = {"__name__": f"docs_{page}"}
    for block in blocks:
        exec(compile(block, f"docs/{page}", "exec"), namespace)


def test_conventions_page_runs():
    _run_blocks("conventions.md")


def test_solvers_page_runs():
    """The page's diffeqsolve call runs pasted alone (it once needed names from the README)."""
    _run_blocks("solvers.md")


@pytest.mark.slow  # five compilations of integrate (one per torque law), ~20 s on 2 idle cores
def test_custom_torque_how_to_runs():
    _run_blocks("custom_torque.md")

"""``python -m spinax.bench rotation --quick``: every operation printed against scipy-jax.

A subprocess, so that the benchmark can set ``SCIPY_ARRAY_API=1`` before scipy is imported
(this test process may have imported scipy already). A smoke run, not a timing.
"""

import math
import os
import subprocess
import sys

import pytest

from spinax.bench import _rotation


@pytest.mark.slow  # about 40 compilations (each operation for both libraries): ~25 s
def test_rotation_benchmark_prints_every_operation(tmp_path):
    scipy = pytest.importorskip("scipy")
    if tuple(int(p) for p in scipy.__version__.split(".")[:2]) < (1, 17):
        pytest.skip("scipy's Rotation runs on JAX from 1.17")
    env = {k: v for k, v in os.environ.items() if k != "SCIPY_ARRAY_API"}
    done = subprocess.run(
        [sys.executable, "-m", "spinax.bench", "rotation", "--quick", "--out", str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "CPU: " in done.stdout and "unavailable" not in done.stdout
    rows = {
        cells[0]: cells[1:]
        for line in done.stdout.splitlines()
        if line.startswith("| ") and not line.startswith(("| operation", "| ---"))
        for cells in [[c.strip() for c in line.strip("|").split("|")]]
    }
    assert list(rows) == list(_rotation.operations())
    for name, (ours, theirs, ratio) in rows.items():
        assert float(ours) > 0 and float(theirs) > 0, name
        assert math.isclose(float(ratio), float(theirs) / float(ours), rel_tol=0.05), name
    assert (tmp_path / "rotation.md").read_text().strip() in done.stdout

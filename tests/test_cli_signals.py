"""Ctrl-C (SIGINT) at any moment of ``spinax simulate``, run as the command in a subprocess:
exit status 130 with one line on stderr, no traceback or crash, the old output intact and no
temporary left (``tests/_sigint_driver.py`` sends the signal at each moment)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import spinax

SRC = str(Path(spinax.__file__).parents[1])
DRIVER = str(Path(__file__).with_name("_sigint_driver.py"))


def _scene(path: Path, dt: float) -> Path:
    """A one-body scene that steps (a body torque: no closed form) with the cheap LieEuler."""
    scene = {
        "inertia": {"moments": [1.0, 2.0, 3.0]},
        "torque": {"type": "body", "value": [0.0, 0.0, 0.1]},
        "initial": {"omega": [0.1, 2.0, 0.1]},
        "time": {"t0": 0.0, "t1": 1.0, "saves": 5},
        "solver": {"name": "LieEuler", "dt": dt},
    }
    path.write_text(json.dumps(scene))
    return path


@pytest.mark.parametrize(
    ("moment", "dt"),
    [("imports", 0.1), ("compilation", 0.1), ("stepping", 1e-4), ("writing", 0.1)],
)
def test_sigint_exits_130_and_keeps_the_old_file(tmp_path, moment, dt):
    scene = _scene(tmp_path / "scene.json", dt)
    target = tmp_path / "out.npz"
    target.write_bytes(b"the old trajectory")
    done = subprocess.run(
        [sys.executable, DRIVER, moment, str(scene), str(target)],
        env={**os.environ, "PYTHONPATH": SRC},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 130, done.stderr  # not -11 (SIGSEGV) nor 1
    assert "Traceback" not in done.stderr and "Segmentation" not in done.stderr, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[-1] == f"spinax simulate: {scene}: interrupted; nothing written", done.stderr
    assert target.read_bytes() == b"the old trajectory"
    # No temporary is left even before a next run (that would remove a killed writer's).
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz", "scene.json"]


def test_an_interrupt_once_the_outputs_are_written_says_so(tmp_path, monkeypatch, capsys):
    """In-process (no ``os._exit`` when ``argv`` is given): a Ctrl-C after the renames does not
    claim that nothing was written."""
    import numpy as np

    from spinax.cli import _simulate, main

    def finished(scene, meter=None):
        t = np.linspace(0.0, 1.0, 3)
        q = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
        return _simulate.Run(scene, None, t, q, np.zeros((3, 3)), "fake", 0, 0.0)

    def written_then_interrupted(*args):
        write_outputs(*args)
        raise KeyboardInterrupt

    write_outputs = _simulate.write_outputs
    monkeypatch.setattr(_simulate, "simulate", finished)
    monkeypatch.setattr(_simulate, "write_outputs", written_then_interrupted)
    scene, target = _scene(tmp_path / "scene.json", 0.1), tmp_path / "out.npz"
    target.write_bytes(b"the old trajectory")
    assert main(["simulate", str(scene), "--out", str(target)]) == 130
    err = capsys.readouterr().err
    assert err == f"spinax simulate: {scene}: interrupted; after writing its outputs\n"
    assert target.read_bytes()[:2] == b"PK"

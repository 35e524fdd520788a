"""The command's files and failures: one line and exit 1 for every bad input, never a traceback;
every output checked before any work, confined for scene files, written all or none with the
umask's mode; a SIGKILL mid-write leaves the old file and, after the next run, no temporary;
work limits, progress, both scene spellings, a fast ``--help``.

Runs that integrate use the built-in ``tennis-racket`` scene (exact path: cheap to compile).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _bad_trajectory_files import BAD_FILES

import spinax
from spinax.cli import _simulate, _work, main
from spinax.cli._builtin import BUILTIN
from spinax.cli._fit import _heartbeat
from spinax.io import load_trajectory

SRC = str(Path(spinax.__file__).parents[1])


def _scene(**changes):
    raw = json.loads(json.dumps(BUILTIN["tennis-racket"]))
    raw.pop("description")
    raw.pop("output")
    for dotted, value in changes.items():
        table, _, key = dotted.partition(".")
        if key:
            raw.setdefault(table, {})[key] = value
        else:
            raw[table] = value
    return raw


def fit_main(argv):
    return main(["fit", *argv])


def _one_line_failure(capsys, argv, *problems, status=1, run=main):
    assert run(argv) == status
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    assert all(p in lines[0] for p in problems), lines[0]
    return lines[0]


@pytest.fixture
def no_run(monkeypatch):
    """Make integrating fail loudly: a test using this shows that nothing ran."""

    def refuse(*args, **kwargs):
        raise ValueError("reached the simulation")

    monkeypatch.setattr(_simulate, "simulate", refuse)


def test_help_loads_no_jax():
    code = (
        "import sys; from spinax.cli import main; main(['--help']); main(['simulate', '--help']);"
        "print([m for m in ('jax', 'diffrax', 'equinox', 'optax') if m in sys.modules]);"
        "import spinax; from spinax import RigidBody;"  # names and subpackages load on use
        "print(spinax.solvers.__name__, spinax.models.State.__name__, RigidBody.__name__)"
    )
    env = {**os.environ, "PYTHONPATH": SRC}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-2:] == ["[]", "spinax.solvers State RigidBody"]
    assert "simulate SCENE" in done.stdout and "--vtk DIR" in done.stdout
    assert time.perf_counter() - start < 20  # the real figure, ~0.1 s, is in the README


@pytest.mark.parametrize(
    ("hyphen", "underscore"),
    [("heavy-top", "heavy_top"), ("del-valle-cylinder", "del_valle_cylinder"),
     ("tennis-racket", "tennis_racket"), ("free-asymmetric", "free_asymmetric")],
)  # fmt: skip
def test_both_scene_spellings(hyphen, underscore):
    a, _ = _simulate._load(hyphen)
    b, _ = _simulate._load(underscore)
    assert a.name == b.name == hyphen
    np.testing.assert_array_equal(a.omega0, b.omega0)


DEEP = 100_000
BAD_SCENES = {
    "deep.json": ("[" * DEEP + "]" * DEEP, "nests arrays or tables too deeply"),
    "deep.toml": ("a = " + "[" * DEEP + "]" * DEEP, "nests arrays or tables too deeply"),
    "nested.json": (json.dumps(_scene(**{"inertia.moments": [[[[[[[[1.0]]]]]]]]})), "expected"),
    "latin1.json": (b'{"name": "caf\xe9"}', "is not UTF-8 text"),
    "saves.json": (json.dumps(_scene(**{"time.saves": 10**9})), "past the limit", "--force"),
    "saves huge.json": (json.dumps(_scene(**{"time.saves": 10**400})), "time.saves", "from 2 to"),
    "max steps huge.json": (
        json.dumps(_scene(**{"solver.max_steps": 10**30})),
        "solver.max_steps",
        "from 1 to",
    ),
    "subnormal dt.json": (
        json.dumps(_scene(**{"solver.dt": 1e-320})),
        "solver.dt",
        "inf fixed steps",
    ),
    "t1 huge.json": (
        json.dumps(_scene(**{"time.t1": 1e308, "solver.dt": 1.0})),
        "solver.dt",
        "1e+308 fixed",
    ),
    "span.json": (
        json.dumps(_scene(**{"time.t0": -1e308, "time.t1": 1e308})),
        "time.t1",
        "overflows",
    ),
    "ts span.json": (json.dumps(_scene(time={"ts": [-1e308, 1e308]})), "time.ts", "overflows"),
    "dt.json": (json.dumps(_scene(**{"solver.dt": 1e-7, "solver.name": "RKMK4"})), "--force"),
    "inf.json": (json.dumps(_scene(**{"time.t1": 1e400})), "time.t1", "must be finite"),
    "bigint.json": (json.dumps(_scene(**{"time.t0": 10**400})), "time.t0", "must be finite"),
    "steps.json": (json.dumps(_scene(**{"solver.max_steps": 0})), "solver.max_steps"),
    "name.json": (json.dumps(_scene(name=[1] * 10**5)), "field 'name'", "(list)"),
}


@pytest.mark.parametrize("name", sorted(BAD_SCENES))
def test_bad_scene_files_fail_in_one_line(tmp_path, capsys, no_run, name):
    text, *problems = BAD_SCENES[name]
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    out = tmp_path / "x.npz"
    line = _one_line_failure(capsys, ["simulate", str(path), "--out", str(out)], *problems)
    assert line.startswith(f"spinax simulate: {path}: ") and len(line) < 400
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_max_steps_is_one_clear_line(tmp_path, capsys):
    path = tmp_path / "stiff.json"
    torque = {"type": "body", "value": [0.0, 0.0, 0.1]}  # no closed form: Tsit5 steps
    path.write_text(json.dumps(_scene(torque=torque, **{"solver.max_steps": 3})))
    _one_line_failure(
        capsys, ["simulate", str(path), "--out", str(tmp_path / "x.npz")],
        "scene field 'solver': auto stopped at max_steps = 3 before t1 = 20",
    )  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stiff.json"]


def test_every_output_is_checked_before_any_work(tmp_path, capsys, no_run, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("old.cfg").write_text("keep me")
    Path("a_dir").mkdir()
    Path("a_file").write_text("")
    scene = Path("s.json")
    cases = [
        (["--extxyz", "a_dir"], "--extxyz: 'a_dir' must end in .xyz or .extxyz"),
        (["--extxyz", "old.cfg"], "--extxyz: 'old.cfg' must end in .xyz or .extxyz"),
        (["--extxyz", "a_dir.xyz", "--out", "a_dir"], "--out: 'a_dir' must end in .npz or .csv"),
        (["--out", "x.h5"], "--out: 'x.h5' must end in .npz or .csv"),
        (["--vtk", "a_file"], "--vtk: 'a_file' exists and is not a directory"),
        (["--out", "no/such/dir/x.npz"], "directory 'no/such/dir' does not exist"),
        (["--out", "x.npz", "--vtk", "x.npz"], "two outputs are the same path"),
    ]
    for output, expected in ({"extxyz": "old.cfg"}, "must end in"), ({"path": "."}, "must end"):
        scene.write_text(json.dumps(_scene(output=output)))
        _one_line_failure(capsys, ["simulate", str(scene)], "scene field 'output.", expected)
    scene.write_text(json.dumps(_scene(output={"extxyz": "a_dir.xyz"})))
    Path("a_dir.xyz").mkdir()
    _one_line_failure(capsys, ["simulate", str(scene)], "'a_dir.xyz' is a directory")
    scene.write_text(json.dumps(_scene()))
    for flags, expected in cases:
        _one_line_failure(capsys, ["simulate", str(scene), *flags], expected)
    assert Path("old.cfg").read_text() == "keep me"
    assert sorted(os.listdir()) == ["a_dir", "a_dir.xyz", "a_file", "old.cfg", "s.json"]


def test_scene_files_write_only_beside_themselves_or_here(tmp_path, capsys, no_run, monkeypatch):
    for d in ("work", "scenes", "elsewhere"):
        (tmp_path / d).mkdir()
    monkeypatch.chdir(tmp_path / "work")
    scene = tmp_path / "scenes" / "s.json"
    outside = "is outside the scene file's directory and the working directory"
    refused = {
        "path": "../elsewhere/x.npz",
        "extxyz": str(tmp_path / "elsewhere" / "x.xyz"),
        "vtk": "../elsewhere/frames",
    }
    for key, path in refused.items():
        scene.write_text(json.dumps(_scene(output={key: path})))
        _one_line_failure(capsys, ["simulate", str(scene)], f"'output.{key}'", outside)
    scene.write_text(json.dumps(_scene(name="../elsewhere/evil")))  # the default NAME.npz
    _one_line_failure(capsys, ["simulate", str(scene)], "'output.path'", outside)
    allowed = [
        ({"path": str(tmp_path / "scenes" / "x.npz")}, []),  # beside the scene file
        ({"path": "sub.csv"}, []),  # the working directory
        (refused, ["--out", "../elsewhere/x.npz", "--extxyz", "../elsewhere/x.xyz",
                   "--vtk", "../elsewhere/frames"]),  # the command line may write anywhere
    ]  # fmt: skip
    for output, flags in allowed:
        scene.write_text(json.dumps(_scene(output=output)))
        _one_line_failure(capsys, ["simulate", str(scene), *flags], "reached the simulation")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["elsewhere", "s.json", "scenes", "work"]


def test_vtk_and_extxyz_from_the_command_line_with_the_umask_mode(tmp_path, capsys):
    old = tmp_path / "r.npz"
    old.write_text("old")
    old.chmod(0o644)
    umask = os.umask(0o027)
    try:
        argv = ["simulate", "tennis-racket", "--out", str(old), "--extxyz", str(tmp_path / "r.xyz")]
        assert main([*argv, "--vtk", str(tmp_path / "frames")]) == 0
    finally:
        os.umask(umask)
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'frames'} (201 VTK frames)" in out
    frames = sorted((tmp_path / "frames").iterdir())
    assert len(frames) == 201 and frames[0].name == "spinax_00000.vtk"
    assert len((tmp_path / "r.xyz").read_text().splitlines()) == 201 * (3 + 2)
    run = load_trajectory(old)
    assert run["q"].shape == (201, 3, 4)
    for path in (old, tmp_path / "r.xyz", frames[7]):
        assert path.stat().st_mode & 0o777 == 0o640
    assert not [p for p in tmp_path.rglob(".*")]  # no temporaries


def test_a_failed_write_changes_no_output(tmp_path, capsys, monkeypatch):
    old = tmp_path / "r.npz"
    old.write_text("old")

    def disk_full(path, *args, **kwargs):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(spinax.io, "write_extxyz", disk_full)
    argv = ["simulate", "tennis-racket", "--out", str(old), "--extxyz", str(tmp_path / "r.xyz")]
    _one_line_failure(capsys, argv, "r.xyz: No space left on device")
    assert old.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["r.npz"]


_PAUSE_IN_WRITE = """
import pathlib, sys, time
import numpy as np
marker = pathlib.Path(sys.argv[1])
def half_then_pause(f, **arrays):  # write part of the archive, then wait to be killed
    f.write(b"PK\\x03\\x04" + b"half an archive" * 1000)
    f.flush()
    marker.write_text("writing")
    time.sleep(600)
np.savez = half_then_pause
from spinax.cli import main
main(["simulate", "tennis-racket", "--out", sys.argv[2]])
"""


def test_sigkill_mid_write_keeps_the_old_file_and_the_next_run_leaves_no_temporary(
    tmp_path, capsys
):
    target = tmp_path / "racket.npz"
    target.write_bytes(b"the old trajectory")
    marker = tmp_path / "marker"
    env = {**os.environ, "PYTHONPATH": SRC}
    child = subprocess.Popen(
        [sys.executable, "-c", _PAUSE_IN_WRITE, str(marker), str(target)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 300
        while not marker.exists() and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marker.exists(), child.stderr.read() if child.poll() is not None else "timeout"
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    assert target.read_bytes() == b"the old trajectory"
    stray = [p.name for p in tmp_path.iterdir() if p.name.endswith(".spinax-tmp")]
    assert len(stray) == 1 and stray[0].startswith(f".racket.npz.{child.pid}-")

    assert main(["simulate", "tennis-racket", "--out", str(target)]) == 0
    capsys.readouterr()
    assert load_trajectory(target)["q"].shape == (201, 3, 4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["marker", "racket.npz"]


def test_work_estimate_refuses_hours_and_shows_progress_for_long_runs(tmp_path):
    from spinax.cli._outputs import Outputs
    from spinax.cli._scene import parse_scene

    npz = Outputs(Path("x.npz"), None, None)

    def work(**changes):
        return _work.estimate(parse_scene(_scene(**changes)), npz)

    hours = work(**{"solver.dt": 1e-7})  # 2e8 steps of 3 bodies
    assert hours.steps == 2 * 10**8 and "body-steps" in hours.refusal()
    wide = work(**{"time.saves": 10**9})
    assert "fewer times" in wide.refusal() and wide.output_bytes == 10**9 * 3 * 8 * 8
    long, short, adaptive = work(**{"solver.dt": 1e-4}), work(**{"solver.dt": 0.01}), work()
    assert long.refusal() is None and long.long and long.steps == 200_000
    assert not short.long and short.steps == 2000
    assert _work.progress_meter(short, quiet=False) is None  # short runs go without a meter
    assert _work.progress_meter(long, quiet=True) is None
    for meter in (_work.progress_meter(long, False), _work.progress_meter(adaptive, False)):
        assert type(meter).__name__ == "DelayedTqdmProgressMeter"
    assert "3 bodies, 200,000 fixed steps = 6e+05 body-steps, outputs ~" in long.describe()


def test_force_runs_past_the_output_limit(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_work, "BYTE_LIMIT", 1000)  # the tennis racket writes ~40 kB
    out = str(tmp_path / "r.npz")
    _one_line_failure(capsys, ["simulate", "tennis-racket", "--out", out], "--force")
    assert main(["simulate", "tennis-racket", "--out", out, "--force"]) == 0
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_fit_shows_unreadable_files_in_one_line(tmp_path, rng, capsys, name):
    path, problem = BAD_FILES[name](tmp_path, rng)
    line = _one_line_failure(capsys, [str(path)], problem, run=fit_main)
    assert line.startswith(f"spinax fit: {path}: ")


def test_fit_missing_file_is_one_line(tmp_path, capsys):
    path = tmp_path / "absent.csv"
    _one_line_failure(capsys, [str(path)], f"spinax fit: {path}: No such file", run=fit_main)


def test_fit_heartbeat_while_there_is_no_progress_bar(capsys):
    with _heartbeat(enabled=True, first=0.05, every=0.05):
        time.sleep(0.3)
    beats = capsys.readouterr().err.splitlines()
    assert len(beats) >= 2 and all(b.startswith("spinax fit: still fitting (") for b in beats)
    with _heartbeat(enabled=False, first=0.01):
        time.sleep(0.05)
    assert capsys.readouterr().err == ""

"""The ``spinax`` command: every subcommand on good input (exit 0, files where asked, known
numbers) and on bad input (a message naming the problem, non-zero exit, nothing written).

Commands run in-process through ``spinax.cli.main(argv)``; one test starts ``python -m spinax``.
The scene used for round trips has the shapes of the built-in ``tennis-racket-stepped`` scene
(3 bodies, RKMK4, 201 saved times) so that both share one compiled solve.
"""

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import diffrax as dfx
import numpy as np
import pytest

import spinax
from spinax._tolerance import UNIT_TOLERANCE
from spinax.cli import main
from spinax.cli._builtin import BUILTIN, EXAMPLE_TOML
from spinax.cli._scene import SceneError, parse_scene
from spinax.io import load_trajectory

# Steady spins about principal axes: q(t) = (cos(wt/2), sin(wt/2) e_k), ω constant.
SPINS = [[0.0, 0.0, 1.5], [1.5, 0.0, 0.0], [0.0, -0.8, 0.0]]
AXES = np.array([[0, 0, 1], [1, 0, 0], [0, -1, 0]], float)
RATES = np.array([1.5, 1.5, 0.8])

SCENE_TOML = """
name = "spins"
[inertia]
moments = [1.0, 2.0, 3.0]
[initial]
omega = [[0.0, 0.0, 1.5], [1.5, 0.0, 0.0], [0.0, -0.8, 0.0]]
[time]
t0 = 0.0
t1 = 20.0
saves = 201
[solver]
name = "RKMK4"
dt = 0.01
[output]
path = "{path}"
"""


def _steady(t):
    half = t[:, None] * RATES[None, :] / 2  # (T, N)
    return np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * AXES], -1)


def _scene_dict(**changes):
    raw = {
        "inertia": {"moments": [1.0, 2.0, 3.0]},
        "initial": {"omega": SPINS},
        "time": {"t0": 0.0, "t1": 20.0, "saves": 201},
        "solver": {"name": "RKMK4", "dt": 0.01},
    }
    for dotted, value in changes.items():
        table, _, key = dotted.partition(".")
        if value is None:
            raw[table].pop(key)
        else:
            raw.setdefault(table, {})[key] = value
    return raw


def test_help_reads_well(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    for command in ("demo", "simulate SCENE", "lecture", "bench", "fit FILE", "q^GB"):
        assert command in text
    assert main([]) == 0
    assert "commands:" in capsys.readouterr().out


def test_unknown_command_is_a_usage_error(capsys):
    assert main(["tumble"]) == 2
    assert "invalid choice: 'tumble'" in capsys.readouterr().err


def test_python_dash_m_spinax_is_the_same_command():
    done = subprocess.run(
        [sys.executable, "-m", "spinax", "simulate", "--list"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert set(done.stdout.split()) >= set(BUILTIN)


def test_lecture_prints_the_worked_examples(capsys):
    assert main(["lecture"]) == 0
    text = capsys.readouterr().out
    r = f"{1 / (2 * math.sqrt(2)):.4g}"
    expected = [
        "R^BG = R.T = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]",  # examples 1 and 3
        "v^G = [0, 0, 1]",
        "from_matrix gives [-45, 45, -45] degrees",  # example 2
        "gimbal lock at ξ = 60°: False, at ξ = 90°: True",  # example 4
        "q = [0.7071, 0, 0.7071, 0]",  # example 5
        "v' = [0, 0, -1]",
        "R = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]",
        "q^GB = [0, 1, 0, 0]",  # example 6
        "v^B = [0, -1, 0]",
        f"q̇ = ½ q ⊗ [0, ω^B] = [-{r}, 0, -{r}, 0]",  # example 7 and its erratum
        f"the lecture's answer [-{r}, 0, {r}, 0]",
        "ω̇^B = [2.1, 1.1, 0.2667]",  # example 8: (0.1 + (-1)(2)(2 - 3))/1 = 2.1, ...
    ]
    for line in expected:
        assert line in text, line
    assert text.count("\n8. ") == 1


def test_simulate_toml_to_npz_and_json_to_csv_round_trip(tmp_path, capsys):
    scene = tmp_path / "spins.toml"
    scene.write_text(SCENE_TOML.format(path=(tmp_path / "spins.npz").as_posix()))
    assert main(["simulate", str(scene)]) == 0
    assert "method RKMK4, 2000 steps" in capsys.readouterr().out
    npz = load_trajectory(tmp_path / "spins.npz")
    np.testing.assert_allclose(npz["t"], np.linspace(0, 20, 201), rtol=0, atol=1e-14)
    assert npz["q"].shape == (201, 3, 4) and npz["omega"].shape == (201, 3, 3)
    np.testing.assert_allclose(npz["q"], _steady(npz["t"]), atol=1e-12)
    np.testing.assert_allclose(npz["omega"], np.repeat(np.array(SPINS)[None], 201, 0))

    as_json = tmp_path / "spins.json"
    as_json.write_text(json.dumps(_scene_dict()))
    out = tmp_path / "sub" / "spins.csv"
    out.parent.mkdir()
    assert main(["simulate", str(as_json), "--out", str(out)]) == 0
    csv = load_trajectory(out)
    np.testing.assert_array_equal(csv["q"], npz["q"])  # CSV writes 17 significant digits
    np.testing.assert_array_equal(csv["omega"], npz["omega"])


def test_simulate_builtin_scene_and_extxyz(tmp_path, capsys):
    assert main(["simulate", "--list"]) == 0
    assert "tennis-racket-stepped" in capsys.readouterr().out
    out = tmp_path / "racket.npz"
    assert main(["simulate", "tennis-racket-stepped", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    drift = float(text.split("energy ")[1].split(",")[0])
    assert drift < 1e-9  # RKMK4 at dt = 0.01 over 20 s
    run = load_trajectory(out)
    w = run["omega"][:, 1, 1]  # the body near the intermediate axis flips: ω_y changes sign
    assert w[0] > 1.9 and w.min() < -1.9

    raw = {**BUILTIN["tennis-racket-stepped"], "output": {"extxyz": str(tmp_path / "r.xyz")}}
    (tmp_path / "r.json").write_text(json.dumps(raw))
    assert main(["simulate", str(tmp_path / "r.json"), "--out", str(tmp_path / "r.csv")]) == 0
    lines = (tmp_path / "r.xyz").read_text().splitlines()
    assert len(lines) == 201 * (3 + 2) and lines[0] == "3"
    assert load_trajectory(tmp_path / "r.csv")["q"].shape == (201, 3, 4)


def test_benchmark_scenes_are_built_in(capsys):
    from spinax import scenes
    from spinax.cli._simulate import _load

    assert main(["simulate", "--list"]) == 0
    listed = {line.split()[0] for line in capsys.readouterr().out.splitlines()[:-1]}
    assert listed == set(BUILTIN) | {name.replace("_", "-") for name in scenes.SCENES}
    scene, _ = _load("dzhanibekov")
    body, state0 = scene.built
    assert isinstance(state0, spinax.State) and state0.q.dtype == np.float64
    assert isinstance(body, spinax.RigidBody) and scene.solver == "auto" and scene.ts.size == 101
    np.testing.assert_array_equal(scene.omega0, np.asarray(scenes.dzhanibekov().state0.omega))


def test_example_scene_is_valid_and_documented(capsys):
    assert main(["simulate", "--example"]) == 0
    text = capsys.readouterr().out
    assert text == EXAMPLE_TOML
    import tomllib

    scene = parse_scene(tomllib.loads(text))
    assert scene.name == "bricks" and scene.omega0.shape == (3, 3) and scene.ts.size == 201


BAD = [
    ({"initial.omega": None}, "initial.omega", "missing"),
    ({"inertia.moments": [1.0, 2.0]}, "inertia.moments", "expected 3 numbers"),
    ({"inertia.moments": [1.0, -2.0, 3.0]}, "inertia.moments", "must be positive"),
    ({"inertia.moments": [1.0, 1.0, 3.0]}, "inertia", "triangle inequality"),
    ({"torque.type": "magnetic"}, "torque.type", "unknown type 'magnetic'"),
    ({"torque.type": "body"}, "torque.value", "missing"),
    ({"solver.name": "Euler-Cromer"}, "solver.name", "unknown solver 'Euler-Cromer'"),
    ({"solver.dt": -0.1}, "solver.dt", "must be a positive number"),
    ({"time.t1": -1.0}, "time.t1", "after t0"),
    ({"time.saves": 1}, "time.saves", "integer from 2 to"),
    ({"initial.q": [1.0, 1.0, 0.0, 0.0]}, "initial.q", "unit quaternions"),
    ({"initial.spin": 3}, "initial.spin", "unknown field"),
    ({"output.path": "out.hdf5"}, "output.path", "must end in .npz or .csv"),
    (
        {"initial.omega": [[1.0, 0, 0], [0, 1.0, 0]], "inertia.moments": [[1.0, 2, 2.5]] * 3},
        "initial",
        "different batch sizes [2, 3]",
    ),
    (
        {"torque.type": "body", "torque.value": [[0.0, 0, 1]] * 2},
        "initial",
        "inertia, torque and initial give different batch sizes [2, 3]",
    ),
]


@pytest.mark.parametrize(("changes", "field", "problem"), BAD)
def test_simulate_bad_scene_names_field_and_writes_nothing(
    tmp_path, capsys, changes, field, problem
):
    scene = tmp_path / "bad.json"
    scene.write_text(json.dumps(_scene_dict(**changes)))
    out = tmp_path / "never.npz"
    assert main(["simulate", str(scene), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"scene field '{field}'" in err and problem in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


def test_simulate_bad_files(tmp_path, capsys):
    broken = tmp_path / "broken.toml"
    broken.write_text("[inertia\nmoments = 1")
    assert main(["simulate", str(broken)]) == 1
    assert "is not valid TOML" in capsys.readouterr().err
    assert main(["simulate", str(tmp_path / "absent.json")]) == 1
    assert "cannot read" in capsys.readouterr().err
    assert main(["simulate", "no-such-scene"]) == 1
    assert "neither a .toml/.json file nor a built-in scene" in capsys.readouterr().err
    assert main(["simulate"]) == 2


def test_simulate_solver_without_error_estimate_needs_dt(tmp_path, capsys):
    scene = tmp_path / "adaptive.json"
    scene.write_text(json.dumps(_scene_dict(**{"solver.name": "Spiral", "solver.dt": None})))
    assert main(["simulate", str(scene), "--out", str(tmp_path / "x.npz")]) == 1
    assert "scene field 'solver': Spiral" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_demo_writes_table_and_charts(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "flips at t ≈" in text
    rows = {line.split()[0]: line.split() for line in text.splitlines() if "e-" in line}
    angle_rkmk4 = float(rows["RKMK4"][-4])
    assert angle_rkmk4 < 1e-7  # 4th order at dt = 0.01 against the exact flow
    assert int(rows["RKMK4"][-5]) == 2000
    assert 0 < float(rows["Spiral,"][-4]) < 1e-2
    names = sorted(p.name for p in out.iterdir())
    assert names == ["accuracy.txt", "exact.npz", "omega.png", "polhode.png", "triads.png"]
    assert all((out / n).stat().st_size > 1000 for n in names if n.endswith(".png"))
    exact = load_trajectory(out / "exact.npz")
    assert exact["q"].shape == (401, 4, 4)
    assert (out / "accuracy.txt").read_text().startswith("solver")


def test_demo_without_matplotlib_prints_table_and_skips_charts(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert main(["demo", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "charts skipped: matplotlib is not installed" in text and "RKMK4" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["accuracy.txt", "exact.npz"]


def test_demo_bad_out_directory(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["demo", "--out", str(blocker / "demo")]) == 1
    assert "cannot create" in capsys.readouterr().err


def test_fit_is_delegated(tmp_path, capsys):
    assert main(["fit", "--help"]) == 0
    assert "usage: spinax fit" in capsys.readouterr().out
    assert main(["fit", str(tmp_path / "absent.csv")]) == 1
    assert "spinax fit:" in capsys.readouterr().err


def test_bench_is_delegated(capsys):
    if importlib.util.find_spec("spinax.bench") is None:
        assert main(["bench", "--help"]) == 1
        assert "spinax bench: not available" in capsys.readouterr().err
    else:
        assert main(["bench", "--help"]) == 0
        assert "usage" in capsys.readouterr().out


def test_scene_paths_are_relative_to_the_working_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = Path("s.toml")
    scene.write_text(SCENE_TOML.format(path="rel.csv"))
    assert main(["simulate", str(scene)]) == 0
    assert "wrote rel.csv" in capsys.readouterr().out
    assert load_trajectory(tmp_path / "rel.csv")["q"].shape == (201, 3, 4)


@pytest.mark.parametrize("off", [0.5, 2.0])
def test_scene_files_and_integrate_share_one_unit_tolerance(off):
    """A scene's q and integrate's state0 are held to the same ``||q| − 1|``: just inside the
    tolerance both accept, just outside both refuse."""
    q = [1.0 + off * UNIT_TOLERANCE, 0.0, 0.0, 0.0]
    try:
        parse_scene(_scene_dict(**{"initial.q": q}))
        scene_accepts = True
    except SceneError as error:
        scene_accepts = False
        assert "unit quaternions" in str(error)
    body = spinax.RigidBody(spinax.models.PrincipalMoments(np.array([1.0, 2.0, 3.0])))
    state = spinax.State(np.array([q]), np.array([[0.1, 0.2, 0.3]]))
    integrate_accepts = bool(spinax.valid_bodies(body, state)[0])
    assert scene_accepts == integrate_accepts == (off < 1)


def test_help_answers_without_importing_jax():
    """``--help`` of the command and of every subcommand answers before JAX is imported."""
    script = (
        "import sys\nfrom spinax.cli import main\n"
        "for argv in ([], ['demo', '--help'], ['simulate', '--help'], ['fit', '--help'],"
        " ['bench', '--help']):\n"
        "    assert main(argv) == 0, argv\n"
        "    assert 'jax' not in sys.modules, argv\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_simulate_rk4_keeps_unit_quaternions_so_its_run_is_written(tmp_path, capsys):
    """Plain RK4 drifts off |q| = 1 (past the writer's 1e-6 here, so save_trajectory refuses
    integrate's output, saying why); the command's "RK4" is renormalised and is written."""
    omega = [0.1, 5.0, 0.1]
    body = spinax.RigidBody(spinax.models.PrincipalMoments(np.array([1.0, 2.0, 3.0])))
    state = spinax.State(np.array([1.0, 0.0, 0.0, 0.0]), np.array(omega))
    ts = np.linspace(0.0, 20.0, 11)
    sol = spinax.integrate(
        body, state, 0.0, 20.0, 0.1, solver=spinax.solvers.RK4(), saveat=dfx.SaveAt(ts=ts)
    )
    drift = np.max(np.abs(np.linalg.norm(sol.ys.q, axis=-1) - 1))
    assert drift > 1e-6  # the premise: plain RK4 at this dt leaves the unit sphere
    with pytest.raises(ValueError, match=r"wrap it in spinax\.Renormalise"):
        spinax.io.save_trajectory(tmp_path / "plain.npz", ts, sol.ys.q)

    scene = tmp_path / "rk4.json"
    scene.write_text(json.dumps({
        "initial": {"omega": omega}, "time": {"t0": 0.0, "t1": 20.0, "saves": 11},
        "solver": {"name": "RK4", "dt": 0.1},
    }))  # fmt: skip
    assert main(["simulate", str(scene), "--out", str(tmp_path / "rk4.npz")]) == 0
    assert "method Renormalise(RK4), 200 steps" in capsys.readouterr().out
    q = load_trajectory(tmp_path / "rk4.npz")["q"]
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=1e-14)


_CACHE_PROBE = """
import sys, jax, jax.numpy as jnp
from spinax.cli import main
assert main(sys.argv[1:]) == 0  # the command's own set-up turns the cache on
print(float(jax.jit(lambda x: jnp.sin(x) @ x)(jnp.ones(3))))
"""


def test_the_command_fills_the_compilation_cache(tmp_path):
    """In a fresh process (JAX sets its cache up once per process): the command points JAX's
    persistent cache at $XDG_CACHE_HOME/spinax/jax, where compiled programs then appear."""
    import os

    env = {**os.environ, "SPINAX_NO_CACHE": "", "XDG_CACHE_HOME": str(tmp_path)}
    run = subprocess.run(
        [sys.executable, "-c", _CACHE_PROBE, "simulate", "--list"],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "tennis-racket" in run.stdout  # the command ran: the built-in scenes were listed
    assert any((tmp_path / "spinax" / "jax").iterdir())


def test_no_cache_option_and_environment_turn_the_cache_off(monkeypatch, tmp_path, capsys):
    from spinax.cli import _cache

    calls = []
    monkeypatch.setattr(_cache, "enable", lambda no_cache=False: calls.append(no_cache))
    assert main(["--no-cache", "simulate", "--list"]) == 0
    assert main(["simulate", "--list"]) == 0
    assert main(["simulate", "--list", "--no-cache"]) == 0  # after the command too
    assert main(["--no-cache", "fit", "--help"]) == 0  # answered before anything compiles
    assert calls == [True, False, True]
    monkeypatch.undo()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("SPINAX_NO_CACHE", "1")
    assert _cache.enable() is None
    monkeypatch.setenv("SPINAX_NO_CACHE", "")
    assert _cache.enable(no_cache=True) is None
    assert not (tmp_path / "spinax").exists()  # nothing created, JAX's settings untouched


def test_cache_folder_follows_xdg_and_home(monkeypatch, tmp_path):
    from spinax.cli._cache import cache_dir, disabled_by_environment

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == tmp_path / "spinax" / "jax"
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "spinax" / "jax"
    for value, off in (("1", True), ("yes", True), ("0", False), ("", False), ("false", False)):
        monkeypatch.setenv("SPINAX_NO_CACHE", value)
        assert disabled_by_environment() is off

"""``spinax simulate``: build a scene's body, state and solver, integrate, write the trajectory."""

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._scene import Scene, SceneError, parse_scene, read_scene_file

_DIFFRAX_SOLVERS = ("Tsit5", "Dopri5", "Dopri8", "Bosh3", "Heun", "Midpoint", "Ralston", "Euler")


@dataclass(frozen=True)
class Run:
    """A finished simulation: saved times, ``q (T, *batch, 4)``, ``ω (T, *batch, 3)``."""

    scene: Scene
    body: object
    t: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    method: str
    steps: int
    seconds: float


def _inertia(scene: Scene):
    import jax.numpy as jnp

    from .. import InertiaTensor, PrincipalMoments, Sphere, SymmetricTop

    spec = {k: jnp.asarray(v) for k, v in scene.inertia.items()}
    try:
        if "moments" in spec:
            return PrincipalMoments(spec["moments"])
        if "tensor" in spec:
            return InertiaTensor(spec["tensor"])
        if "sphere" in spec:
            return Sphere(spec["sphere"])
        return SymmetricTop(spec["transverse"], spec["axial"])
    except ValueError as error:
        raise SceneError("inertia", str(error)) from None


def _torque(scene: Scene):
    import jax.numpy as jnp

    from .. import models

    spec = {k: (jnp.asarray(v) if k != "type" else v) for k, v in scene.torque.items()}
    kind = spec.pop("type")
    if kind == "damping" and spec["coefficient"].ndim == 1:
        spec["coefficient"] = spec["coefficient"][:, None]  # one isotropic c per body
    law = {
        "none": models.NoTorque,
        "body": models.BodyTorque,
        "global": models.GlobalTorque,
        "damping": models.Damping,
        "proportional_damping": models.ProportionalDamping,
        "gravity": models.Gravity,
    }[kind]
    try:
        return law(**spec)
    except ValueError as error:
        raise SceneError("torque", str(error)) from None


def solver_from_name(name: str):
    """``None`` for ``"auto"``, a ``spinax.solvers`` class by name, or a diffrax solver wrapped
    in ``Renormalise`` (it does not keep ``|q| = 1`` by itself)."""
    import inspect

    import diffrax as dfx

    from .. import Renormalise, solvers

    if name == "auto":
        return None
    own = {
        n: c
        for n, c in vars(solvers).items()
        if inspect.isclass(c) and not n.startswith("Abstract") and n != "SlerpInterpolation"
    }
    if name in own:
        return own[name]()
    if name in _DIFFRAX_SOLVERS:
        return Renormalise(getattr(dfx, name)())
    known = ", ".join(["auto", *sorted(own), *_DIFFRAX_SOLVERS])
    raise SceneError("solver.name", f"unknown solver {name!r} (one of {known})")


def simulate(scene: Scene) -> Run:
    """Integrate ``scene`` at its saved times (float64); raises ``SceneError`` on bad input."""
    import diffrax as dfx
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    from .. import RigidBody, State, integrate

    if scene.built is None:
        body = RigidBody(_inertia(scene), _torque(scene))
        state0 = State(jnp.asarray(scene.q0), jnp.asarray(scene.omega0))
    else:
        body, state0 = scene.built
    solver = solver_from_name(scene.solver)
    ts = jnp.asarray(scene.ts)
    span = float(scene.ts[-1] - scene.ts[0])
    if scene.dt is None:
        controller = dfx.PIDController(rtol=scene.rtol, atol=scene.atol)
        max_steps = 100_000
    else:
        controller = dfx.ConstantStepSize()
        max_steps = max(4096, math.ceil(span / scene.dt) + 16)
    start = time.perf_counter()
    try:
        sol = integrate(
            body,
            state0,
            ts[0],
            ts[-1],
            scene.dt,
            solver=solver,
            saveat=dfx.SaveAt(ts=ts),
            stepsize_controller=None if solver is None else controller,
            max_steps=max_steps,
        )
        q, omega = np.asarray(sol.ys.q), np.asarray(sol.ys.omega)
    except (ValueError, TypeError, RuntimeError) as error:  # bad solver/scene, max_steps, ...
        raise SceneError(
            "solver", f"{scene.solver}: {str(error).strip().splitlines()[0]}"
        ) from None
    seconds = time.perf_counter() - start
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(omega))):
        raise SceneError("solver", f"{scene.solver} produced non-finite values (smaller dt?)")
    steps = int(np.max(np.asarray(sol.stats.get("num_steps", 0))))
    return Run(scene, body, np.asarray(scene.ts), q, omega, sol.stats["method"], steps, seconds)


def write_run(run: Run, out: str | None) -> list[Path]:
    """Write the trajectory (``.npz``/``.csv``, bodies first) and an optional extended XYZ."""
    from ..io import save_trajectory, write_extxyz

    path = out or run.scene.output.get("path") or f"{run.scene.name}.npz"
    if Path(path).suffix not in (".npz", ".csv"):
        raise SceneError("--out", f"{path!r} must end in .npz or .csv")
    batched = run.q.ndim == 3
    q = np.moveaxis(run.q, 0, 1) if batched else run.q
    omega = np.moveaxis(run.omega, 0, 1) if batched else run.omega
    written = [save_trajectory(path, run.t, q, omega)]
    if "extxyz" in run.scene.output:
        frames = run.q if batched else run.q[:, None]
        written.append(write_extxyz(run.scene.output["extxyz"], frames, times=run.t))
    return written


def _benchmark_scene(name: str) -> Scene:
    """A ``spinax.scenes`` benchmark scene: its body and state, 101 saved times over its span,
    the default solver (exact where a closed form exists)."""
    from .. import scenes

    made = scenes.scene(name)
    return Scene(
        name=name,
        inertia={},
        torque={},
        q0=np.asarray(made.state0.q),
        omega0=np.asarray(made.state0.omega),
        ts=np.linspace(*made.span, 101),
        solver="auto",
        dt=None,
        rtol=1e-8,
        atol=1e-8,
        output={},
        built=(made.body, made.state0),
    )


def _load(scene_or_file: str) -> Scene:
    from .. import scenes
    from ._builtin import BUILTIN

    if scene_or_file in BUILTIN:
        return parse_scene(BUILTIN[scene_or_file], default_name=scene_or_file)
    if scene_or_file in scenes.SCENES:
        return _benchmark_scene(scene_or_file)
    path = Path(scene_or_file)
    if path.suffix not in (".toml", ".json"):
        names = ", ".join([*BUILTIN, *scenes.SCENES])
        raise SceneError(
            "file",
            f"{scene_or_file!r} is neither a .toml/.json file nor a built-in scene ({names})",
        )
    return parse_scene(read_scene_file(path), default_name=path.stem)


def _summary(run: Run) -> str:
    from .. import analysis, models

    q, omega = run.q, run.omega
    n = 1 if q.ndim == 2 else q.shape[1]
    lines = [
        f"spinax simulate: {run.scene.name}: {n} bod{'y' if n == 1 else 'ies'}, "
        f"t = {run.t[0]:g} .. {run.t[-1]:g} ({run.t.size} saved times)",
        f"  method {run.method}, {run.steps} steps, {run.seconds:.2f} s (with compilation)",
    ]
    if isinstance(run.body.torque, models.NoTorque):
        states = models.State(q, omega)
        energy = np.asarray(analysis.kinetic_energy(states, run.body))
        momentum = np.asarray(analysis.angular_momentum_norm(states, run.body))
        drift_e = np.max(np.abs(energy / energy[:1] - 1))
        drift_l = np.max(np.abs(momentum / momentum[:1] - 1))
        lines.append(f"  max relative drift: energy {drift_e:.2e}, |L| {drift_l:.2e}")
    return "\n".join(lines)


def run_simulate(scene_or_file: str | None, *, out=None, list_=False, example=False) -> int:
    """The ``spinax simulate`` command; returns the exit status."""
    from ._builtin import BUILTIN, EXAMPLE_TOML

    if list_:
        from .. import scenes

        for name, raw in BUILTIN.items():
            print(f"{name:24s}{raw['description']}")
        for name in scenes.SCENES:
            print(f"{name:24s}benchmark scene (spinax.scenes.{name})")
        return 0
    if example:
        print(EXAMPLE_TOML, end="")
        return 0
    if scene_or_file is None:
        print("spinax simulate: give a scene file or a built-in name (--list)", file=sys.stderr)
        return 2
    import jax

    jax.config.update("jax_enable_x64", True)  # before any scene builds its arrays
    try:
        run = simulate(_load(scene_or_file))
        written = write_run(run, out)
    except (SceneError, OSError) as error:
        print(f"spinax simulate: {scene_or_file}: {error}", file=sys.stderr)
        return 1
    print(_summary(run))
    for path in written:
        print(f"  wrote {path}")
    return 0

"""Throughput of ``spinax.Stepper`` in the caller's ``lax.scan`` against ``spinax.integrate``.

Scene: ``spinax.scenes.free_asymmetric(N)`` (I = (1, 2, 3)) under a constant body torque,
``steps`` fixed steps of ``dt``, float64; both runs inside ``jax.jit`` and timed alike
(median of 3, compilation excluded). The target of issue 13: the Stepper loop within 1.2× of
``integrate``'s time for the same solver.
"""

import jax
import jax.numpy as jnp

from .. import scenes
from .._integrate import integrate
from .._stepper import Stepper
from ..models import BodyTorque, PrincipalMoments, RigidBody
from ..solvers import RK4, NoSquish, Renormalise
from ._timing import timed

SOLVERS = {"NoSquish": NoSquish(), "Renormalise(RK4)": Renormalise(RK4())}


def _runs(solver, n: int, steps: int, dt: float):
    scene = scenes.free_asymmetric(n)
    body = RigidBody(
        PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), BodyTorque(jnp.array([0.1, -0.2, 0.3]))
    )
    stepper = Stepper(solver, body, dt)

    @jax.jit
    def own_loop(state0):
        s = stepper.init(state0)
        s, _ = jax.lax.scan(lambda s, _: (stepper.step(s), None), s, None, length=steps)
        return stepper.state(s)

    @jax.jit
    def integrated(state0):
        return integrate(body, state0, 0.0, steps * dt, dt, solver=solver).ys

    return scene.state0, own_loop, integrated


def measure(n: int = 10_000, steps: int = 200, dt: float = 1e-3, solvers=SOLVERS):
    """Rows ``(name, particle-steps/s)``: for each solver, the Stepper loop and ``integrate``."""
    rows = []
    for name, solver in solvers.items():
        state0, own_loop, integrated = _runs(solver, n, steps, dt)
        for label, run in ((f"Stepper loop, {name}", own_loop), (f"integrate, {name}", integrated)):
            timing, _ = timed(lambda run=run, state0=state0: run(state0))
            rows.append((label, n * steps / timing.run))
    return rows

"""What modelling no more than the scene needs buys: the exact path against stepping.

Two measurements, side by side in one run (issue 3):

1. N torque-free bodies over t ∈ [0, 10]: ``spinax.integrate`` with no solver (the closed form
   of ``spinax.exact.free_motion``) against ``Renormalise(Tsit5)`` with a PID controller at
   rtol = atol = 1e-10, and the orientation difference between the two.
2. One batched state against ``vmap`` over ``diffeqsolve`` (Tsit5, renormalised), at a fixed step
   and adaptively, for the same N bodies.
"""

from functools import partial
from pathlib import Path

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import spinax

from .._integrate import PerBodyRMSNorm
from ._report import markdown_table, write_text
from ._timing import timed


def _bodies(n: int):
    rng = np.random.default_rng(0)
    q0 = rng.normal(size=(n, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    state = spinax.State(jnp.asarray(q0), jnp.asarray(rng.uniform(-2 * np.pi, 2 * np.pi, (n, 3))))
    moments = np.sort(rng.uniform(1.0, 2.0, size=(n, 3)), axis=1)
    return spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray(moments))), state


def _exact_vs_tsit5(n: int):
    body, state = _bodies(n)
    pid = dfx.PIDController(rtol=1e-10, atol=1e-10)
    solver = spinax.Renormalise(dfx.Tsit5())
    t_exact, exact = timed(lambda: spinax.integrate(body, state, 0.0, 10.0).ys)
    t_step, stepped = timed(
        lambda: (
            spinax.integrate(
                body, state, 0.0, 10.0, solver=solver, stepsize_controller=pid, max_steps=100_000
            ).ys
        )
    )
    gap = float(jnp.max(spinax.analysis.orientation_error(exact, stepped)))
    return [n, t_exact.run, t_step.run, t_step.run / t_exact.run, gap]


def _batched_vs_vmap(n: int):
    # A constant (zero) torque keeps the exact path out: both sides step an ODE.
    _, state = _bodies(n)
    term = spinax.RigidBodyTerm(
        spinax.RigidBody(
            spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), spinax.BodyTorque(jnp.zeros(3))
        )
    )
    solver = spinax.Renormalise(dfx.Tsit5())
    rows = []
    for name, controller, dt0 in [
        ("fixed dt = 1e-3, 1,000 steps", dfx.ConstantStepSize(), 1e-3),
        ("adaptive rtol = atol = 1e-8", dfx.PIDController(rtol=1e-8, atol=1e-8), None),
    ]:

        def solve(s, c=controller, dt0=dt0):
            return dfx.diffeqsolve(
                term, solver, 0.0, 1.0, dt0, s, stepsize_controller=c, max_steps=100_000
            ).ys

        batched_controller = controller
        if isinstance(controller, dfx.PIDController):
            batched_controller = eqx.tree_at(lambda c: c.norm, controller, PerBodyRMSNorm(1))
        t_batched, _ = timed(partial(jax.jit(partial(solve, c=batched_controller)), state))
        t_vmap, _ = timed(partial(jax.jit(jax.vmap(solve)), state))
        rows.append([n, name, t_batched.run, t_vmap.run, t_vmap.run / t_batched.run])
    return rows


def run(out: Path, quick: bool) -> list[Path]:
    """Write ``exact_path.md`` into ``out``; N = 10,000 bodies (100 with ``quick``)."""
    n = 100 if quick else 10_000
    exact = markdown_table(
        ["N", "exact (s)", "Tsit5 rtol 1e-10 (s)", "Tsit5 / exact", "max angle gap (rad)"],
        [_exact_vs_tsit5(n)],
    )
    batch = markdown_table(
        ["N", "controller", "one batched state (s)", "vmap over diffeqsolve (s)", "vmap / batched"],
        _batched_vs_vmap(n // 10),
    )
    text = (
        "# Exact path and batching\n\nTorque-free bodies, t in [0, 10], compile excluded "
        "(median of 3):\n\n" + exact + "\nRenormalise(Tsit5), t in [0, 1]:\n\n" + batch
    )
    print(text)
    return [write_text(out, "exact_path.md", text)]

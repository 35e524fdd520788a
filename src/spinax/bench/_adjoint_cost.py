"""What each way of differentiating ``integrate`` costs: compilation, run time and memory.

One scene, N torque-driven bodies stepped by ``NoSquish`` (fixed steps) or
``Renormalise(Tsit5)`` (adaptive), and one parameter vector shared by the bodies (the three
moments), so reverse mode (``jax.grad``: ``RecursiveCheckpointAdjoint``, ``DirectAdjoint``)
and forward mode (``jax.jacfwd``: ``ForwardMode``) compute the same three numbers. The
closed form (no solver, torque-free) is timed beside them.
"""

import time

import diffrax as dfx
import jax
import jax.numpy as jnp

from .. import quaternion
from .._integrate import integrate
from ..models import BodyTorque, NoTorque, PrincipalMoments, RigidBody, State
from ..solvers import NoSquish, Renormalise

_ADJOINTS = {
    "RecursiveCheckpointAdjoint (default)": (dfx.RecursiveCheckpointAdjoint(), "grad"),
    "DirectAdjoint": (dfx.DirectAdjoint(), "grad"),
    "ForwardMode": (dfx.ForwardMode(), "jacfwd"),
}


def _loss(bodies: int, steps: int, solver, adjoint, torque: bool):
    key_q, key_w = jax.random.split(jax.random.key(0))
    q0 = quaternion.random(key_q, (bodies,))
    omega0 = jax.random.uniform(key_w, (bodies, 3), minval=-2.0, maxval=2.0)
    law = BodyTorque(jnp.array([0.1, -0.2, 0.05])) if torque else NoTorque()

    def loss(moments):
        body = RigidBody(PrincipalMoments(jnp.broadcast_to(moments, (bodies, 3))), law)
        options = {} if solver is None else {"solver": solver, "adjoint": adjoint}
        dt0 = None if solver is None or not isinstance(solver, NoSquish) else 1.0 / steps
        if solver is not None and dt0 is None:
            options["stepsize_controller"] = dfx.PIDController(rtol=1e-8, atol=1e-8)
        sol = integrate(body, State(q0, omega0), 0.0, 1.0, dt0, **options)
        return jnp.sum(sol.ys.q[-1] * jnp.array([0.1, 0.2, 0.3, 0.4]))

    return loss


def _measured(fn, moments) -> tuple[float, float, float]:
    """``(compile s, best of 3 runs in ms, XLA temporaries in MB)`` of ``jax.jit(fn)``."""
    start = time.perf_counter()
    compiled = jax.jit(fn).lower(moments).compile()
    compile_s = time.perf_counter() - start
    jax.block_until_ready(compiled(moments))
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        jax.block_until_ready(compiled(moments))
        best = min(best, time.perf_counter() - start)
    memory = compiled.memory_analysis()
    temp = memory.temp_size_in_bytes / 1e6 if memory is not None else float("nan")
    return compile_s, 1e3 * best, temp


def cost_rows(bodies: int = 100, steps: int = 1000) -> list[tuple]:
    """``(run, adjoint, transformation, compile s, run ms, XLA temporary MB)`` per row: the
    value once per run (under the default adjoint), then each adjoint's derivative."""
    moments = jnp.array([1.0, 1.7, 2.4])
    rows = []
    runs = [("closed form (no solver)", None, False)]
    runs += [(f"NoSquish, {steps} fixed steps", NoSquish(), True)]
    runs += [("Renormalise(Tsit5), PID 1e-8", Renormalise(dfx.Tsit5()), True)]
    for run, solver, torque in runs:
        adjoints = {"—": (None, "grad")} if solver is None else _ADJOINTS
        value_adjoint = next(iter(adjoints))
        value = _loss(bodies, steps, solver, adjoints[value_adjoint][0], torque)
        rows.append((run, value_adjoint, "value", *_measured(value, moments)))
        for name, (adjoint, transform) in adjoints.items():
            loss = _loss(bodies, steps, solver, adjoint, torque)
            derivative = jax.grad(loss) if transform == "grad" else jax.jacfwd(loss)
            rows.append((run, name, transform, *_measured(derivative, moments)))
    return rows

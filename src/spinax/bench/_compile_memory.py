"""Compile time of ``spinax.integrate`` (Tsit5 + PID), no recompilation on new values, and
backpropagation memory with a fixed checkpoint count."""

import time

import diffrax as dfx
import jax
import jax.numpy as jnp

from .. import scenes
from .._integrate import integrate
from ..models import PrincipalMoments, RigidBody, State
from ..solvers import RK4, Renormalise
from ._report import markdown_table
from ._timing import xla_bytes

_COMPILE_EVENT = "/jax/core/compile/backend_compile_duration"


class _CompileCounter:
    """Counts XLA backend compilations (``jax.monitoring`` duration events) while active."""

    def __init__(self):
        self.count = 0
        self.active = False
        jax.monitoring.register_event_duration_secs_listener(self._listen)

    def _listen(self, event, duration, **kwargs):
        if self.active and event == _COMPILE_EVENT:
            self.count += 1


_COUNTER = None


def _counter() -> _CompileCounter:
    global _COUNTER
    if _COUNTER is None:
        _COUNTER = _CompileCounter()
    return _COUNTER


def compile_report(bodies: int = 10_000) -> str:
    """First call (compile + run) and a second call with new ω0, moments and t1 of
    ``spinax.integrate`` with ``Renormalise(Tsit5())`` and ``PIDController(1e-6)``."""
    counter = _counter()
    scene = scenes.free_asymmetric(bodies)
    controller = dfx.PIDController(rtol=1e-6, atol=1e-6)
    solver = Renormalise(dfx.Tsit5())

    def call(moments, state, t1):
        body = RigidBody(PrincipalMoments(moments))
        sol = integrate(body, state, 0.0, t1, 1e-3, solver=solver, stepsize_controller=controller)
        return jax.block_until_ready(sol.ys)

    moments = jnp.broadcast_to(jnp.asarray([1.0, 2.0, 3.0]), (bodies, 3))
    results = []
    for label, m, state, t1 in (
        ("first call", moments, scene.state0, 1.0),
        (
            "new ω0, moments, t1",
            moments * 1.1,
            State(scene.state0.q, scene.state0.omega * 0.9),
            1.5,
        ),
    ):
        counter.count, counter.active = 0, True
        start = time.perf_counter()
        call(m, state, jnp.asarray(t1))
        elapsed = time.perf_counter() - start
        counter.active = False
        results.append((label, elapsed, counter.count))
    table = markdown_table(("call", "wall time (s)", "XLA compilations"), results)
    return (
        f"\n## Compile time: spinax.integrate, {bodies} bodies, Tsit5 + PID\n\n{table}\n"
        "Compilations are counted from jax.monitoring's backend-compile events; 0 on the second "
        "call means its time is all integration.\n"
    )


def backprop_report(steps=(10_000, 100_000), checkpoints: int = 100, bodies: int = 16) -> str:
    """Peak memory of ``jax.grad`` through ``steps`` RK4 steps with
    ``RecursiveCheckpointAdjoint(checkpoints)``, from XLA's buffer assignment."""
    scene = scenes.free_asymmetric(bodies)
    adjoint = dfx.RecursiveCheckpointAdjoint(checkpoints=checkpoints)
    rows = []
    dt = 1e-3
    for n in steps:

        def loss(moments, n=n):
            body = RigidBody(PrincipalMoments(moments))
            sol = integrate(
                body,
                scene.state0,
                0.0,
                n * dt,
                dt,
                solver=Renormalise(RK4()),
                adjoint=adjoint,
                max_steps=n,
            )
            return jnp.sum(sol.ys.omega**2)

        moments = jnp.asarray([1.0, 2.0, 3.0])
        grad = jax.grad(loss)
        size = xla_bytes(grad, moments)
        start = time.perf_counter()
        jax.block_until_ready(jax.jit(grad)(moments))
        rows.append(
            (n, checkpoints, size / 1e6 if size else float("nan"), time.perf_counter() - start)
        )
    ratio = rows[-1][2] / rows[0][2]
    table = markdown_table(("steps", "checkpoints", "peak memory (MB)", "run (s)"), rows)
    return (
        f"\n## Backpropagation memory, {bodies} bodies, RK4, fixed checkpoints\n\n{table}\n"
        f"Memory ratio {steps[-1]} / {steps[0]} steps: {ratio:.2f} (XLA compiled "
        "memory_analysis(): arguments + outputs + temporaries).\n"
    )

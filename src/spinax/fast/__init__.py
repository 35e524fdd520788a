"""The fast path: fixed-step batched RK4 and NO_SQUISH without diffrax's per-step machinery.

``integrate_fixed(body, state0, t0, t1, dt, method="rk4" | "no_squish")`` gives the same
numbers as ``spinax.integrate`` with ``Renormalise(RK4())`` / ``NoSquish()`` and a constant
step (to round-off), several times faster on large batches (docs/benchmarks.md).
``spinax.integrate`` sends such runs here itself.

``CPU_COMPILER_OPTIONS[method]`` are the XLA:CPU options the fast path compiles with. They
apply only when it is the outermost ``jit``; inside your own ``jax.jit`` pass them yourself,
``jax.jit(f, compiler_options=CPU_COMPILER_OPTIONS["rk4"])``, for the same speed.
"""

from ._integrate import CPU_COMPILER_OPTIONS as CPU_COMPILER_OPTIONS
from ._integrate import METHODS as METHODS
from ._integrate import integrate_fixed as integrate_fixed

__all__ = [
    "CPU_COMPILER_OPTIONS",
    "METHODS",
    "integrate_fixed",
]

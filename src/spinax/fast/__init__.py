"""The fast path: fixed-step batched RK4 and NO_SQUISH without diffrax's per-step machinery.

``integrate_fixed(body, state0, t0, t1, dt, method="rk4" | "no_squish")`` gives the same
numbers as ``spinax.integrate`` with ``Renormalise(RK4())`` / ``NoSquish()`` and a constant
step (to round-off), several times faster on large batches (docs/benchmarks.md).
"""

from ._integrate import METHODS as METHODS
from ._integrate import integrate_fixed as integrate_fixed

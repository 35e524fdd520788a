"""The ``Stepper``'s clock: fixed steps are counted, not accumulated (issue 25).

After ``n`` steps the time is ``t0 + n·dt`` from an integer count, so 10⁶ float32 steps of
10⁻³ from 0 end at ``float32(10⁶) · float32(10⁻³)``, the rounding of one product; a running
sum of the steps (what a clock that adds ``dt`` each step holds) is hundreds of ulp away.
The count is jumped to near 10⁶ (``eqx.tree_at`` on ``n``) and the last steps taken for real,
so the test costs one short loop per dtype.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from jax import lax

import spinax
from spinax import quaternion, solvers

MOMENTS = jnp.array([1.0, 2.0, 3.0])
BODY = spinax.RigidBody(spinax.PrincipalMoments(MOMENTS))
STATE0 = spinax.State(
    quaternion.from_rotvec(jnp.array([0.3, -0.2, 0.5])), jnp.array([0.2, 1.0, 0.3])
)
DT = 1e-3


def _stepper(dtype) -> spinax.Stepper:
    body = spinax.RigidBody(spinax.PrincipalMoments(MOMENTS.astype(dtype)))
    return spinax.Stepper(solvers.NoSquish(), body, DT)


def _state(dtype) -> spinax.State:
    return spinax.State(STATE0.q.astype(dtype), STATE0.omega.astype(dtype))


@eqx.filter_jit
def _counted(stepper, state0, n_start, steps):
    """``steps`` real steps after the count is set to ``n_start``: ``(n, t, fraction)``."""
    s = stepper.init(state0)
    s = eqx.tree_at(lambda s: s.n, s, n_start)
    s = lax.fori_loop(0, steps, lambda i, s: stepper.step(s), s)
    return s.n, s.t, s.fraction


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_million_steps_end_at_one_product(dtype):
    n, t, fraction = _counted(_stepper(dtype), _state(dtype), jnp.int32(999_990), 10)
    expected = dtype(1_000_000) * dtype(DT)  # one rounding, in the state's dtype
    assert int(n) == 1_000_000 and float(fraction) == 0.0
    assert t.dtype == dtype and t == expected, (float(t), float(expected))
    assert abs(float(t) - 1000.0) <= np.spacing(dtype(1000.0))
    # what counting avoids: the running float32 sum of the same steps (sequential cumsum)
    running = np.cumsum(np.full(1_000_000, DT, np.float32), dtype=np.float32)[-1]
    assert abs(float(running) - 1000.0) > 100 * np.spacing(np.float32(1000.0))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_steps_from_zero_are_counted(dtype):
    n, t, _ = _counted(_stepper(dtype), _state(dtype), jnp.int32(0), 10)
    assert n.dtype == jnp.int32 and int(n) == 10
    assert t == dtype(10) * dtype(DT)


def test_drifts_count_whole_steps_and_keep_the_rest():
    """Halves: the rest is exact. Yoshida's three weights (NoSquish4) sum to one step to
    round-off: the count takes the step and the rest is at round-off of the weights."""
    stepper = spinax.Stepper(solvers.NoSquish(), BODY, DT)
    s = stepper.drift(stepper.init(STATE0), 0.5)
    assert int(s.n) == 0 and float(s.fraction) == 0.5 and float(s.t) == 0.5 * DT
    s = stepper.drift(s, 0.5)
    assert int(s.n) == 1 and float(s.fraction) == 0.0 and float(s.t) == DT
    yoshida = spinax.Stepper(solvers.NoSquish4(), BODY, DT)
    s = yoshida.init(STATE0)
    for w in yoshida.weights:
        s = yoshida.drift(s, w)
    assert int(s.n) == 1 and abs(float(s.fraction)) < 1e-15
    assert abs(float(s.t) - DT) <= np.spacing(DT)

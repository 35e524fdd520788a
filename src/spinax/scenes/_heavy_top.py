"""A heavy symmetric (Lagrange) top about a fixed pivot under gravity."""

import diffrax as dfx
import jax
import jax.numpy as jnp

from .. import quaternion
from ..dynamics import RigidBodyTerm
from ..models import Gravity, RigidBody, State, SymmetricTop
from ..solvers import Renormalise
from ._scene import Scene


def heavy_top() -> Scene:
    """A Lagrange top about its pivot: ``I = diag(1, 1, 0.5)`` (about the pivot), mass 1, centre
    of mass 0.5 up the symmetry axis, ``g = (0, 0, −9.81)``; tilted 0.5 rad about x, spinning
    ``ω^B = (0.3, 0, 10)`` rad/s; t ∈ [0, 5] (precession and nutation).

    The torque ``r × Rᵀ m g`` depends on the orientation, so an ODE is needed. Reference:
    Dopri8 at rtol = atol = 1e-13 with q renormalised each step (``reference(t)``, scalar t or
    times ``(T,)``, jitted once per number of times).
    """
    body = RigidBody(
        SymmetricTop(jnp.asarray(1.0), jnp.asarray(0.5)),
        Gravity(jnp.asarray(1.0), jnp.asarray([0.0, 0.0, 0.5])),
    )
    state0 = State(
        quaternion.from_rotvec(jnp.asarray([0.5, 0.0, 0.0])), jnp.asarray([0.3, 0.0, 10.0])
    )
    return Scene(
        body=body,
        state0=state0,
        span=(0.0, 5.0),
        reference=lambda t: _dopri8(body, state0, jnp.asarray(t, dtype=float)),
        needs="gravity about a pivot (orientation-dependent torque): ODE needed",
        reference_error=1e-11,
    )


@jax.jit
def _dopri8(body: RigidBody, state0: State, t) -> State:
    ts = jnp.atleast_1d(t)
    solution = dfx.diffeqsolve(
        RigidBodyTerm(body),
        Renormalise(dfx.Dopri8()),
        0.0,
        ts[-1],
        1e-3,
        state0,
        saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=dfx.PIDController(rtol=1e-13, atol=1e-13),
        max_steps=1_000_000,
    )
    ys = solution.ys
    return ys if t.ndim else jax.tree.map(lambda x: x[0], ys)

"""An independent reference for the gradient battery: rigid-body motion written out plainly.

Euler's equations with a full tensor, ``I ω̇ = T − ω × (I ω)``, and the kinematics
``q̇ = ½ q ⊗ [0, ω]`` as one 7-vector ODE, solved by diffrax's ``Dopri8`` at a fixed step
(so that the solution is a smooth function of the parameters and central differences of it
are clean). The torque is the sum of the laws the battery differentiates: constant in the body
frame, proportional damping ``−γ I ω`` and gravity about a pivot ``r × (Rᵀ m g)``. Nothing here
calls spinax's algebra, models, solvers or ``integrate``: it is what their gradients are
checked against.
"""

from typing import NamedTuple

import diffrax as dfx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

GRAVITY = (0.0, 0.0, -9.81)


class Physical(NamedTuple):
    """One body's parameters in plain arrays (leading batch axes allowed)."""

    tensor: Float[Array, "*batch 3 3"]
    torque: Float[Array, "*batch 3"]  # constant body-frame torque
    gamma: Float[Array, "*batch"]  # proportional damping rate
    mass: Float[Array, "*batch"]  # gravity about a pivot: mass ...
    offset: Float[Array, "*batch 3"]  # ... and centre of mass from the pivot, body frame
    q0: Float[Array, "*batch 4"]
    omega0: Float[Array, "*batch 3"]


def hamilton(a: Array, b: Array) -> Array:
    """The Hamilton product of scalar-first quaternions, written out."""
    a0, a1, a2, a3 = jnp.moveaxis(a, -1, 0)
    b0, b1, b2, b3 = jnp.moveaxis(b, -1, 0)
    return jnp.stack(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ],
        axis=-1,
    )


def rotation_matrix(q: Array) -> Array:
    """``R^GB`` of a (not necessarily unit) quaternion: ``R(q/|q|)``."""
    q = q / jnp.sqrt(jnp.sum(q * q, axis=-1, keepdims=True))
    w, x, y, z = jnp.moveaxis(q, -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)


def features(q: Array, omega: Array) -> Float[Array, "*batch 12"]:
    """What the battery differentiates: ``R^GB`` (9 entries, blind to q's sign) and ``ω^B``."""
    R = rotation_matrix(q)
    return jnp.concatenate([R.reshape(*R.shape[:-2], 9), omega], axis=-1)


def _rhs(t, y, p: Physical):
    q, omega = y[:4], y[4:]
    momentum = p.tensor @ omega
    weight_body = rotation_matrix(q).T @ (p.mass * jnp.asarray(GRAVITY, y.dtype))
    torque = p.torque - p.gamma * momentum + jnp.cross(p.offset, weight_body)
    omega_dot = jnp.linalg.solve(p.tensor, torque - jnp.cross(omega, momentum))
    q_dot = 0.5 * hamilton(q, jnp.concatenate([jnp.zeros(1, y.dtype), omega]))
    return jnp.concatenate([q_dot, omega_dot])


def _solve_one(p: Physical, t1: Array, steps: int) -> Array:
    y0 = jnp.concatenate([p.q0, p.omega0])
    sol = dfx.diffeqsolve(
        dfx.ODETerm(_rhs), dfx.Dopri8(), 0.0, t1, t1 / steps, y0, args=p, max_steps=steps + 1
    )
    y1 = sol.ys[-1]
    return y1, _rhs(t1, y1, p)


def reference_features(p: Physical, t1: Array, steps: int = 200):
    """``(features(t1), d features / d t1)`` of every body of the (flat) batch ``p``.

    The time derivative is the vector field pushed through ``features`` (exact, no
    differences). Dopri8 at ``steps`` fixed steps: error near 1e-15 for the battery's scenes.
    """
    y1, y_dot = jax.vmap(_solve_one, in_axes=(0, None, None))(p, t1, steps)

    def feats(y):
        return features(y[..., :4], y[..., 4:])

    return jax.jvp(feats, (y1,), (y_dot,))

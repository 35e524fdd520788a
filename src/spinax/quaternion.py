"""Unit quaternions: scalar first, Hamilton product, body → global.

Conventions (DESIGN.md): ``q = (q0, q1, q2, q3) = (cos θ/2, n sin θ/2)``, Hamilton product
(``ij = k``), and ``q = q^GB`` takes body components to global ones, ``[0, v^G] = q [0, v^B] q*``.
Every function works on the last axis and broadcasts over leading axes.
"""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._math import cross, safe_norm, sinc_half
from ._shapes import check_last_axis


def multiply(
    a: Float[ArrayLike, "*batch 4"], b: Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch 4"]:
    """Hamilton product ``a ⊗ b = (a0 b0 − a·b, a0 b + b0 a + a × b)``."""
    a = check_last_axis(a, 4, "a")
    b = check_last_axis(b, 4, "b")
    a, b = jnp.broadcast_arrays(a, b)
    a0, av = a[..., :1], a[..., 1:]
    b0, bv = b[..., :1], b[..., 1:]
    scalar = a0 * b0 - jnp.sum(av * bv, axis=-1, keepdims=True)
    vector = a0 * bv + b0 * av + cross(av, bv)
    return jnp.concatenate([scalar, vector], axis=-1)


def conjugate(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """``q* = (q0, −q1, −q2, −q3)``: the inverse rotation of a unit quaternion."""
    q = check_last_axis(q, 4, "q")
    return q * jnp.array([1, -1, -1, -1], dtype=q.dtype)


def identity(shape: tuple[int, ...] = (), dtype=None) -> Float[Array, "*shape 4"]:
    """The identity rotation ``(1, 0, 0, 0)``, broadcast to ``shape + (4,)``."""
    one = jnp.array([1, 0, 0, 0], dtype=dtype if dtype is not None else jnp.result_type(float))
    return jnp.broadcast_to(one, (*shape, 4))


def rotate(q: Float[ArrayLike, "*batch 4"], v: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
    """Rotate body components into the global frame: ``v^G = q v^B q*`` for unit ``q``.

    Uses ``v + 2 q0 (u × v) + 2 u × (u × v)`` with ``u = vec(q)``: 15 multiplications fewer
    than two Hamilton products.
    """
    q = check_last_axis(q, 4, "q")
    v = check_last_axis(v, 3, "v")
    q0, u = q[..., :1], q[..., 1:]
    t = 2 * cross(u, v)
    return v + q0 * t + cross(u, t)


def from_rotvec(r: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 4"]:
    """Exponential map: rotation vector ``r = θ n`` to ``(cos θ/2, n sin θ/2)``.

    Finite values and gradients at ``r = 0`` (Taylor branch of ``sin(θ/2)/θ``).
    """
    r = check_last_axis(r, 3, "r")
    theta_sq = jnp.sum(r * r, axis=-1, keepdims=True)
    theta = safe_norm(r)[..., None]
    return jnp.concatenate([jnp.cos(theta / 2), sinc_half(theta_sq) * r], axis=-1)


def to_matrix(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3 3"]:
    """Rotation matrix ``R = R^GB`` of a unit quaternion; columns are the body axes in G."""
    q = check_last_axis(q, 4, "q")
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)


def kinematics(
    q: Float[ArrayLike, "*batch 4"], omega: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 4"]:
    """Quaternion rate ``q̇ = ½ q ⊗ [0, ω^B]`` for the body-frame angular velocity ``ω^B``."""
    omega = check_last_axis(omega, 3, "omega")
    pure = jnp.concatenate([jnp.zeros_like(omega[..., :1]), omega], axis=-1)
    return 0.5 * multiply(q, pure)

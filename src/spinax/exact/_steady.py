"""Steady rotations (constant ω) and the exact derivatives of the flow about them.

A torque-free body whose angular momentum is an eigenvector of its inertia (ω along a
principal axis, in the plane of two equal moments, any ω for a sphere, ω = 0) turns at
constant ω: ``q(t) = q0 ⊗ exp(ω t/2)``, ``ω(t) = ω``. The closed form's other branches cannot
be differentiated there (their amplitudes are ``√Δ`` with Δ = 0), and the steady formula alone
would miss how a perturbed body leaves the steady rotation. Its derivatives are those of the
true flow: the variational equations along a constant ω have constant coefficients, so with
``q = q_ref ⊗ exp(δθ/2)`` (δθ in the body frame) and ``z = (δθ, δω, δI)``::

    δθ̇ = −ω × δθ + δω
    δω̇ = I⁻¹ [(I δω) × ω + (I ω) × δω + (δI ω) × ω]        (δ of I ω̇ = (I ω) × ω)
    δİ = 0,       z(t) = exp(A t) z(0)

(Hairer, Lubich & Wanner, Geometric Numerical Integration, §VII.5, for the equations; the
exponential of the constant 9×9 matrix A by scaling and squaring, Higham, SIAM J. Matrix Anal.
Appl. 26, 1179 (2005), as ``jax.scipy.linalg.expm``). ``q(t)`` is linear in q0, so a change of
q0 moves it by ``δq0 ⊗ exp(ω t/2)``; a change of t by ``½ q ⊗ [0, ω]``.
"""

import jax
import jax.numpy as jnp
from jax.scipy.linalg import expm
from jaxtyping import Array, Float

from .. import quaternion
from .._math import hat

# exp(A t) for |A t| up to about 2^60: far beyond any t whose phase ω t is still resolved.
_MAX_SQUARINGS = 60


def _variational_matrix(
    moments: Float[Array, "*batch 3"], omega: Float[Array, "*batch 3"]
) -> Float[Array, "*batch 9 9"]:
    """The matrix A of the variational equations along the steady rotation (module docstring)."""
    inverse = (1 / moments)[..., :, None]
    spin = hat(omega)
    d_omega = inverse * (hat(moments * omega) - spin * moments[..., None, :])
    d_moments = -inverse * spin * omega[..., None, :]
    zero = jnp.zeros_like(spin)
    rows = [
        [-spin, jnp.broadcast_to(jnp.eye(3, dtype=omega.dtype), spin.shape), zero],
        [zero, d_omega, d_moments],
        [zero, zero, zero],
    ]
    return jnp.concatenate([jnp.concatenate(row, axis=-1) for row in rows], axis=-2)


def _variational_flow(At: Float[Array, "*batch 9 9"], omega: Float[Array, "*batch 3"]):
    """``exp(A t)``; ``I + A t`` exactly where ω = 0 (A² = 0 there). The closed form passes
    ω = 0 for every body that is not steady, so a batch without steady bodies skips the
    scaling and squaring (a ``lax.cond``; each body's result is the same in either branch)."""
    at_rest = jnp.all(omega == 0, axis=-1)[..., None, None]
    nilpotent = jnp.broadcast_to(jnp.eye(9, dtype=At.dtype), At.shape) + At
    return jax.lax.cond(
        jnp.all(at_rest),
        lambda: nilpotent,
        lambda: jnp.where(at_rest, nilpotent, expm(At, max_squarings=_MAX_SQUARINGS)),
    )


def _pure(v: Float[Array, "*batch 3"]) -> Float[Array, "*batch 4"]:
    return jnp.concatenate([jnp.zeros_like(v[..., :1]), v], axis=-1)


@jax.custom_jvp
def steady_motion(
    moments: Float[Array, "*batch 3"],
    q0: Float[Array, "*batch 4"],
    omega0: Float[Array, "*batch 3"],
    t: Float[Array, "*batch"],
) -> tuple[Float[Array, "*batch 4"], Float[Array, "*batch 3"]]:
    """``(q0 ⊗ exp(ω0 t/2), ω0)`` for a steady rotation, differentiable as the true flow.

    Args:
        moments: principal moments, ``(*batch, 3)``; ``(I ω0) × ω0 = 0`` is the caller's promise.
        q0: initial orientation ``q^GP``, ``(*batch, 4)``.
        omega0: the constant angular velocity ``ω^P``, ``(*batch, 3)``.
        t: times, ``(*batch,)``.

    Returns:
        ``(q(t), ω(t))``, shapes ``(*batch, 4)`` and ``(*batch, 3)``.
    """
    del moments
    return quaternion.multiply(q0, quaternion.from_rotvec(omega0 * t[..., None])), _held(omega0, t)


@steady_motion.defjvp
def _steady_motion_jvp(primals, tangents):
    moments, q0, omega0, t = primals
    d_moments, d_q0, d_omega0, d_t = tangents
    turn = quaternion.from_rotvec(omega0 * t[..., None])
    q = quaternion.multiply(q0, turn)
    flow = _variational_flow(_variational_matrix(moments, omega0) * t[..., None, None], omega0)
    z0 = jnp.concatenate([jnp.zeros_like(d_omega0), d_omega0, d_moments], axis=-1)
    z = jnp.sum(flow * z0[..., None, :], axis=-1)
    d_q = (
        quaternion.multiply(d_q0, turn)
        + quaternion.multiply(q, _pure(z[..., :3] / 2))
        + d_t[..., None] * quaternion.multiply(q, _pure(omega0 / 2))
    )
    return (q, _held(omega0, t)), (d_q, z[..., 3:6])


def _held(omega0: Float[Array, "*batch 3"], t: Float[Array, "*batch"]) -> Float[Array, "*batch 3"]:
    """``ω0`` at the times t: constant in value, but computed from t so that it is batched
    wherever its tangent is. Under ``vmap`` over times inside ``jit``, a custom JVP whose primal
    output does not depend on the mapped t while its tangent does is linearised with mismatched
    batch axes (JAX raises a ``broadcast_in_dim`` or ``sub`` rank error); ``zeros_like(t)``
    would not do, being no function of t's values."""
    return omega0 + 0 * t[..., None]

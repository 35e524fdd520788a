"""Structure-of-arrays rigid-body algebra: one ``(M,)`` array per component.

The fast path keeps a batch of M bodies as seven flat arrays (q0, q1, q2, q3, ω1, ω2, ω3)
instead of ``(M, 4)`` and ``(M, 3)``: XLA on CPU then emits loops with unit stride over the
bodies that vectorise, where the interleaved layout needs gathers (measured in
docs/benchmarks.md; performance.md). Each function here is the component form of its
``spinax.quaternion`` / ``spinax.models`` counterpart, with the same operations in the same
order so that both paths round alike. Parameters are either scalars (shared by the batch)
or ``(M,)`` arrays.
"""

import math
from typing import NamedTuple

import jax.numpy as jnp
from jax import lax
from jaxtyping import Array, ArrayLike, Float

from ..models import AbstractDiagonalInertia, RigidBody, State

Quat = tuple[Array, Array, Array, Array]
Vec = tuple[Array, Array, Array]


def components(
    x: Float[ArrayLike, "*shape n"], batch_shape: tuple[int, ...], n: int, dtype
) -> tuple[Array, ...]:
    """Split a parameter over its last axis into ``n`` flat ``(M,)`` arrays, broadcast as the
    general path broadcasts it against the state (``M = prod(batch_shape)``).

    Parameters shared by the batch are broadcast too, so every component has one shape.
    """
    x = jnp.asarray(x).astype(dtype)
    if x.ndim <= 1:
        x = jnp.broadcast_to(x, (n,))
    x = jnp.broadcast_to(x, (*batch_shape, n)).reshape(-1, n)
    return tuple(x[:, i] for i in range(n))


def split_state(state: State) -> tuple[Quat, Vec]:
    """``State`` with batch shape ``B`` to flat ``(M,)`` components, ``M = prod(B)``."""
    q = state.q.reshape(-1, 4)
    omega = state.omega.reshape(-1, 3)
    return tuple(q[:, i] for i in range(4)), tuple(omega[:, i] for i in range(3))


def join_state(q: Quat, omega: Vec, batch_shape: tuple[int, ...]) -> State:
    """Inverse of ``split_state`` (with any leading axes the components carry, e.g. time)."""
    lead = q[0].shape[:-1]
    return State(
        jnp.stack(q, axis=-1).reshape(*lead, *batch_shape, 4),
        jnp.stack(omega, axis=-1).reshape(*lead, *batch_shape, 3),
    )


def moments(body: RigidBody, batch_shape: tuple[int, ...], dtype) -> Float[Array, "M 3"]:
    """Principal moments of a body whose frame is principal, one row per body, ``(M, 3)``.

    Built outside the compiled loop on purpose: moments that reach it as a ``(3,)`` array and
    are broadcast inside ran the fused steps 2× slower (XLA:CPU, measured).

    Raises:
        ValueError: for an ``InertiaTensor`` (its body frame need not be principal).
    """
    if not isinstance(body.inertia, AbstractDiagonalInertia):
        raise ValueError(
            "spinax.fast needs an inertia model with a principal body frame (Sphere, "
            f"SymmetricTop, PrincipalMoments); got {type(body.inertia).__name__}: use "
            "spinax.integrate, or rotate the body frame to principal axes first"
        )
    diagonal = jnp.asarray(body.inertia.diagonal()).astype(dtype)
    return jnp.broadcast_to(diagonal, (*batch_shape, 3)).reshape(-1, 3)


def product(a: Vec, b: Vec) -> Vec:
    """The componentwise product ``(a1 b1, a2 b2, a3 b3)``, e.g. ``L = I ω`` in principal axes."""
    return tuple(x * y for x, y in zip(a, b, strict=True))


def cross(a: Vec, b: Vec) -> Vec:
    """``a × b`` (as ``spinax._math.cross``)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def multiply(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a ⊗ b`` (as ``spinax.quaternion.multiply``)."""
    av, bv = a[1:], b[1:]
    scalar = a[0] * b[0] - (av[0] * bv[0] + av[1] * bv[1] + av[2] * bv[2])
    c = cross(av, bv)
    return (scalar, *(a[0] * bv[i] + b[0] * av[i] + c[i] for i in range(3)))


def conjugate(q: Quat) -> Quat:
    """``q* = (q0, −q1, −q2, −q3)``."""
    return (q[0], -q[1], -q[2], -q[3])


def times_pure(q: Quat, omega: Vec) -> Quat:
    """``q ⊗ [0, ω^B] = 2 q̇`` (``spinax.quaternion.kinematics`` before its ``½``)."""
    qv = q[1:]
    scalar = -(qv[0] * omega[0] + qv[1] * omega[1] + qv[2] * omega[2])
    c = cross(qv, omega)
    return (scalar, *(q[0] * omega[i] + c[i] for i in range(3)))


def rotate(q: Quat, v: Vec) -> Vec:
    """``v^G = q v^B q*`` as ``v + q0 t + u × t``, ``t = 2 u × v`` (as ``quaternion.rotate``)."""
    u = q[1:]
    t = tuple(2 * x for x in cross(u, v))
    c = cross(u, t)
    return tuple(v[i] + q[0] * t[i] + c[i] for i in range(3))


class EulerCoefficients(NamedTuple):
    """Loop invariants of Euler's equations for principal moments, computed once per run.

    ``gyro = ((I2 − I3)/I1, (I3 − I1)/I2, (I1 − I2)/I3)`` and ``inverse = (1/I1, 1/I2, 1/I3)``:
    inside the step only multiplications remain. A division per component and stage was half
    the cost of the fused RK4 step (XLA does not duplicate divisions into its fusions).
    """

    gyro: Vec
    inverse: Vec


def euler_coefficients(moments: Vec) -> EulerCoefficients:
    """The coefficients of ``euler_equations`` for moments ``(I1, I2, I3)``."""
    i1, i2, i3 = moments
    return EulerCoefficients((
        (i2 - i3) / i1, (i3 - i1) / i2, (i1 - i2) / i3
    ), (1 / i1, 1 / i2, 1 / i3))  # fmt: skip


def euler_equations(c: EulerCoefficients, omega: Vec, torque: Vec | None) -> Vec:
    """``ω̇^B = I⁻¹ (T^B − ω × I ω)`` in principal axes, Euler's component form
    ``ω̇1 = (I2 − I3)/I1 ω2 ω3 + T1/I1`` and cyclic; ``torque=None`` means zero.

    The same value as ``spinax.euler_equations`` to a few ulps (different rounding order).
    """
    w1, w2, w3 = omega
    gyro = (c.gyro[0] * (w2 * w3), c.gyro[1] * (w3 * w1), c.gyro[2] * (w1 * w2))
    if torque is None:
        return gyro
    return tuple(g + r * t for g, r, t in zip(gyro, c.inverse, torque, strict=True))


def normalise(q: Quat) -> Quat:
    """``q / |q|`` as ``q · rsqrt(q·q)`` (``spinax.Renormalise``'s projection, to 1 ulp).

    No ``jnp.where`` guard for ``q = 0`` (a state never reaches it): a select keeps XLA:CPU's
    classic emitter from vectorising the fused step, and a multiply by one ``rsqrt`` keeps the
    four components in one fusion; together 2–3× on the throughput scene.
    """
    scale = lax.rsqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return tuple(x * scale for x in q)


# π/2 as a 33-bit head (so that n·head is exact for |n| < 2²⁰) and the rest (Cody & Waite,
# "Software Manual for the Elementary Functions", 1980): r = x − n π/2 to ~1e-27 absolute.
_PI_2_HEAD = 1.5707963267341256
_PI_2_TAIL = 6.077100506506192e-11
# Taylor coefficients of (sin r − r)/r³ and (cos r − 1)/r² in z = r², exact to 1e-19 on |r| ≤ π/4.
_SIN = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9))
_COS = tuple((-1) ** k / math.factorial(2 * k) for k in range(1, 10))


def _horner(z: Array, coefficients: tuple[float, ...]) -> Array:
    acc = coefficients[-1]
    for c in coefficients[-2::-1]:
        acc = c + z * acc
    return acc


def sincos(x: Array) -> tuple[Array, Array]:
    """``(sin x, cos x)`` by arithmetic XLA vectorises (1 ulp absolute in float64).

    XLA:CPU calls scalar libm for float64 ``sin``/``cos``; NO_SQUISH needs five pairs per body
    and step, which then dominate its cost. Here: reduction to ``r ∈ [−π/4, π/4]`` with
    ``x = n π/2 + r``, Taylor polynomials in ``r²``, and the quadrant ``n mod 4`` by selects.
    Gradients are those of the polynomials (``cos``, ``−sin`` to round-off). float32 keeps
    ``jnp.sin``/``jnp.cos``, which XLA already vectorises.
    """
    if x.dtype != jnp.float64:
        return jnp.sin(x), jnp.cos(x)
    n = jnp.round(x * (2 / math.pi))
    r = (x - n * _PI_2_HEAD) - n * _PI_2_TAIL
    z = r * r
    s = r + r * z * _horner(z, _SIN)
    c = 1 + z * _horner(z, _COS)
    quadrant = n.astype(jnp.int64) & 3
    sin = jnp.where(quadrant == 0, s, jnp.where(quadrant == 1, c, jnp.where(quadrant == 2, -s, -c)))
    cos = jnp.where(quadrant == 0, c, jnp.where(quadrant == 1, -s, jnp.where(quadrant == 2, -c, s)))
    return sin, cos

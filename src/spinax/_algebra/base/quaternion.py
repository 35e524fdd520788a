"""Quaternion arithmetic, the algebra's base layer: products, norms, the exp and log maps.

The functions behind :mod:`spinax.quaternion` (conventions and error policy there). Imports
only the shared helpers, so every other file of the algebra can build on it.
"""

import functools
import math

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, PRNGKeyArray

from ... import _components
from ..._math import safe_norm, unit_and_norm
from ..._shapes import as_inexact, broadcast_batch, check_last_axis, reject

_ZERO = "is a zero quaternion"


@jax.jit
def multiply(
    a: Float[ArrayLike, "*batch 4"], b: Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch 4"]:
    """Hamilton product ``a ⊗ b = (a0 b0 − a·b, a0 b + b0 a + a × b)``.

    ``to_matrix(a ⊗ b) = to_matrix(a) @ to_matrix(b)``: apply ``b`` first, then ``a``.
    """
    a = check_last_axis(a, 4, "a")
    b = check_last_axis(b, 4, "b")
    a, b = jnp.broadcast_arrays(a, b)
    return _components.stack(_components.multiply(_components.unstack(a), _components.unstack(b)))


@jax.jit
def conjugate(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """``q* = (q0, −q1, −q2, −q3)``: the inverse rotation of a unit quaternion."""
    q = check_last_axis(q, 4, "q")
    return jnp.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


@jax.jit
def norm(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch"]:
    """``|q| = (q0² + q1² + q2² + q3²)^½``, without overflow or underflow; gradient 0 at q = 0."""
    q = check_last_axis(q, 4, "q")
    return unit_and_norm(q)[1]


# Each function that can reject a value is a jitted core returning ``(value, bad)`` and a
# wrapper that calls ``reject`` outside the core, so the check sees concrete values.


@jax.jit
def normalize_core(q: Array) -> tuple[Array, Array]:
    """``(q / |q|, q == 0)``: the core of ``normalize``, for the algebra's other cores."""
    unit, _, zero = unit_and_norm(q)
    return unit, zero


def normalize(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """``q / |q|``: the unit quaternion of the same rotation. A zero ``q`` is an error."""
    return reject(*normalize_core(check_last_axis(q, 4, "q")), f"q {_ZERO}")


def inverse(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """``q⁻¹ = q* / |q|²`` (so ``q ⊗ q⁻¹ = 1`` for any nonzero ``q``). A zero ``q`` is an error."""
    return reject(*_inverse(check_last_axis(q, 4, "q")), f"q {_ZERO}")


@jax.jit
def _inverse(q: Array) -> tuple[Array, Array]:
    unit, n, zero = unit_and_norm(q)
    return conjugate(unit) / jnp.where(zero, 1, n)[..., None], zero


def identity(shape: tuple[int, ...] = (), dtype=None) -> Float[Array, "*shape 4"]:
    """The identity rotation ``(1, 0, 0, 0)``, broadcast to ``shape + (4,)``."""
    one = jnp.array([1, 0, 0, 0], dtype=dtype if dtype is not None else jnp.result_type(float))
    return jnp.broadcast_to(one, (*shape, 4))


def random(
    key: PRNGKeyArray, shape: int | tuple[int, ...] = (), dtype=None
) -> Float[Array, "*shape 4"]:
    """Unit quaternions uniformly distributed on SO(3) (Haar measure), ``shape + (4,)``.

    Shoemake's subgroup algorithm (K. Shoemake, "Uniform random rotations", Graphics Gems III,
    1992): with ``u1, u2, u3 ~ U[0, 1)``, ``(√(1−u1) sin 2πu2, √(1−u1) cos 2πu2,
    √u1 sin 2πu3, √u1 cos 2πu3)`` is uniform on the unit 3-sphere, hence on SO(3).
    """
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    return _random(key, shape, jnp.dtype(dtype if dtype is not None else jnp.result_type(float)))


@functools.partial(jax.jit, static_argnums=(1, 2))
def _random(key: PRNGKeyArray, shape: tuple[int, ...], dtype) -> Array:
    u1, u2, u3 = jax.random.uniform(key, (3, *shape), dtype=dtype)
    a, b = jnp.sqrt(1 - u1), jnp.sqrt(u1)
    return jnp.stack(
        [
            a * jnp.sin(2 * math.pi * u2),
            a * jnp.cos(2 * math.pi * u2),
            b * jnp.sin(2 * math.pi * u3),
            b * jnp.cos(2 * math.pi * u3),
        ],
        axis=-1,
    )


@jax.jit
def rotate(
    q: Float[ArrayLike, "*batch 4"], v: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 3"]:
    """Rotate body components into the global frame: ``v^G = q v^B q*`` for unit ``q``.

    Uses ``v + 2 q0 (u × v) + 2 u × (u × v)`` with ``u = vec(q)``: 15 multiplications fewer
    than two Hamilton products. For ``v^B = q* v^G q`` pass ``conjugate(q)``.
    """
    q = check_last_axis(q, 4, "q")
    v = check_last_axis(v, 3, "v")
    q, v = broadcast_batch((q, 1), (v, 1))
    return _components.stack(_components.rotate(_components.unstack(q), _components.unstack(v)))


@jax.jit
def canonicalize(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """The sign of ``±q`` whose first nonzero component is positive (so ``q0 >= 0``).

    Ties at ``q0 = 0`` (180° rotations) are broken by ``q1``, then ``q2``, then ``q3``, as in
    scipy's ``as_quat(canonical=True)``; ``canonicalize(q) == canonicalize(−q)`` bit for bit.
    """
    q = check_last_axis(q, 4, "q")
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    first = jnp.where(w != 0, w, jnp.where(x != 0, x, jnp.where(y != 0, y, z)))
    return jnp.where((first < 0)[..., None], -q, q)


def from_axis_angle(
    axis: Float[ArrayLike, "*batch 3"], angle: Float[ArrayLike, "*batch"]
) -> Float[Array, "*batch 4"]:
    """``(cos θ/2, n sin θ/2)`` for a rotation by ``angle`` θ (radians) about ``axis``.

    ``axis`` need not be unit (it is normalised); a zero axis is an error.
    """
    q, zero = _from_axis_angle(check_last_axis(axis, 3, "axis"), as_inexact(angle))
    return reject(q, zero, "axis is a zero vector")


@jax.jit
def _from_axis_angle(axis: Array, angle: Array) -> tuple[Array, Array]:
    unit, _, zero = unit_and_norm(axis)
    unit, half, zero = broadcast_batch((unit, 1), (angle[..., None] / 2, 1), (zero, 0))
    return jnp.concatenate([jnp.cos(half), jnp.sin(half) * unit], axis=-1), zero


def to_axis_angle(
    q: Float[ArrayLike, "*batch 4"],
) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch"]]:
    """Unit axis ``n`` and angle ``θ ∈ [0, π]`` with ``q ∝ ±(cos θ/2, n sin θ/2)``.

    ``θ = 2 atan2(|vec q|, |q0|)`` (accurate near 0 and near π). At ``θ = 0`` the axis is
    undefined and returned as ``(1, 0, 0)``. A zero ``q`` is an error.
    """
    axis, angle, zero = _to_axis_angle(check_last_axis(q, 4, "q"))
    return reject(axis, zero, f"q {_ZERO}"), reject(angle, zero, f"q {_ZERO}")


@jax.jit
def _to_axis_angle(q: Array) -> tuple[Array, Array, Array]:
    q, zero = normalize_core(q)
    q = canonicalize(q)
    axis, sin_half, no_axis = unit_and_norm(q[..., 1:])
    axis = jnp.where(no_axis[..., None], jnp.array([1, 0, 0], dtype=q.dtype), axis)
    return axis, 2 * jnp.atan2(sin_half, q[..., 0]), zero


@jax.jit
def from_rotvec(r: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 4"]:
    """Exponential map: rotation vector ``r = θ n`` to ``(cos θ/2, n sin θ/2)``.

    Finite values and gradients at ``r = 0`` (Taylor branch of ``sin(θ/2)/θ``).
    """
    return _components.stack(_components.exp(_components.unstack(check_last_axis(r, 3, "r"))))


@jax.jit
def _log(q: Array) -> Array:
    """Logarithm map of a *unit* quaternion, ``θ n`` with ``θ ∈ [0, π]``
    (``spinax._components.log``; at exactly π the sign follows ``canonicalize``)."""
    return _components.stack(_components.log(_components.unstack(canonicalize(q))))


def to_rotvec(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3"]:
    """Logarithm map: ``θ n`` with ``θ ∈ [0, π]`` for ``q ∝ ±(cos θ/2, n sin θ/2)``.

    The inverse of ``from_rotvec`` for ``|r| < π`` (at exactly π the sign follows
    ``canonicalize``). Finite gradients at the identity. A zero ``q`` is an error.
    """
    unit, zero = normalize_core(check_last_axis(q, 4, "q"))
    return reject(_log(unit), zero, f"q {_ZERO}")


@jax.jit
def from_xyzw(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """Scalar-last ``(x, y, z, w)`` (scipy, ROS, Eigen storage) to scalar-first ``(w, x, y, z)``."""
    q = check_last_axis(q, 4, "q")
    return jnp.concatenate([q[..., 3:], q[..., :3]], axis=-1)


@jax.jit
def to_xyzw(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """Scalar-first ``(w, x, y, z)`` to scalar-last ``(x, y, z, w)`` (scipy, ROS)."""
    q = check_last_axis(q, 4, "q")
    return jnp.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _units(q0: Array, q1: Array) -> tuple[Array, Array, Array]:
    """Both quaternions normalised and broadcast, and where either is zero."""
    u0, zero0 = normalize_core(q0)
    u1, zero1 = normalize_core(q1)
    u0, u1, zero0, zero1 = broadcast_batch((u0, 1), (u1, 1), (zero0, 0), (zero1, 0))
    return u0, u1, zero0 | zero1


def slerp(
    q0: Float[ArrayLike, "*batch 4"],
    q1: Float[ArrayLike, "*batch 4"],
    t: Float[ArrayLike, "*batch"],
) -> Float[Array, "*batch 4"]:
    """Spherical linear interpolation along the shortest rotation from ``q0`` (t=0) to ``q1`` (t=1).

    ``q0 ⊗ exp(t log(q0* ⊗ q1))`` (K. Shoemake, SIGGRAPH 1985), via the log map so it is exact
    and differentiable as ``q1 → q0``; constant angular velocity ``log(q0* ⊗ q1)`` in the body
    frame of ``q0``. ``q1`` and ``−q1`` give the same path (as scipy's ``Slerp``). Inputs are
    normalised; a zero quaternion is an error. ``t`` outside [0, 1] extrapolates.
    """
    q0 = check_last_axis(q0, 4, "q0")
    q1 = check_last_axis(q1, 4, "q1")
    return reject(*_slerp(q0, q1, as_inexact(t)), f"q0 or q1 {_ZERO}")


@jax.jit
def _slerp(q0: Array, q1: Array, t: Array) -> tuple[Array, Array]:
    u0, u1, zero = _units(q0, q1)
    u0, u1, t, zero = broadcast_batch((u0, 1), (u1, 1), (t[..., None], 1), (zero, 0))
    c = _components
    return c.stack(c.slerp(c.unstack(u0), c.unstack(u1), t[..., 0])), zero


def angle_between(
    q0: Float[ArrayLike, "*batch 4"], q1: Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch"]:
    """Geodesic distance on SO(3): the angle ``θ ∈ [0, π]`` of the rotation ``q0* ⊗ q1``.

    ``θ = 2 atan2(|vec d|, |d0|)`` with ``d = q0* ⊗ q1`` of the normalised inputs: the same for
    ``±q0``, ``±q1``, accurate near 0 and π. Not differentiable at θ = 0 and θ = π (a cone, like
    ``|x|``): the gradient there is finite (0 at θ = 0). A zero quaternion is an error.
    """
    q0 = check_last_axis(q0, 4, "q0")
    q1 = check_last_axis(q1, 4, "q1")
    return reject(*_angle_between(q0, q1), f"q0 or q1 {_ZERO}")


@jax.jit
def _angle_between(q0: Array, q1: Array) -> tuple[Array, Array]:
    u0, u1, zero = _units(q0, q1)
    d = multiply(conjugate(u0), u1)
    return 2 * jnp.atan2(safe_norm(d[..., 1:]), jnp.abs(d[..., 0])), zero


@jax.jit
def kinematics(
    q: Float[ArrayLike, "*batch 4"], omega: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 4"]:
    """Quaternion rate ``q̇ = ½ q ⊗ [0, ω^B]`` for the body-frame angular velocity ``ω^B``."""
    q = check_last_axis(q, 4, "q")
    omega = check_last_axis(omega, 3, "omega")
    q, omega = broadcast_batch((q, 1), (omega, 1))
    rate = _components.times_pure(_components.unstack(q), _components.unstack(omega))
    return _components.stack(_components.scale(0.5, rate))

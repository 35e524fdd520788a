"""Unit quaternions: scalar first, Hamilton product, body → global.

Conventions: ``q = (q0, q1, q2, q3) = (cos θ/2, n sin θ/2)``, Hamilton product
(``ij = k``), and ``q = q^GB`` takes body components to global ones, ``[0, v^G] = q [0, v^B] q*``.
``q`` and ``−q`` are the same rotation; ``canonicalize`` picks one. Every function works on the
last axis and broadcasts over leading axes; float32 and float64 both work.

Products (``multiply``, ``conjugate``, ``rotate``, ``kinematics``) are the plain algebra and
assume unit quaternions where a rotation is meant. Conversions (``normalize``, ``inverse``,
``to_matrix``, ``to_axis_angle``, ``to_rotvec``, ``slerp``, ``angle_between``) accept any
nonzero scale: they first divide (exactly) by a power of two near ``max |q_i|``, so quaternions
of size 1e±200 (float64) or 1e±20 (float32) neither overflow nor underflow.

Errors: a wrong shape raises ``ValueError`` at trace time naming the argument. A zero quaternion
given to a conversion (a zero axis to ``from_axis_angle``, a matrix with determinant <= 0 to
``from_matrix``) raises ``ValueError`` naming the problem and the batch indices when the values
are concrete; under ``jit``/``vmap``/``grad`` the offending batch elements become NaN and the
others are unchanged, bit for bit. Each such function is a jitted core returning the value and
a mask of bad elements, and a thin wrapper that checks the mask when it is concrete; the other
functions are jitted whole, so eager calls compile once per shape and dtype.
"""

import functools
import math

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, PRNGKeyArray

from . import _components
from ._align_vectors import align_vectors as align_vectors
from ._math import det3, safe_norm, unit_and_norm
from ._mrp import from_mrp as from_mrp
from ._mrp import to_mrp as to_mrp
from ._quaternion_mean import mean as mean
from ._shapes import as_inexact, broadcast_batch, check_last_axis, check_square, reject

__all__ = [
    "align_vectors",
    "angle_between",
    "canonicalize",
    "conjugate",
    "from_axis_angle",
    "from_matrix",
    "from_mrp",
    "from_rotvec",
    "from_xyzw",
    "identity",
    "inverse",
    "kinematics",
    "mean",
    "multiply",
    "norm",
    "normalize",
    "random",
    "rotate",
    "slerp",
    "to_axis_angle",
    "to_matrix",
    "to_mrp",
    "to_rotvec",
    "to_xyzw",
]


def __dir__() -> list[str]:
    # The imported helpers (jax, jnp, shape checks) stay out of tab completion.
    return sorted(__all__)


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
def _normalize(q: Array) -> tuple[Array, Array]:
    unit, _, zero = unit_and_norm(q)
    return unit, zero


def normalize(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 4"]:
    """``q / |q|``: the unit quaternion of the same rotation. A zero ``q`` is an error."""
    return reject(*_normalize(check_last_axis(q, 4, "q")), f"q {_ZERO}")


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
    q, zero = _normalize(q)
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
    unit, zero = _normalize(check_last_axis(q, 4, "q"))
    return reject(_log(unit), zero, f"q {_ZERO}")


def to_matrix(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3 3"]:
    """Rotation matrix ``R = R^GB`` (``v^G = R v^B``); columns are the body axes in G.

    ``q`` is normalised first, so ``R`` is orthonormal for any nonzero scale of ``q``; a zero
    ``q`` is an error.
    """
    return reject(*_to_matrix(check_last_axis(q, 4, "q")), f"q {_ZERO}")


@jax.jit
def _to_matrix(q: Array) -> tuple[Array, Array]:
    q, zero = _normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2), zero


def from_matrix(R: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch 4"]:
    """Canonical unit quaternion of a rotation matrix ``R = R^GB``.

    Shepperd's method as Markley states it (S. W. Shepperd, J. Guidance Control 1 (1978) 223;
    F. L. Markley, J. Guidance Control Dyn. 31 (2008) 440): each column of

        [[1+tr,     R32−R23,     R13−R31,     R21−R12   ],
         [R32−R23,  1+2R11−tr,   R12+R21,     R13+R31   ],
         [R13−R31,  R12+R21,     1+2R22−tr,   R23+R32   ],
         [R21−R12,  R13+R31,     R23+R32,     1+2R33−tr ]]

    is ``4 q_i q``; the column with the largest diagonal (``|q_i| ≥ ½``) is normalised. The
    choice is a one-hot selection, so ``vmap`` and gradients see no branches, and the unchosen
    columns are polynomials (always finite). Noisy matrices (a few ulp off orthonormal, trace
    slightly above 3, near 180°) give a unit quaternion to round-off. The sign follows
    ``canonicalize``. A matrix with determinant <= 0 is an error.
    """
    q, bad = _from_matrix(check_square(R, 3, "R"))
    return reject(q, bad, "R has determinant <= 0 (not a rotation)")


@jax.jit
def _from_matrix(R: Array) -> tuple[Array, Array]:
    r = [[R[..., i, j] for j in range(3)] for i in range(3)]
    trace = r[0][0] + r[1][1] + r[2][2]
    k = [
        [1 + trace, r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]],
        [r[2][1] - r[1][2], 1 + 2 * r[0][0] - trace, r[0][1] + r[1][0], r[0][2] + r[2][0]],
        [r[0][2] - r[2][0], r[0][1] + r[1][0], 1 + 2 * r[1][1] - trace, r[1][2] + r[2][1]],
        [r[1][0] - r[0][1], r[0][2] + r[2][0], r[1][2] + r[2][1], 1 + 2 * r[2][2] - trace],
    ]
    k = jnp.stack([jnp.stack(row, axis=-1) for row in k], axis=-2)
    diagonal = jnp.diagonal(k, axis1=-2, axis2=-1)
    choice = jax.nn.one_hot(jnp.argmax(diagonal, axis=-1), 4, dtype=R.dtype)
    return canonicalize(unit_and_norm(jnp.sum(choice[..., None] * k, axis=-2))[0]), det3(R) <= 0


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
    u0, zero0 = _normalize(q0)
    u1, zero1 = _normalize(q1)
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

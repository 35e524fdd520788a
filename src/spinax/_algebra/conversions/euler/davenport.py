"""Davenport angles: rotations about three arbitrary axes, consecutive axes perpendicular.

Euler angles are the special case of coordinate axes. With unit axes ``n1, n2, n3`` and
angles ``(θ1, θ2, θ3)``, the intrinsic (``order="i"``) rotation is
``q = q(n1, θ1) ⊗ q(n2, θ2) ⊗ q(n3, θ3)`` and the extrinsic (``order="e"``) one
``q(n3, θ3) ⊗ q(n2, θ2) ⊗ q(n1, θ1)``, as scipy's ``Rotation.from_davenport``. Any rotation has
such angles exactly when ``n1 ⊥ n2`` and ``n2 ⊥ n3`` (Davenport 1973).

Sources: P. B. Davenport, "Rotations about nonorthogonal axes", AIAA J. 11 (1973) 853;
M. D. Shuster, F. L. Markley, "Generalization of the Euler angles", J. Astronaut. Sci. 51
(2003) 123; the conversion from a quaternion is the general form of E. Bernardes,
S. Viollet, PLoS ONE 17(11): e0276302 (2022), as in scipy.
"""

import functools

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .... import _components
from ...._math import cross, unit_and_norm
from ...._shapes import as_inexact, broadcast_batch, check_last_axis, reject
from ...base import quaternion as _quaternion
from .conversions import _wrap, half_angles

# Consecutive axes count as perpendicular when |n_i · n_{i+1}| <= this (scipy's tolerance).
_ORTHOGONALITY_TOL = 1e-7


def parse_order(order: str) -> bool:
    """``True`` for an extrinsic order (``"e"``, ``"extrinsic"``), ``False`` for intrinsic."""
    if order in ("e", "extrinsic"):
        return True
    if order in ("i", "intrinsic"):
        return False
    raise ValueError(f"order must be 'e'/'extrinsic' or 'i'/'intrinsic'; got {order!r}")


def from_davenport(
    axes: Float[ArrayLike, "*batch n 3"], order: str, angles: Float[ArrayLike, "*batch n"]
) -> Float[Array, "*batch 4"]:
    """Unit quaternion (scalar first) of rotations by ``angles`` about ``n = 1, 2 or 3`` axes.

    Args:
        axes: ``(n, 3)`` or ``(*batch, n, 3)`` (``(3,)`` for one axis); normalised here, and
            consecutive axes must be perpendicular.
        order: ``"i"``/``"intrinsic"`` (about the rotating axes) or ``"e"``/``"extrinsic"``.
        angles: ``(*batch, n)`` radians, in the order of ``axes`` (a scalar for one axis).

    Returns:
        ``(*batch, 4)``; the product of the elementary rotations of the module docstring.

    Raises:
        ValueError: a bad order, more than 3 axes, mismatched shapes; a zero axis or
            consecutive axes that are not perpendicular (when concrete; NaN under ``jit``).
    """
    extrinsic = parse_order(order)
    axes = check_last_axis(axes, 3, "axes")
    axes = axes[None] if axes.ndim == 1 else axes
    angles = as_inexact(angles)
    angles = angles[None] if angles.ndim == 0 else angles
    count = axes.shape[-2]
    if not 1 <= count <= 3:
        raise ValueError(f"axes must hold 1, 2 or 3 axes; got shape {axes.shape}")
    if angles.shape[-1] != count:
        raise ValueError(
            f"angles must have {count} entries on the last axis, one per axis; "
            f"got shape {angles.shape}"
        )
    return reject(*_from_davenport(axes, angles, extrinsic), _BAD_AXES)


@functools.partial(jax.jit, static_argnums=2)
def _from_davenport(axes: Array, angles: Array, extrinsic: bool) -> tuple[Array, Array]:
    units, bad = _units(axes)
    q = _quaternion.identity(dtype=angles.dtype)
    for i in range(axes.shape[-2]):
        angle, axis = broadcast_batch((angles[..., i : i + 1], 1), (units[..., i, :], 1))
        step = _quaternion.from_rotvec(angle * axis)
        q = _quaternion.multiply(step, q) if extrinsic else _quaternion.multiply(q, step)
    return tuple(broadcast_batch((q, 1), (bad, 0)))


def to_davenport(
    q: Float[ArrayLike, "*batch 4"], axes: Float[ArrayLike, "*batch 3 3"], order: str
) -> Float[Array, "*batch 3"]:
    """Davenport angles of quaternions about three axes, with scipy's ranges and lock choice.

    The axes are first turned into a Euler-like frame (Bernardes & Viollet's general form):
    with ``λ = atan2(n3 · (n1 × n2), n3 · n1)`` the rotation by λ about ``n2`` maps ``n3``
    onto ``n1``, after which the angles follow from one quaternion product and two ``atan2``
    (no matrices, no trigonometric inverses of clipped values). Ranges: the first and third
    angles in (−π, π], the middle one in ``[−λ, π − λ]`` (negated where ``λ < 0``, as scipy).
    At gimbal lock (the middle angle at
    either end) the third angle is 0 and the first carries the rotation, as in
    :func:`spinax.euler.from_quaternion` (same 64-ulp lock band, no warning; values and
    gradients finite there).

    Args:
        q: ``(*batch, 4)`` scalar first, need not be unit; a zero ``q`` is an error.
        axes: ``(3, 3)`` or ``(*batch, 3, 3)``, rows ``n1, n2, n3``; normalised here; ``n1 ⊥ n2``
            and ``n2 ⊥ n3`` (else ``ValueError`` when concrete, NaN under ``jit``).
        order: ``"i"``/``"intrinsic"`` or ``"e"``/``"extrinsic"``.

    Returns:
        ``(*batch, 3)`` radians, in the order of ``axes``.
    """
    extrinsic = parse_order(order)
    q = check_last_axis(q, 4, "q")
    axes = check_last_axis(axes, 3, "axes")
    if axes.ndim < 2 or axes.shape[-2] != 3:
        raise ValueError(f"axes must have shape (..., 3, 3); got shape {axes.shape}")
    angles, zero, bad_axes = _to_davenport(q, axes, extrinsic)
    return reject(reject(angles, zero, "q is a zero quaternion"), bad_axes, _BAD_AXES)


@functools.partial(jax.jit, static_argnums=2)
def _to_davenport(q: Array, axes: Array, extrinsic: bool) -> tuple[Array, Array, Array]:
    units, bad_axes = _units(axes)
    # Everything that depends on the axes alone is computed at the axes' own shape (often one
    # set for the whole batch) and meets the quaternions only in the product below.
    # The algorithm is written for extrinsic axes; an intrinsic sequence is the reverse.
    n1, n2, n3 = (units[..., k, :] for k in ((0, 1, 2) if extrinsic else (2, 1, 0)))
    n12 = cross(n1, n2)
    lam = jnp.atan2(_dot(n3, n12), _dot(n3, n1))
    # Flip n2 to make λ >= 0 (the angle set scipy's as_euler also picks), undone at the end.
    flipped = lam < 0
    n2 = jnp.where(flipped[..., None], -n2, n2)
    n12 = jnp.where(flipped[..., None], -n12, n12)
    lam = jnp.abs(lam)
    # The quaternions as components (spinax._components), not normalised: the angles are
    # ratios of (a, b, c, d), which half_angles rescales (XLA:CPU strides over a stacked
    # (..., 4) axis and reduces it several times slower).
    q = _components.unstack(q)
    zero = (q[0] == 0) & (q[1] == 0) & (q[2] == 0) & (q[3] == 0)
    a, *vec = _components.multiply(
        _components.unstack(_quaternion.from_rotvec(lam[..., None] * n2)), q
    )
    b, c, d = (_components.dot(vec, _components.unstack(n)) for n in (n1, n2, n12))
    middle, half_sum, half_diff, at_zero, at_pi = half_angles(a, b, c, d)
    locked = at_zero | at_pi
    first = jnp.where(
        locked,
        jnp.where(at_zero, 2 * half_sum, (-2 if extrinsic else 2) * half_diff),
        half_sum - half_diff if extrinsic else half_sum + half_diff,
    )
    third = jnp.where(locked, 0, half_sum + half_diff if extrinsic else half_sum - half_diff)
    middle = middle - lam
    middle = jnp.where(flipped, -middle, middle)
    angles = _components.stack((_wrap(first), _wrap(middle), _wrap(third)))
    angles, zero, bad_axes = broadcast_batch((angles, 1), (zero, 0), (bad_axes, 0))
    return angles, zero, bad_axes


_BAD_AXES = "axes has a zero axis or consecutive axes that are not perpendicular"


def _units(axes: Array) -> tuple[Array, Array]:
    """Unit axes ``(..., n, 3)`` and where one is zero or two consecutive ones not perpendicular."""
    units, _, zero = unit_and_norm(axes)
    dots = jnp.abs(_dot(units[..., :-1, :], units[..., 1:, :]))
    bad = jnp.any(zero, axis=-1) | jnp.any(dots > _ORTHOGONALITY_TOL, axis=-1)
    return units, bad


def _dot(a: Array, b: Array) -> Array:
    return jnp.sum(a * b, axis=-1)

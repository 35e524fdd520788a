"""Euler angles to and from rotation matrices and quaternions, for all 24 conventions."""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .... import _components
from ...._math import rescale_components
from ...._shapes import check_last_axis, reject
from ...base import quaternion as _quaternion
from .. import matrix as _matrix
from .sequences import elementary_matrix, elementary_quaternion, levi_civita, parse

# At most this many ulp of the middle angle from the pole counts as gimbal lock. Round-off at the
# pole is a few ulp; scipy's fixed 1e-7 misplaces up to 2e-7 of the rotation (from_quaternion).
_LOCK_ULPS = 64


def to_matrix(angles: Float[ArrayLike, "*batch 3"], seq: str) -> Float[Array, "*batch 3 3"]:
    """Rotation matrix ``R = R^GB`` of Euler angles, e.g. ``R_x(θ1) R_y(θ2) R_z(θ3)`` for ``"XYZ"``.

    The lecture's direction-cosine matrix ``R^30 = R^32 R^21 R^10`` is ``R.T``.

    Args:
        angles: ``(θ1, θ2, θ3)`` in radians, in the order the sequence is written.
        seq: ``"XYZ"``-style (intrinsic), ``"xyz"``-style (extrinsic), ``"1-2-3"`` or ``"123"``.

    Returns:
        ``(*batch, 3, 3)``, active, body → global: ``v^G = R v^B``.
    """
    sequence = parse(seq)
    angles = sequence.intrinsic_angles(check_last_axis(angles, 3, "angles"))
    r1, r2, r3 = (
        elementary_matrix(axis, angles[..., n]) for n, axis in enumerate(sequence.intrinsic_axes)
    )
    return r1 @ r2 @ r3


def to_quaternion(angles: Float[ArrayLike, "*batch 3"], seq: str) -> Float[Array, "*batch 4"]:
    """Unit quaternion ``q^GB = q_a1(θ1) ⊗ q_a2(θ2) ⊗ q_a3(θ3)`` of intrinsic axes ``a1 a2 a3``.

    Same arguments as :func:`to_matrix`; the result is ``(*batch, 4)``, scalar first. The lecture:
    "an Euler angle rotation sequence can be thought of as a sequence of three quaternion
    rotations".
    """
    sequence = parse(seq)
    angles = sequence.intrinsic_angles(check_last_axis(angles, 3, "angles"))
    q1, q2, q3 = (
        elementary_quaternion(axis, angles[..., n])
        for n, axis in enumerate(sequence.intrinsic_axes)
    )
    return _quaternion.multiply(_quaternion.multiply(q1, q2), q3)


def from_quaternion(q: Float[ArrayLike, "*batch 4"], seq: str) -> Float[Array, "*batch 3"]:
    """Euler angles of a quaternion by the direct method of Bernardes & Viollet (2022).

    The quaternion need not be unit: the angles do not depend on its norm (1e±200 in float64 is
    fine) or sign; a zero quaternion is an error (``ValueError`` when concrete, NaN in that
    batch element under ``jit``). Ranges
    follow scipy's ``as_euler``: the first and third angles in (−π, π], the middle one in
    [−π/2, π/2] (Tait-Bryan) or [0, π] (proper Euler).

    Gimbal lock (middle angle at ±π/2, resp. 0 or π) leaves only the sum or difference of the
    other two angles defined; as scipy does, the third angle is then set to 0 and the first
    carries the rotation, with no warning (this works under ``jit``). The lock band is
    64 ulp of the middle angle wide (1.4e-14 in float64, 7.6e-6 in float32), where scipy uses
    1e-7: inside the band, zeroing the third angle misplaces up to twice the band width of the
    rotation, so scipy's matrices round-trip only to 2e-7 near the pole while these do to
    round-off. Between 64 ulp and 1e-7 of the pole the angles therefore differ from scipy's;
    the rotations agree. Values and gradients are finite everywhere, including at the lock.

    Args:
        q: ``(*batch, 4)`` scalar first, ``q = q^GB``.
        seq: as in :func:`to_matrix`.

    Returns:
        ``(*batch, 3)`` angles in radians, in the order the sequence is written.

    Source: E. Bernardes, S. Viollet, "Quaternion to Euler angles conversion: a direct, general
    and computationally efficient method", PLoS ONE 17(11): e0276302 (2022), Algorithm 1.
    """
    sequence = parse(seq)
    q = check_last_axis(q, 4, "q")
    q = _components.unstack(q)  # components: no stacked axis for XLA:CPU to stride over
    zero = (q[0] == 0) & (q[1] == 0) & (q[2] == 0) & (q[3] == 0)
    # The algorithm is written for extrinsic axes (i, j, k); an intrinsic sequence is the
    # extrinsic one reversed.
    i, j, k = sequence.axes if sequence.extrinsic else sequence.axes[::-1]
    if sequence.proper:
        k = 3 - i - j
    sign = levi_civita(i, j, k)
    w, vi, vj, vk = q[0], q[1 + i], q[1 + j], sign * q[1 + k]
    if sequence.proper:
        a, b, c, d = w, vi, vj, vk
    else:
        # Rotating the frame by π/2 about axis j makes the Tait-Bryan sequence a proper one.
        a, b, c, d = w - vj, vi + vk, vj + w, vk - vi

    middle, half_sum, half_diff, at_zero, at_pi = half_angles(a, b, c, d)
    locked = at_zero | at_pi
    third_sign = 1 if sequence.proper else sign
    angle_i = half_sum - half_diff
    angle_k = third_sign * (half_sum + half_diff)
    # At the lock only angle_i + angle_k / third_sign (θ2 = 0) or angle_k / third_sign − angle_i
    # (θ2 = π) is defined. The angle written last is set to 0: angle_k when extrinsic, angle_i
    # when intrinsic (whose written order is k, j, i).
    if sequence.extrinsic:
        angle_i = jnp.where(locked, jnp.where(at_zero, 2 * half_sum, -2 * half_diff), angle_i)
        angle_k = jnp.where(locked, 0, angle_k)
    else:
        locked_k = third_sign * jnp.where(at_zero, 2 * half_sum, 2 * half_diff)
        angle_k = jnp.where(locked, locked_k, angle_k)
        angle_i = jnp.where(locked, 0, angle_i)
    if not sequence.proper:
        middle = middle - jnp.pi / 2
    first, third = (angle_i, angle_k) if sequence.extrinsic else (angle_k, angle_i)
    angles = jnp.stack([_wrap(first), middle, _wrap(third)], axis=-1)
    return reject(angles, zero, "q is a zero quaternion")


def from_matrix(R: Float[ArrayLike, "*batch 3 3"], seq: str) -> Float[Array, "*batch 3"]:
    """Euler angles of a rotation matrix ``R = R^GB``: :func:`from_quaternion` of its quaternion.

    Same ranges and gimbal-lock choice as :func:`from_quaternion` (and scipy's ``as_euler``);
    the quaternion comes from :func:`spinax.matrix.to_quaternion` (Shepperd's method), so a
    matrix with determinant <= 0 is an error there.

    Args:
        R: ``(*batch, 3, 3)`` rotation matrices ``R^GB`` (the lecture's ``R^BG`` transposed).
        seq: as in :func:`to_matrix`.

    Returns:
        ``(*batch, 3)`` angles in radians, in the order the sequence is written.
    """
    return from_quaternion(_matrix.to_quaternion(R), seq)


def _wrap(angle: Float[Array, "*batch"]) -> Float[Array, "*batch"]:
    """Map an angle in [−2π, 2π] into (−π, π]."""
    two_pi = 2 * jnp.pi
    return jnp.where(
        angle > jnp.pi, angle - two_pi, jnp.where(angle <= -jnp.pi, angle + two_pi, angle)
    )


def _safe_hypot(a: Array, b: Array) -> Array:
    """``|(a, b)|`` as ``safe_norm`` computes it, from the two components (no stacked axis:
    XLA:CPU reduces short last axes several times slower than it adds two arrays)."""
    sq = a * a + b * b
    nonzero = sq != 0
    return jnp.where(nonzero, jnp.sqrt(jnp.where(nonzero, sq, 1)), 0)


def half_angles(a, b, c, d):
    """Bernardes & Viollet's middle angle and half sums from the rotated (a, b, c, d):
    ``θ2 = 2 atan2(|(c, d)|, |(a, b)|)``, ``atan2(b, a)``, ``atan2(d, c)``, and where ``θ2`` is
    within the lock band of 0 or π.

    ``a, b, c, d`` need not be normalised (a common factor cancels). The vectorised
    :func:`spinax._components.atan2` (XLA:CPU's float64 ``atan2`` is scalar libm). Safe
    norms keep the gradient finite at the poles; ``(a, b)`` vanishes at ``θ2 = π`` and
    ``(c, d)`` at ``θ2 = 0``, where that half angle is not used, so atan2 gets a
    harmless ``(0, 1)`` there (the double where).
    """
    # The half sums are ratios, and so is the middle angle once (a, b, c, d) are rescaled by
    # the same power of two (exactly): the norms then neither overflow nor underflow. Each
    # angle is computed once (_components.materialised): every angle written out reads them.
    sa, sb, sc, sd = rescale_components((a, b, c, d))[0]
    (middle,) = _components.materialised(
        2 * _components.atan2(_safe_hypot(sc, sd), _safe_hypot(sa, sb))
    )
    band = _LOCK_ULPS * jnp.finfo(middle.dtype).eps
    at_zero, at_pi = middle <= band, middle >= jnp.pi - band
    half_sum = _components.atan2(jnp.where(at_pi, 0, b), jnp.where(at_pi, 1, a))
    half_diff = _components.atan2(jnp.where(at_zero, 0, d), jnp.where(at_zero, 1, c))
    half_sum, half_diff = _components.materialised(half_sum, half_diff)
    return middle, half_sum, half_diff, at_zero, at_pi

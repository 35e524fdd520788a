"""Euler-angle rates and the body-frame angular velocity; gimbal lock."""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float

from ...._math import cross
from ...._shapes import check_last_axis
from .sequences import Sequence, elementary_matrix, parse


def rate_matrix(angles: Float[Array, "*batch 3"], sequence: Sequence) -> Float[Array, "*batch 3 3"]:
    """``E`` with ``ω^B = E θ̇`` (angles and rates in the written order).

    For intrinsic axes ``(a1, a2, a3)`` and ``R = R1 R2 R3``, each rate turns the body about its
    own axis, seen from the body frame (the lecture's small-rotation argument):
    ``ω^B = R3ᵀ R2ᵀ e_a1 θ̇1 + R3ᵀ e_a2 θ̇2 + e_a3 θ̇3``. An extrinsic sequence is the intrinsic
    one reversed, so its columns come in reverse order.
    """
    a1, a2, a3 = sequence.intrinsic_axes
    intrinsic = sequence.intrinsic_angles(angles)
    r2 = elementary_matrix(a2, intrinsic[..., 1])
    r3 = elementary_matrix(a3, intrinsic[..., 2])
    # Row a of R is column a of Rᵀ, i.e. Rᵀ e_a.
    column1 = jnp.einsum("...nm,...n->...m", r3, r2[..., a1, :])
    column2 = r3[..., a2, :]
    column3 = jnp.zeros_like(column2).at[..., a3].set(1)
    columns = [column1, column2, column3]
    if sequence.extrinsic:
        columns.reverse()
    return jnp.stack(columns, axis=-1)


def rates_to_omega(
    angles: Float[ArrayLike, "*batch 3"], rates: Float[ArrayLike, "*batch 3"], seq: str
) -> Float[Array, "*batch 3"]:
    """Body-frame angular velocity ``ω^B = E(θ) θ̇`` from Euler angles and their rates.

    For the lecture's 1-2-3 sequence ``(η, ξ, λ)``:
    ``E = [[cξ cλ, sλ, 0], [−cξ sλ, cλ, 0], [sξ, 0, 1]]``. All 24 conventions.

    Args:
        angles: ``(*batch, 3)`` radians, in the order the sequence is written.
        rates: ``(*batch, 3)`` their time derivatives, same order; broadcasts with ``angles``.
        seq: as in :func:`spinax.euler.to_matrix`.

    Returns:
        ``ω^B``, ``(*batch, 3)``, in the body frame (the lecture's ``ω^3``).
    """
    sequence = parse(seq)
    angles, rates = _broadcast(
        check_last_axis(angles, 3, "angles"), check_last_axis(rates, 3, "rates")
    )
    return jnp.einsum("...ij,...j->...i", rate_matrix(angles, sequence), rates)


def omega_to_rates(
    angles: Float[ArrayLike, "*batch 3"], omega: Float[ArrayLike, "*batch 3"], seq: str
) -> Float[Array, "*batch 3"]:
    """Euler-angle rates ``θ̇ = E(θ)⁻¹ ω^B`` from the body-frame angular velocity.

    Solved by Cramer's rule: the rows of ``E⁻¹`` are ``(c2 × c3, c3 × c1, c1 × c2) / det E`` for
    the columns ``c`` of ``E``. The middle column is a unit vector orthogonal to the other two
    (the middle axis is perpendicular to the first and to the last), so the middle row is
    exactly ``c2`` and the middle rate ``c2 · ω`` is finite everywhere. ``det E = ±cos θ2``
    (Tait-Bryan) or ``±sin θ2`` (proper Euler) vanishes at gimbal lock, where the first and third
    rates are singular by design (the lecture: "the Euler angle formulation is not well posed for
    all Euler angles"): they come out huge where ``det E`` is round-off (~1e16 at
    ``θ2 = π/2`` in float64), ±inf or NaN where it is exactly 0 (``θ2 = 0``); never an
    exception, also under ``jit``. :func:`gimbal_lock_distance` tells how close the angles are.

    Args:
        angles: ``(*batch, 3)`` radians, in the order the sequence is written.
        omega: ``(*batch, 3)`` ``ω^B`` in the body frame; broadcasts with ``angles``.
        seq: as in :func:`spinax.euler.to_matrix`.

    Returns:
        ``(*batch, 3)`` angle rates, in the order the sequence is written.
    """
    sequence = parse(seq)
    angles, omega = _broadcast(
        check_last_axis(angles, 3, "angles"), check_last_axis(omega, 3, "omega")
    )
    e = rate_matrix(angles, sequence)
    c1, c2, c3 = e[..., 0], e[..., 1], e[..., 2]
    first, third = cross(c2, c3), cross(c1, c2)
    det = jnp.sum(c1 * first, axis=-1)
    dot = lambda a, b: jnp.sum(a * b, axis=-1)
    return jnp.stack([dot(first, omega) / det, dot(c2, omega), dot(third, omega) / det], axis=-1)


GIMBAL_LOCK_TOL = 1e-7
"""Default ``tol`` of :func:`gimbal_lock`: scipy's ``Rotation.as_euler`` warns "Gimbal lock
detected" when the middle angle is within 1e-7 rad of the pole, where ``|det E| ≈ 1e-7``."""


def gimbal_lock_distance(angles: Float[ArrayLike, "*batch 3"], seq: str) -> Float[Array, "*batch"]:
    """How close Euler angles are to gimbal lock, as ``|det E|`` of the rate matrix.

    ``|det E| = |cos θ2|`` (Tait-Bryan: lock at θ2 = ±π/2) or ``|sin θ2|`` (proper Euler: lock at
    θ2 = 0, π), the sine of the angular distance of the middle angle from the pole, in [0, 1].
    :func:`omega_to_rates` amplifies ω by up to ``1 / |det E|``. Usable under ``jit``, no warning.

    Args:
        angles: ``(*batch, 3)`` radians, in the order the sequence is written.
        seq: as in :func:`spinax.euler.to_matrix`.

    Returns:
        ``(*batch,)`` distance ``|det E|``, in the dtype of ``angles``.
    """
    sequence = parse(seq)
    middle = check_last_axis(angles, 3, "angles")[..., 1]
    return jnp.abs(jnp.sin(middle) if sequence.proper else jnp.cos(middle))


def gimbal_lock(
    angles: Float[ArrayLike, "*batch 3"], seq: str, tol: float = GIMBAL_LOCK_TOL
) -> Bool[Array, "*batch"]:
    """Whether Euler angles are at gimbal lock: ``gimbal_lock_distance(angles, seq) <= tol``.

    The default ``tol = 1e-7`` is scipy's: ``Rotation.as_euler`` warns "Gimbal lock detected"
    within 1e-7 rad of the pole (``|det E| ≈`` the distance there). Pass a larger ``tol`` to
    flag angles whose rates :func:`omega_to_rates` amplifies by more than ``1 / tol``.

    Args:
        angles: ``(*batch, 3)`` radians, in the order the sequence is written.
        seq: as in :func:`spinax.euler.to_matrix`.
        tol: the largest ``|det E|`` that counts as locked.

    Returns:
        ``(*batch,)`` boolean lock flags.
    """
    return gimbal_lock_distance(angles, seq) <= tol


def _broadcast(a: Array, b: Array) -> tuple[Array, Array]:
    """Broadcast two ``(..., 3)`` arrays explicitly (rank promotion is an error in the tests)."""
    shape = jnp.broadcast_shapes(a.shape, b.shape)
    return jnp.broadcast_to(a, shape), jnp.broadcast_to(b, shape)

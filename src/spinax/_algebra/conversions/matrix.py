"""Rotation matrices: body axes, orthonormality, the polar factor, kinematics.

The functions behind :mod:`spinax.matrix` (conventions and error policy there).
"""

import jax
import jax.numpy as jnp
from jax import lax
from jaxtyping import Array, ArrayLike, Float

from ..._math import cross, det3, hat, rescale, safe_norm
from ..._shapes import broadcast_batch, check_last_axis, check_square, reject
from . import quaternion_matrix

# Scaled Newton converges quadratically: 6 steps reach round-off from condition numbers up to
# 1e8 (tests/test_matrix.py), 8 leave a margin at ~50 flops a step.
_NEWTON_STEPS = 8


@jax.jit
def from_body_axes(
    e_x: Float[ArrayLike, "*batch 3"],
    e_y: Float[ArrayLike, "*batch 3"],
    e_z: Float[ArrayLike, "*batch 3"],
) -> Float[Array, "*batch 3 3"]:
    """``R^GB`` whose columns are the body axes ``e_x, e_y, e_z`` written in the global frame.

    The axes are taken as given (no orthonormalisation; see ``orthonormalize``).
    """
    axes = [check_last_axis(e, 3, n) for e, n in ((e_x, "e_x"), (e_y, "e_y"), (e_z, "e_z"))]
    return jnp.stack(broadcast_batch(*((e, 1) for e in axes)), axis=-1)


@jax.jit
def orthonormality_error(R: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch"]:
    """``‖RᵀR − I‖_F``: zero exactly for orthogonal matrices; gradient 0 (not NaN) there."""
    R = check_square(R, 3, "R")
    gram = (
        jnp.einsum("...ki,...kj->...ij", R, R) - jnp.eye(3, dtype=R.dtype)[(None,) * (R.ndim - 2)]
    )
    return safe_norm(gram.reshape(*gram.shape[:-2], 9))


def orthonormalize(R: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch 3 3"]:
    """The rotation nearest to ``R`` in the Frobenius norm: the orthogonal polar factor.

    Higham's scaled Newton iteration (N. J. Higham, "Computing the polar decomposition — with
    applications", SIAM J. Sci. Stat. Comput. 7 (1986) 1160, eq. 3.2 with Frobenius scaling):
    ``X ← ½ (γ X + X⁻ᵀ / γ)``, ``γ = (‖X⁻¹‖_F / ‖X‖_F)^½``, with ``X⁻ᵀ = cof(X) / det X`` in
    closed form, for a fixed number of steps (no data-dependent control flow). It is chosen over
    the eigenvector of Bar-Itzhack's 4 × 4 matrix because the eigendecomposition's derivative is
    NaN when the other three eigenvalues coincide, which they do at every exact rotation; the
    fixed-count iteration is differentiable everywhere with ``det R > 0``. ``R`` is first divided
    by a power of two near its largest entry (the polar factor does not depend on scale). A
    matrix with determinant <= 0 is an error (its polar factor is not a rotation).
    """
    return reject(
        *_orthonormalize(check_square(R, 3, "R")), "R has determinant <= 0 (not a rotation)"
    )


@jax.jit
def _orthonormalize(R: Array) -> tuple[Array, Array]:
    batch = R.shape[:-2]
    X = rescale(R.reshape(*batch, 9))[0].reshape(*batch, 3, 3)
    bad = det3(X) <= 0
    X = jnp.where(bad[..., None, None], jnp.eye(3, dtype=R.dtype), X)
    X = lax.fori_loop(0, _NEWTON_STEPS, lambda _, X: _newton_step(X), X)
    return X, bad


def _newton_step(X: Array) -> Array:
    """One step ``½ (γ X + X⁻ᵀ / γ)`` of Higham's scaled Newton iteration for the polar factor."""
    a, b, c = X[..., :, 0], X[..., :, 1], X[..., :, 2]
    cofactor = jnp.stack([cross(b, c), cross(c, a), cross(a, b)], axis=-1)  # det(X) X⁻ᵀ
    det = det3(X)[..., None, None]
    gamma = jnp.sqrt(_frobenius(cofactor) / (jnp.abs(det) * _frobenius(X)))
    return 0.5 * (gamma * X + cofactor / (gamma * det))


def _frobenius(m: Array) -> Array:
    """``‖m‖_F`` kept as ``(..., 1, 1)`` for broadcasting against ``(..., 3, 3)``."""
    return jnp.sqrt(jnp.sum(m * m, axis=(-2, -1), keepdims=True))


@jax.jit
def kinematics(
    R: Float[ArrayLike, "*batch 3 3"], omega: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 3 3"]:
    """``Ṙ = R [ω^B]×`` for the body-frame angular velocity ``ω^B`` (equivalently ``[ω^G]× R``)."""
    R = check_square(R, 3, "R")
    omega = check_last_axis(omega, 3, "omega")
    R, skew = broadcast_batch((R, 2), (hat(omega), 2))
    return jnp.einsum("...ij,...jk->...ik", R, skew)


def to_quaternion(R: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch 4"]:
    """Canonical unit quaternion of ``R`` (Shepperd/Markley); see ``quaternion.from_matrix``."""
    return quaternion_matrix.from_matrix(R)


def from_quaternion(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3 3"]:
    """``R^GB`` of a (normalised) quaternion; see ``quaternion.to_matrix``."""
    return quaternion_matrix.to_matrix(q)

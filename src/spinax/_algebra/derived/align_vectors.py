"""Wahba's problem: the rotation that best aligns two sets of vectors."""

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..._eigen import dominant_eigenvector
from ..._math import cross, det3, unit_and_norm
from ..._shapes import as_inexact, check_last_axis
from ..base import quaternion as _quaternion
from ..conversions.quaternion_matrix import to_matrix

# |(1 + a·b, b × a)| below this many ulp counts as antiparallel (see _fixed_primary).
_ANTIPARALLEL = 64


def align_vectors(
    a: Float[ArrayLike, "n 3"],
    b: Float[ArrayLike, "n 3"],
    weights: Float[ArrayLike, " n"] | None = None,
) -> tuple[Float[Array, "4"], Float[Array, ""], Float[Array, "3 3"]]:
    """The rotation ``q`` minimising ``½ Σ w_i |a_i − R(q) b_i|²`` (Wahba's problem).

    ``a`` are the vectors seen in frame A, ``b`` the same vectors seen in frame B, so ``R(q)``
    takes B components to A components (scipy's ``Rotation.align_vectors(a, b)``).

    Finite weights: Davenport's q-method. With the attitude profile matrix
    ``B = Σ w_i a_i b_iᵀ``, ``σ = tr B``, ``S = B + Bᵀ`` and
    ``z = (B₃₂ − B₂₃, B₁₃ − B₃₁, B₂₁ − B₁₂)``, the loss is ``½ Σ w_i(|a_i|² + |b_i|²) − qᵀKq``
    for the scalar-first quaternion and ``K = [[σ, zᵀ], [z, S − σI]]``; ``q`` is the
    eigenvector of the largest eigenvalue ``λ`` of ``K`` (a rotation by construction, no
    reflection to correct, differentiable wherever the solution is unique, also at the
    identity and at 180°). The sensitivity is scipy's: with the signed singular values
    ``s`` of ``B`` (the eigenvalues of ``R(q)ᵀB``), ``κ = s₁s₂ + s₂s₃ + s₃s₁``,
    ``ζ = (s₁+s₂)(s₂+s₃)(s₃+s₁)``, it is ``mean(w) (κ I + B Bᵀ) / ζ``: the covariance of the
    rotation-vector error up to the harmonic mean of the measurement variances (Markley 1993),
    computed from ``tr``, ``det`` and ``tr(H²)`` of ``H = R(q)ᵀB`` without an SVD. The
    eigenvector is then turned about the pair of largest weight by the secondary step below
    (the others' best turn about that vector, its own term left out: it is zero): at the
    optimum that turn is zero, but where weights lie many decades apart ``K`` holds the smaller
    ones only to ``eps × max(w)``, and the turn recovers them.

    One infinite weight, or a single pair: the ``a``/``b`` pair of infinite weight (the
    primary) is aligned exactly by the shortest rotation (π about an axis perpendicular to
    ``a`` if they are antiparallel), then the others are aligned as well as possible by a
    rotation about that vector, ``φ = atan2(Σ w (c × a)·â, Σ w (c·a − (c·â)(a·â)))`` with
    ``c`` the rotated ``b``. The sensitivity is then NaN (undefined).

    Args:
        a: ``(n, 3)`` or ``(3,)``, in frame A.
        b: ``(n, 3)`` or ``(3,)``, in frame B, the same shape.
        weights: ``(n,)`` non-negative, at most one ``inf``; ``None`` for all ones.

    Returns:
        ``(q, rssd, sensitivity)``: the canonical unit quaternion (scalar first) of the
        rotation B → A; ``(Σ w_i |a_i − R b_i|²)^½`` over the finite weights, computed directly
        (not as a difference of sums); the ``(3, 3)`` sensitivity matrix.

    Raises:
        ValueError: shapes that differ or are not ``(n, 3)``; weights of the wrong shape, or
            (when concrete) negative, or more than one infinite; a zero primary vector. Under
            ``jit`` bad weights or a zero primary vector give NaN.

    Sources: G. Wahba, "A least squares estimate of satellite attitude", SIAM Review 7 (1965)
    409; Davenport's q-method as stated by F. L. Markley, D. Mortari, "Quaternion attitude
    estimation using vector observations", J. Astronaut. Sci. 48 (2000) 359; the sensitivity:
    F. L. Markley, "Attitude determination using vector observations: a fast optimal matrix
    algorithm", J. Astronaut. Sci. 41 (1993) 261.
    """
    a, b, weights = _check(a, b, weights)
    # The checks need concrete values; under jit (tracers) bad weights give NaN instead.
    negative, infinite = jnp.any(weights < 0), jnp.sum(jnp.isinf(weights))
    if _concrete(negative) and negative:
        raise ValueError("weights must be non-negative")
    if _concrete(infinite) and infinite > 1:
        raise ValueError(f"weights may hold at most one infinite entry; got {int(infinite)}")
    if _concrete(infinite) and (infinite == 1 or a.shape[0] == 1):
        primary = jnp.argmax(jnp.isinf(weights))
        for name, x in (("a", a), ("b", b)):
            zero = jnp.all(x[primary] == 0)
            if _concrete(zero) and zero:
                raise ValueError(f"the primary vector of {name} must be nonzero")
    return _align(a, b, weights)


def _concrete(x: Array) -> bool:
    return not isinstance(x, jax.core.Tracer)


def _check(a: ArrayLike, b: ArrayLike, weights: ArrayLike | None) -> tuple[Array, Array, Array]:
    """Shapes as scipy accepts them: ``(n, 3)`` or ``(3,)``, equal; weights ``(n,)``."""
    a, b = check_last_axis(a, 3, "a"), check_last_axis(b, 3, "b")
    a, b = (x[None] if x.ndim == 1 else x for x in (a, b))
    if a.ndim != 2 or a.shape != b.shape:
        raise ValueError(
            f"a and b must have the same shape, (n, 3) or (3,); got {a.shape} and {b.shape}"
        )
    dtype = jnp.result_type(a, b)
    a, b = a.astype(dtype), b.astype(dtype)
    weights = jnp.ones(a.shape[0], dtype) if weights is None else as_inexact(weights)
    if weights.ndim != 1 or weights.shape[0] != a.shape[0]:
        raise ValueError(
            f"weights must have shape ({a.shape[0]},), one per vector; got {weights.shape}"
        )
    return a, b, weights.astype(dtype)


@jax.jit
def _align(a: Array, b: Array, weights: Array) -> tuple[Array, Array, Array]:
    infinite = jnp.isinf(weights)
    finite = jnp.where(infinite, 0, weights)
    primary = jnp.argmax(infinite)
    # a zero primary vector (one pair, or the pair of infinite weight) has no direction
    zero_primary = jnp.all(a[primary] == 0) | jnp.all(b[primary] == 0)
    uses_primary = jnp.any(infinite) | (a.shape[0] == 1)
    bad = jnp.any(weights < 0) | (jnp.sum(infinite) > 1) | (uses_primary & zero_primary)
    q, sensitivity = _fixed_primary(a, b, finite, primary)
    if a.shape[0] > 1:
        q_wahba, sensitivity_wahba = _q_method(a, b, finite)
        use_primary = jnp.any(infinite)
        q = jnp.where(use_primary, q, q_wahba)
        sensitivity = jnp.where(use_primary, sensitivity, sensitivity_wahba)
    residual = a - _quaternion.rotate(q, b)
    ssd = jnp.sum(finite * jnp.sum(residual * residual, axis=-1))
    # sqrt has an infinite derivative at 0 (exact alignment): the double where keeps it finite
    # (0 there), and 0 * ssd keeps a NaN weight's NaN.
    rssd = jnp.where(ssd > 0, jnp.sqrt(jnp.where(ssd > 0, ssd, 1)), 0 * ssd)
    nan = jnp.nan
    return jnp.where(bad, nan, q), jnp.where(bad, nan, rssd), jnp.where(bad, nan, sensitivity)


def _q_method(a: Array, b: Array, weights: Array) -> tuple[Array, Array]:
    """Davenport's q-method and scipy's sensitivity matrix (see :func:`align_vectors`)."""
    B = jnp.einsum("n,ni,nj->ij", weights, a, b)
    sigma = jnp.trace(B)
    z = jnp.stack([B[2, 1] - B[1, 2], B[0, 2] - B[2, 0], B[1, 0] - B[0, 1]])
    K = jnp.block([[sigma[None, None], z[None, :]], [z[:, None], B + B.T - sigma * jnp.eye(3)]])
    primary = jnp.argmax(weights)
    q = _turn_about_primary(dominant_eigenvector(K), a, b, weights, primary)
    H = to_matrix(q).T @ B
    trace = jnp.trace(H)
    kappa = (trace * trace - jnp.sum(H * H.T)) / 2
    zeta = trace * kappa - det3(H)
    sensitivity = jnp.mean(weights) / zeta * (kappa * jnp.eye(3) + B @ B.T)
    return q, sensitivity


def _fixed_primary(a: Array, b: Array, weights: Array, primary: Array) -> tuple[Array, Array]:
    """Align ``a[primary]`` and ``b[primary]`` exactly, then the rest about that vector."""
    a_hat, _, _ = unit_and_norm(a[primary])
    b_hat, _, _ = unit_and_norm(b[primary])
    e = jax.nn.one_hot(jnp.argmin(jnp.abs(a_hat)), 3, dtype=a.dtype)
    flip = jnp.concatenate([jnp.zeros(1, a.dtype), unit_and_norm(cross(e, a_hat))[0]])
    # Within round-off of antiparallel the axis b × a is noise: turn π about e_i × a (i: the
    # smallest |a_i|, as scipy), which leaves b within round-off of a, then the short rest.
    size, q = _shortest(b_hat, a_hat)
    q_rest = _quaternion.multiply(_shortest(_quaternion.rotate(flip, b_hat), a_hat)[1], flip)
    q = jnp.where(size <= _ANTIPARALLEL * jnp.finfo(a.dtype).eps, q_rest, q)
    if a.shape[0] > 1:
        q = _turn_about_primary(q, a, b, weights, primary)
    return _quaternion.canonicalize(q), jnp.full((3, 3), jnp.nan, a.dtype)


def _turn_about_primary(q: Array, a: Array, b: Array, weights: Array, primary: Array) -> Array:
    """``Exp(φ â) ⊗ q``, canonical: the turn about the primary vector ``â = a[primary]/|a|``
    that best aligns the other pairs, ``φ = atan2(Σ w (c × a)·â, Σ w (c·a − (c·â)(a·â)))``
    with ``c = R(q) b``; the primary's own terms are zero (left out, as round-off of a large
    weight would not be), and no secondary information means no turn."""
    a_hat, _, _ = unit_and_norm(a[primary])
    weights = weights.at[primary].set(0)
    c = _quaternion.rotate(q, b)
    sin_term = jnp.sum(weights * (cross(c, a) @ a_hat))
    cos_term = jnp.sum(weights * (jnp.sum(c * a, axis=-1) - (c @ a_hat) * (a @ a_hat)))
    none = (sin_term == 0) & (cos_term == 0)
    phi = jnp.atan2(jnp.where(none, 0, sin_term), jnp.where(none, 1, cos_term))
    return _quaternion.canonicalize(_quaternion.multiply(_quaternion.from_rotvec(phi * a_hat), q))


def _shortest(u: Array, v: Array) -> tuple[Array, Array]:
    """``|(1 + u·v, u × v)|`` and the unit quaternion of the shortest rotation taking u to v.

    ``(1 + u·v, u × v) = 2 cos(θ/2) (cos θ/2, n sin θ/2)`` for unit vectors; ``1 + u·v`` is
    computed as ``|u + v|²/2``, accurate near antiparallel.
    """
    total = u + v
    unit, size, _ = unit_and_norm(
        jnp.concatenate([jnp.sum(total * total, axis=-1, keepdims=True) / 2, cross(u, v)], -1)
    )
    return size, unit

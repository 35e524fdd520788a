"""The dominant eigenvector of a symmetric matrix, differentiable wherever it is unique.

``jnp.linalg.eigh`` differentiates every eigenvector, so its reverse-mode derivative is NaN as
soon as *any* two eigenvalues coincide exactly (the 1/(λ_i − λ_j) of the unused pairs meets a
zero cotangent), even when only the largest one is used. Quaternion averaging and
Davenport's q-method need only the eigenvector ``v`` of the largest eigenvalue ``λ``, whose
first-order perturbation (e.g. G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed.,
2013, ch. 8) is

    dv = Σ_{i ≠ max} v_i (v_iᵀ dK v) / (λ − λ_i),

finite whenever ``λ`` is simple (the problem has a unique solution), whatever the other
eigenvalues do: for a set of equal quaternions three of them coincide.
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float


@jax.custom_jvp
def dominant_eigenvector(K: Float[Array, "*batch n n"]) -> Float[Array, "*batch n"]:
    """Unit eigenvector of the largest eigenvalue of the symmetric matrices ``K``.

    The sign is whatever ``eigh`` returns (callers fix it). The derivative is the perturbation
    formula of the module docstring; where the largest eigenvalue is repeated (no unique
    eigenvector), the degenerate directions contribute 0 instead of a division by zero.
    """
    return jnp.linalg.eigh(K)[1][..., -1]


@dominant_eigenvector.defjvp
def _dominant_eigenvector_jvp(primals, tangents):
    (K,), (dK,) = primals, tangents
    values, vectors = jnp.linalg.eigh(K)
    v = vectors[..., -1]
    gap = values[..., -1:] - values  # (..., n); 0 in the last entry
    simple = gap > 0
    inverse_gap = jnp.where(simple, 1 / jnp.where(simple, gap, 1), 0)
    dK_v = jnp.einsum("...ij,...j->...i", (dK + jnp.swapaxes(dK, -1, -2)) / 2, v)
    coefficients = jnp.einsum("...ji,...j->...i", vectors, dK_v) * inverse_gap
    return v, jnp.einsum("...ij,...j->...i", vectors, coefficients)

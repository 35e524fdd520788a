"""Legendre's incomplete elliptic integrals F(φ|m) and Π(n; φ|m) through Carlson's R_F, R_J.

For ``|φ| <= π/2``, with ``s = sin φ``, ``c = cos φ`` (DLMF 19.25.5, 19.25.14)::

    F(φ|m)    = s R_F(c², 1 − m s², 1)
    Π(n; φ|m) = s R_F(c², 1 − m s², 1) + (n/3) s³ R_J(c², 1 − m s², 1, 1 − n s²)

and every real φ is reached by quasi-periodicity, ``F(φ + jπ) = F(φ) + 2j K(m)`` and
``Π(φ + jπ) = Π(φ) + 2j Π(n|m)`` (DLMF 19.2.10): continuous and differentiable in φ, as the
amplitude ``am(u)`` of a long orbit needs. DLMF sign convention for n (scipy has no Π).
"""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._args import float_arrays
from ._carlson import STEPS, rc_with_difference, rf_and_rj


def reduce_amplitude(
    phi: Float[Array, "*batch"],
) -> tuple[Float[Array, "*batch"], Float[Array, "*batch"], Float[Array, "*batch"]]:
    """``φ = φ' + jπ`` with ``|φ'| <= π/2``: returns j (as a float), ``sin φ'`` and ``cos² φ'``."""
    j = jnp.round(phi / jnp.pi)
    reduced = phi - j * jnp.pi
    cos = jnp.cos(reduced)
    return j, jnp.sin(reduced), cos * cos


def periods(j: Float[Array, "*batch"], complete: Float[Array, "*batch"]) -> Float[Array, "*batch"]:
    """``2j · complete``, and exactly 0 for j = 0 even where the complete integral is infinite."""
    return jnp.where(j == 0, 0, 2 * j * jnp.where(j == 0, 0, complete))


def legendre_reduced(n, s, c_sq, m, mc):
    """``(F(φ'|m), Π(n; φ'|m))`` for a reduced amplitude (``s = sin φ'``, ``c_sq = cos² φ'``,
    ``mc = 1 − m``) from one shared Carlson duplication; ``n=None`` gives ``(F, None)``.

    ``1 − m sin²φ`` is written ``mc + m cos²φ``: accurate where both m and sin²φ → 1.
    ``s = 1, c_sq = 0`` gives the complete integrals ``(K(m), Π(n|m))`` (infinite at mc = 0).
    """
    y = mc + m * c_sq
    if n is None:
        return s * rf_and_rj(c_sq, y, jnp.ones_like(c_sq))[0], None
    moved = m / jnp.where(n < -1, n, -1)
    return legendre_scaled(s, c_sq, y, jnp.ones_like(s), n, moved)


def moved_characteristic(alpha, n_alpha, n_moved):
    """``(n < −1, c)``: whether ``legendre_scaled`` moves the characteristic, and the one its
    R_J then sees, ``c = n'α`` or ``nα`` (its third argument is ``1 − c σ²``)."""
    moved = n_alpha < -alpha
    return moved, jnp.where(moved, n_moved * alpha, n_alpha)


def legendre_scaled(sigma, c_sq, y, alpha, n_alpha, n_moved, steps=STEPS):
    """``(F(φ|m)/λ, Π(n; φ|m)/λ)`` for ``|φ| <= π/2`` given ``σ = sin φ/λ``, ``c_sq = cos²φ``,
    ``y = 1 − m sin²φ``, ``α = λ²``, ``n α`` and ``n' = m/n`` (used where n < −1); λ = 1 is
    ``legendre_reduced``. Given as products, the arguments keep their derivatives where n, m and
    λ alone do not (a free body next to equal moments: n ∝ 1/I32, λ ∝ √I32).

    ``F/λ = σ R_F(c², y, 1)``, ``Π/λ = F/λ + (nα/3) σ³ R_J(c², y, 1, 1 − nα σ²)`` (DLMF
    19.25.5, 19.25.14), with ``1 − n sin²φ`` written ``(1 − n) + n cos²φ`` for n > 0. For n < −1
    the characteristic is first moved to n' in (−1, 0] (DLMF 19.7.9, ``c = csc²φ`` scaled out)::

        Π/λ = σ R_C(x, x + σ² (α − nα)(1 − n')) − (n'α/3) σ³ R_J(c², y, 1, 1 − n'α σ²)

    with ``x = c² y``: the duplication's arguments then stay within a factor 1 + m of each other,
    where for large |n| they spread beyond what its fixed step count resolves (1.6% wrong at
    n = −5e11). ``steps``: the duplications of ``rf_and_rj`` (fewer only for close arguments).
    """
    sigma_sq = sigma * sigma
    moved, characteristic = moved_characteristic(alpha, n_alpha, n_moved)
    positive = n_alpha > 0
    n = jnp.where(positive, n_alpha, 0) / jnp.where(positive, alpha, 1)
    p = jnp.where(characteristic < 0, 1 - characteristic * sigma_sq, (1 - n) + n * c_sq)
    rf, rj = rf_and_rj(c_sq, y, jnp.ones_like(c_sq), p, steps)
    f = sigma * rf
    third = characteristic / 3 * (sigma_sq * sigma) * rj
    x = c_sq * y
    d = sigma_sq * (alpha - n_alpha) * (1 - n_moved)
    return f, jnp.where(moved, sigma * rc_with_difference(x, x + d, d) - third, f + third)


def _complete(n, j, m, mc):
    """The complete integrals for the periods; m, mc replaced by a finite (0, 1) where j = 0."""
    needed = j != 0
    m, mc = jnp.where(needed, m, 0), jnp.where(needed, mc, 1)
    return legendre_reduced(n, jnp.ones_like(m), jnp.zeros_like(m), m, mc)


def ellipkinc(
    phi: Float[ArrayLike, "*batch"], m: Float[ArrayLike, "*batch"]
) -> Float[Array, "*batch"]:
    """Incomplete elliptic integral of the first kind ``F(φ|m) = ∫₀^φ dθ/√(1 − m sin²θ)``.

    Like ``scipy.special.ellipkinc``; any real φ (quasi-periodic continuation), ``m <= 1``
    (``|φ| < π/2`` at ``m = 1``, where ``F = artanh(sin φ)``).

    Args:
        phi: amplitude φ (radians).
        m: parameter ``m = k²``.

    Returns:
        ``F(φ|m)``, the broadcast shape.
    """
    phi, m = float_arrays(phi, m)
    j, s, c_sq = reduce_amplitude(phi)
    f, _ = legendre_reduced(None, s, c_sq, m, 1 - m)
    return f + periods(j, _complete(None, j, m, 1 - m)[0])


def ellippi(n: Float[ArrayLike, "*batch"], m: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch"]:
    """Complete elliptic integral of the third kind
    ``Π(n|m) = ∫₀^{π/2} dθ / ((1 − n sin²θ) √(1 − m sin²θ))`` (DLMF 19.25.2).

    Args:
        n: characteristic, ``n < 1``.
        m: parameter ``m = k² < 1``.

    Returns:
        ``Π(n|m)``, the broadcast shape.
    """
    n, m = float_arrays(n, m)
    return legendre_reduced(n, jnp.ones_like(m), jnp.zeros_like(m), m, 1 - m)[1]


def ellippiinc(
    n: Float[ArrayLike, "*batch"], phi: Float[ArrayLike, "*batch"], m: Float[ArrayLike, "*batch"]
) -> Float[Array, "*batch"]:
    """Incomplete elliptic integral of the third kind
    ``Π(n; φ|m) = ∫₀^φ dθ / ((1 − n sin²θ) √(1 − m sin²θ))`` (DLMF 19.2.7 convention).

    Carlson form for the reduced amplitude plus quasi-periodic continuation (module docstring);
    continuous and differentiable in φ for every real φ.

    Args:
        n: characteristic, ``n < 1`` (so that ``1 − n sin²θ > 0``).
        phi: amplitude φ (radians), any real value (``|φ| < π/2`` when ``m = 1``).
        m: parameter ``m = k² <= 1``.

    Returns:
        ``Π(n; φ|m)``, the broadcast shape.
    """
    n, phi, m = float_arrays(n, phi, m)
    j, s, c_sq = reduce_amplitude(phi)
    _, pi = legendre_reduced(n, s, c_sq, m, 1 - m)
    return pi + periods(j, _complete(n, j, m, 1 - m)[1])

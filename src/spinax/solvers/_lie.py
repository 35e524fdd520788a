"""The Lie-group pieces shared by the geometric solvers: right translation by Exp and dexp⁻¹.

The solvers act on ``(q, ω) ∈ S³ × R³`` from the right, ``(q, ω)·(σ, δ) = (q ⊗ Exp(σ), ω + δ)``,
so the generator of q̇ = ½ q ⊗ [0, ω^B] is the body-frame ω itself (Celledoni, Marthinsen &
Owren, J. Comput. Phys. 257, 1040 (2014), §2). Everything is on components
(``spinax.ComponentState``'s layout).
"""

import math

import jax.numpy as jnp
from jaxtyping import Array

from .._components import Quat, Vec, cross, dot, exp, horner, multiply, series_or_closed, sincos


def translate(q: Quat, sigma: Vec) -> Quat:
    """Right translation ``q ⊗ Exp(σ)`` by the body-frame rotation vector ``σ``."""
    return multiply(q, exp(sigma))


# c(α) = Σ_{k>=1} |B_2k| α^(2k−2) / (2k)! (Bernoulli numbers B_2k): exact to float64 round-off
# for α² <= 1 (next term 1e-19 of c there).
_BERNOULLI = (
    1 / 6,
    1 / 30,
    1 / 42,
    1 / 30,
    5 / 66,
    691 / 2730,
    7 / 6,
    3617 / 510,
    43867 / 798,
    174611 / 330,
    854513 / 138,
)
_DEXPINV = tuple(b / math.factorial(2 * k + 2) for k, b in enumerate(_BERNOULLI))


def _dexpinv_closed(angle_sq: Array) -> tuple[Array]:
    half = jnp.sqrt(angle_sq) / 2
    sin, cos = sincos(half)
    return ((1 - half * cos / sin) / angle_sq,)


def _dexpinv_coefficient(angle_sq: Array) -> Array:
    """``c(α) = (1 − (α/2) cot(α/2)) / α²`` as a function of ``α²``: its Taylor series for
    ``α² <= 1``, where the closed form would also cancel near 0, the closed form beyond
    (``series_or_closed``)."""
    (c,) = series_or_closed(angle_sq, (horner(angle_sq, _DEXPINV),), _dexpinv_closed)
    return c


def dexpinv(sigma: Vec, v: Vec) -> Vec:
    """Inverse derivative of Exp for the right action: if ``q(t) = q₀ ⊗ Exp(σ(t))`` moves with
    body-frame angular velocity ``ω`` then ``σ̇ = dexpinv(σ, ω)``.

    ``dexp⁻¹_{−σ}(v) = v + ½ σ × v + c(|σ|) σ × (σ × v)`` on so(3) ≅ R³, exact for ``|σ| < 2π``
    (Iserles, Munthe-Kaas, Nørsett & Zanna, Acta Numerica 9, 215 (2000), §2.3, with the sign
    of the bracket terms for the right action).
    """
    sigma_x_v = cross(sigma, v)
    c = _dexpinv_coefficient(dot(sigma, sigma))
    twice = cross(sigma, sigma_x_v)
    return tuple(a + b / 2 + c * d for a, b, d in zip(v, sigma_x_v, twice, strict=True))

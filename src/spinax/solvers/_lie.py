"""The Lie-group pieces shared by the geometric solvers: right translation by Exp and dexp⁻¹.

The solvers act on ``(q, ω) ∈ S³ × R³`` from the right, ``(q, ω)·(σ, δ) = (q ⊗ Exp(σ), ω + δ)``,
so the generator of q̇ = ½ q ⊗ [0, ω^B] is the body-frame ω itself (Celledoni, Marthinsen &
Owren, J. Comput. Phys. 257, 1040 (2014), §2). Everything is on components
(``spinax.ComponentState``'s layout).
"""

import jax.numpy as jnp
from jaxtyping import Array

from .._components import Quat, Vec, cross, dot, exp, multiply, sincos


def translate(q: Quat, sigma: Vec) -> Quat:
    """Right translation ``q ⊗ Exp(σ)`` by the body-frame rotation vector ``σ``."""
    return multiply(q, exp(sigma))


def _dexpinv_coefficient(angle_sq: Array) -> Array:
    """``c(α) = (1 − (α/2) cot(α/2)) / α²`` as a function of ``α²``.

    Near 0 the closed form cancels, so the series ``1/12 + α²/720 + α⁴/30240`` is used for
    ``α² < 1e-3``, where the next term (``α⁶/1209600``) is below float64 round-off.
    """
    small = angle_sq < 1e-3
    safe = jnp.where(small, 1, angle_sq)
    half = jnp.sqrt(safe) / 2
    sin, cos = sincos(half)
    closed = (1 - half * cos / sin) / safe
    series = 1 / 12 + angle_sq / 720 + angle_sq**2 / 30240
    return jnp.where(small, series, closed)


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

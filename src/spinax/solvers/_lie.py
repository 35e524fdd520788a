"""The Lie-group pieces shared by the geometric solvers: right translation by Exp and dexp⁻¹.

The solvers act on ``(q, ω) ∈ S³ × R³`` from the right, ``(q, ω)·(σ, δ) = (q ⊗ Exp(σ), ω + δ)``,
so the generator of q̇ = ½ q ⊗ [0, ω^B] is the body-frame ω itself (Celledoni, Marthinsen &
Owren, J. Comput. Phys. 257, 1040 (2014), §2). Everything is on components
(``spinax.ComponentState``'s layout).
"""

import math

import jax.numpy as jnp
from jaxtyping import Array

from .._components import (
    Quat,
    Vec,
    cross,
    dot,
    exp,
    horner,
    multiply,
    scale,
    series_or_closed,
    sincos,
)


def translate(q: Quat, sigma: Vec) -> Quat:
    """Right translation ``q ⊗ Exp(σ)`` by the body-frame rotation vector ``σ`` (kept unit in
    float32, ``unit_in_float32``)."""
    return unit_in_float32(multiply(q, exp(sigma)))


def unit_in_float32(q: Quat) -> Quat:
    """``q`` pulled back to the unit sphere in float32, unchanged (bitwise) in float64.

    A product of unit quaternions is unit in exact arithmetic only: in float32 its rounding
    moved ``|q|`` by about 1e-8 per step, in one direction, so 10⁵ Lie-group steps left ``|q|``
    1.8e-3 from 1 (docs/float32.md). One Newton step for ``1/√s``, ``q ← q (3 − s)/2`` with
    ``s = q·q``, leaves an error of ``O((s − 1)²)``, below float32's eps while ``|s − 1|`` is
    below 1e-4 (a state that was unit a step before, or ``integrate``'s ``UNIT_TOLERANCE``):
    no square root, no division. In float64 the drift is 2²⁹ times smaller and the correction
    is left out, so float64 results do not change.
    """
    if q[0].dtype != jnp.float32:
        return q
    return scale((3 - dot(q, q)) / 2, q)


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

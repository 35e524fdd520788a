"""Jacobi elliptic functions and the complete integral K by the arithmetic-geometric mean.

Parameter convention of scipy and DLMF: ``m = k²`` (not the modulus k, not ``1 − m``).
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._args import float_arrays

# The AGM of (1, √(1 − m)) converges quadratically once started; 14 steps bring c_N/a_N below
# float64 round-off for every 1 − m >= 1e-300 (8 steps suffice for 1 − m >= 1e-12). A fixed
# count keeps the functions free of data-dependent loops.
AGM_STEPS = 14


def _agm(m: Float[Array, "*batch"], mc: Float[Array, "*batch"]) -> tuple[Array, Array]:
    """The AGM sequence ``(a_i, c_i)``, i = 1..N (stacked on a leading axis), from ``a_0 = 1``,
    ``b_0 = √mc``, ``mc = 1 − m``.

    ``c_i = (a_{i−1} − b_{i−1})/2`` is computed as ``c_{i−1}² / (4 a_i)`` (from
    ``a_{i−1}² − b_{i−1}² = 4 a_i c_i`` and ``c_{i−1}² = a_{i−1}² − b_{i−1}²``, ``c_0² = m``):
    no cancellation for small m and no ``√m``, so derivatives are finite at ``m = 0``.
    A ``lax.scan`` rather than an unrolled loop keeps compilation short.
    """

    def step(carry, _):
        a, b, c_sq = carry
        a_next = (a + b) / 2
        c = c_sq / (4 * a_next)
        return (a_next, jnp.sqrt(a * b), c * c), (a_next, c)

    _, (a, c) = jax.lax.scan(step, (jnp.ones_like(m), jnp.sqrt(mc), m), length=AGM_STEPS)
    return a, c


def ellipk(m: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch"]:
    """Complete elliptic integral of the first kind ``K(m) = ∫₀^{π/2} dθ/√(1 − m sin²θ)``.

    ``K(m) = π / (2 AGM(1, √(1 − m)))`` (DLMF 19.8.5), for ``m < 1``; ``K(1) = ∞``.

    Args:
        m: parameter ``m = k² <= 1``, any shape.

    Returns:
        ``K(m)``, same shape.
    """
    (m,) = float_arrays(m)
    below = m < 1
    m_safe = jnp.where(below, m, 0)
    a_n = _agm(m_safe, 1 - m_safe)[0][-1]
    return jnp.where(below, jnp.pi / (2 * a_n), jnp.where(m == 1, jnp.inf, jnp.nan))


def _sech(u: Float[Array, "*batch"]) -> Float[Array, "*batch"]:
    """``1/cosh u`` without overflow, with a finite derivative for every u."""
    decay = jnp.exp(-jnp.abs(u))
    return 2 * decay / (1 + decay * decay)


def ellipj(
    u: Float[ArrayLike, "*batch"], m: Float[ArrayLike, "*batch"]
) -> tuple[
    Float[Array, "*batch"], Float[Array, "*batch"], Float[Array, "*batch"], Float[Array, "*batch"]
]:
    """Jacobi elliptic functions ``sn, cn, dn`` and the amplitude ``am`` (as scipy's ellipj).

    Descending Landen transformation / AGM (DLMF 22.20(ii), as in Cephes ``ellpj``):
    ``φ_N = 2^N a_N u`` and ``φ_{i−1} = ½ (φ_i + arcsin(c_i sin φ_i / a_i))``, then
    ``am = φ_0``, ``sn = sin φ_0``, ``cn = cos φ_0`` and ``dn = √(1 − m + m cn²)`` (more accurate
    than Cephes' ``cos φ_0 / cos(φ_1 − φ_0)``, whose error reaches 4e-13 near ``m = 1``). The
    amplitude is continuous and increasing in u (``am(u + 2K) = am(u) + π``). At ``m = 1``:
    ``sn = tanh u``, ``cn = dn = sech u``, ``am = gd u`` (DLMF 22.5(ii)). NaN outside ``[0, 1]``.

    Args:
        u: argument, any shape broadcasting with ``m``.
        m: parameter ``m = k²`` in ``[0, 1]``.

    Returns:
        ``(sn, cn, dn, am)``, each of the broadcast shape.
    """
    u, m = float_arrays(u, m)
    return jacobi_with(landen(m, 1 - m), u)


def landen(m: Float[Array, "*batch"], mc: Float[Array, "*batch"]):
    """The AGM data of parameter m for ``jacobi_with``: computed once, used for many u.

    Takes ``mc = 1 − m`` too: callers that know it more accurately than ``1 − m`` (near the
    separatrix of a free rigid body, ``mc ≪ 1``) keep its digits.
    """
    at_one = mc == 0
    valid = (m >= 0) & (mc >= 0)
    bad = at_one | ~valid
    m_agm = jnp.where(bad, 0.5, m)
    mc_agm = jnp.where(bad, 0.5, mc)
    return at_one, valid, mc, m_agm, mc_agm, _agm(m_agm, mc_agm)


def _near_one(u: Float[Array, "*batch"], mc: Float[Array, "*batch"]):
    """``(sn, cn, dn, am)(u | 1 − mc)`` to first order in mc (DLMF 22.10.6–22.10.9, 22.16.iii)::

        sn = tanh u + (mc/4)(tanh u − u sech² u)
        cn = sech u − (mc/4)(sinh u − u sech u) tanh u
        dn = sech u + (mc/4)(sinh u + u sech u) tanh u
        am = gd u + (mc/4)(sinh u − u sech u)

    Used at mc = 0 exactly, where it equals the m = 1 values and carries their derivative with
    respect to mc (which the m = 1 formulas alone would drop). The first-order terms grow like
    e^u, as the true sensitivity does; |u| is capped at 350 inside them so that mc · term
    stays finite (0) in value.
    """
    sech = _sech(u)
    tanh = jnp.tanh(u)
    capped = jnp.clip(u, -350, 350)
    sinh = jnp.sinh(capped)
    u_sech = capped * _sech(capped)
    quarter = mc / 4
    return (
        tanh + quarter * (tanh - u_sech * _sech(capped)),
        sech - quarter * (sinh - u_sech) * tanh,
        sech + quarter * (sinh + u_sech) * tanh,
        2 * jnp.arctan(jnp.tanh(u / 2)) + quarter * (sinh - u_sech),
    )


def jacobi_with(landen_data, u: Float[Array, "*batch"]) -> tuple[Array, Array, Array, Array]:
    """``(sn, cn, dn, am)(u | m)`` from ``landen(m, mc)``; u broadcasts with m."""
    at_one, valid, mc, m_agm, mc_agm, (a, c) = landen_data

    def step(phi, ac):
        a_i, c_i = ac
        return (phi + jnp.arcsin(c_i * jnp.sin(phi) / a_i)) / 2, None

    phi, _ = jax.lax.scan(step, 2.0**AGM_STEPS * a[-1] * u, (a, c), reverse=True)
    sn, cn = jnp.sin(phi), jnp.cos(phi)
    # 1 − m sn² written as (1 − m) + m cn²: no cancellation where sn² → 1 and m → 1.
    dn = jnp.sqrt(mc_agm + m_agm * cn * cn)
    near_one = _near_one(u, jnp.where(at_one, mc, 0))
    values = (
        jnp.where(at_one, one, elliptic)
        for one, elliptic in zip(near_one, (sn, cn, dn, phi), strict=True)
    )
    return tuple(jnp.where(valid, f, jnp.nan) for f in values)


def jacobi_shifted(
    landen_data,
    complementary_modulus: Float[Array, "*batch"],
    p: Float[Array, "*batch"],
    r: Float[Array, "*batch"],
) -> tuple[Array, Array, Array, Array, Array]:
    """``(sn, cn, dn, am)(u | m)`` at ``u = p K + r`` (p integer-valued, ``|r| <= K/2``).

    The functions are evaluated at r and moved by p quarter periods (DLMF 22.4.3):
    ``sn(u + 2K) = −sn u``, ``cn(u + 2K) = −cn u``, and for odd p
    ``sn(K + r) = cd r``, ``cn(K + r) = −k' sd r``, ``dn(K + r) = k' nd r``,
    ``am(K + r) = π/2 + arctan(k' sn r / cn r)``, with ``k' = √(1 − m)``. Near an odd multiple
    of K (where cn and, for m → 1, dn are small) they keep their relative accuracy, which the
    descending Landen transformation at u itself loses: its amplitude's absolute error
    becomes the small functions' whole error (Fukushima, "Precise and fast computation of
    Jacobian elliptic functions by conditional duplication", Numer. Math. 123, 585 (2013),
    uses the same complementary argument).

    Args:
        landen_data: ``landen(m, 1 − m)``.
        complementary_modulus: ``k' = √(1 − m)``.
        p, r: the argument's quarter periods and remainder.

    Returns:
        ``(sn, cn, dn, am, j)`` at u; am is continuous and increasing in u, and j is the integer
        nearest am/π, decided from (p, r) rather than from am (which rounds to exactly π/2 when
        ``k' sn r`` is below its last digit, and the side matters for Π near m = 1).
    """
    sn, cn, dn, am = jacobi_with(landen_data, r)
    half = jnp.floor(p / 2)
    odd = p - 2 * half != 0
    sign = jnp.where(half % 2 == 0, 1.0, -1.0).astype(r.dtype)
    nearest = half + jnp.where(odd & (sn > 0), 1, 0)  # past the odd quarter: sn r > 0
    kc = complementary_modulus
    dn_safe = jnp.where(odd, dn, 1)
    shifted = (
        cn / dn_safe,
        -kc * sn / dn_safe,
        kc / dn_safe,
        jnp.pi / 2 + jnp.arctan2(kc * sn, cn),
    )
    sn, cn, dn, am = (jnp.where(odd, s, f) for s, f in zip(shifted, (sn, cn, dn, am), strict=True))
    return sign * sn, sign * cn, dn, am + half * jnp.pi, nearest

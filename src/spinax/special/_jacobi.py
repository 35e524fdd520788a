"""Jacobi elliptic functions and the complete integral K by the arithmetic-geometric mean.

Parameter convention of scipy and DLMF: ``m = k²`` (not the modulus k, not ``1 − m``).
"""

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._args import float_arrays
from ._carlson import rf_and_rj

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

    ``K(m) = π / (2 AGM(1, √(1 − m)))`` (DLMF 19.8.5), for ``m < 1``; ``K(1) = ∞``. Its
    derivative is ``dK/dm = R_D(0, 1, 1 − m)/6`` (``∂F/∂m`` of ``_am_by_m`` at φ = π/2), not
    the AGM's.

    Args:
        m: parameter ``m = k² <= 1``, any shape.

    Returns:
        ``K(m)``, same shape.
    """
    return _ellipk(*float_arrays(m))


@jax.custom_jvp
def _ellipk(m: Float[Array, "*batch"]) -> Float[Array, "*batch"]:
    below = m < 1
    m_safe = jnp.where(below, m, 0)
    a_n = _agm(m_safe, 1 - m_safe)[0][-1]
    return jnp.where(below, jnp.pi / (2 * a_n), jnp.where(m == 1, jnp.inf, jnp.nan))


@_ellipk.defjvp
def _ellipk_jvp(primals, tangents):
    (m,), (dm,) = primals, tangents
    k = _ellipk(m)
    mc = 1 - m
    below = mc > 0
    slope = _rd(jnp.zeros_like(m), jnp.ones_like(m), jnp.where(below, mc, 1)) / 6
    return k, jnp.where(below, slope, jnp.where(m == 1, jnp.inf, jnp.nan)) * dm


def _rd(x: Float[Array, "*batch"], y: Float[Array, "*batch"], z: Float[Array, "*batch"]):
    """Carlson's ``R_D(x, y, z) = R_J(x, y, z, z)``."""
    return rf_and_rj(x, y, z, z)[1]


def _am_by_m(sn, cn, dn, am, m, mc):
    """``∂am(u|m)/∂m`` at fixed u, from the functions' values: ``−dn ∂F(φ|m)/∂m`` at φ = am u,
    with ``∂F/∂m = ∫₀^φ sin²θ/(2Δ³) dθ = (1/6) sin³φ R_D(cos²φ, 1, Δ²)`` for ``|φ| <= π/2``
    (differentiate ``F = sin φ R_F(cos²φ, Δ², 1)`` in its second argument, DLMF 19.25.5 and
    19.18.1; ``Δ² = 1 − m sin²φ``), continued by ``+ 2j dK/dm = 2j R_D(0, 1, 1 − m)/6`` for
    ``φ = φ' + jπ`` (DLMF 19.2.10). No cancellation at m → 0 or m → 1 (the Legendre form
    ``(E − (1 − m) F)/(2m(1 − m))`` cancels at both), finite on the separatrix m = 1.
    """
    j = jnp.round(am / jnp.pi)
    sign = jnp.where(j % 2 == 0, 1.0, -1.0).astype(sn.dtype)
    dn_sq = dn * dn
    defined = dn_sq > 0  # dn underflows for m = 1 and |u| > 354: no derivative there
    ones = jnp.ones_like(sn)
    periodic = j != 0
    rd = _rd(
        jnp.stack([cn * cn, jnp.zeros_like(cn)]),
        jnp.stack([ones, ones]),
        jnp.stack([jnp.where(defined, dn_sq, 1), jnp.where(periodic & (mc > 0), mc, 1)]),
    )
    slope = sign * sn * sn * sn * rd[0] + 2 * jnp.where(periodic, j * rd[1], 0)
    return jnp.where(defined, -dn * slope / 6, 0)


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


class Landen(NamedTuple):
    """The AGM data of parameter m (``landen``): m, ``mc = 1 − m`` and the AGM sequence of a
    valid stand-in (``(a_i, c_i)`` of ``_agm``, no derivative: ``jacobi_with`` has its own)."""

    m: Array
    mc: Array
    a: Array
    c: Array


def _stand_in(m: Float[Array, "*batch"], mc: Float[Array, "*batch"]):
    """``(at_one, valid, m, mc)`` with (m, mc) replaced by (½, ½) at m = 1 and outside [0, 1]."""
    at_one = mc == 0
    valid = (m >= 0) & (mc >= 0)
    bad = at_one | ~valid
    return at_one, valid, jnp.where(bad, 0.5, m), jnp.where(bad, 0.5, mc)


def landen(m: Float[Array, "*batch"], mc: Float[Array, "*batch"]) -> Landen:
    """The AGM data of parameter m for ``jacobi_with``: computed once, used for many u.

    Takes ``mc = 1 − m`` too: callers that know it more accurately than ``1 − m`` (near the
    separatrix of a free rigid body, ``mc ≪ 1``) keep its digits. The AGM is not
    differentiated (``jacobi_with``'s derivatives are analytic).
    """
    _, _, m_agm, mc_agm = _stand_in(m, mc)
    sg = jax.lax.stop_gradient
    return Landen(m, mc, *_agm(sg(m_agm), sg(mc_agm)))


def _at_one(u: Float[Array, "*batch"]):
    """``(sn, cn, dn, am)(u | 1) = (tanh u, sech u, sech u, gd u)`` (DLMF 22.5(ii))."""
    sech = _sech(u)
    return jnp.tanh(u), sech, sech, 2 * jnp.arctan(jnp.tanh(u / 2))


def jacobi_with(
    landen_data: Landen, u: Float[Array, "*batch"]
) -> tuple[Array, Array, Array, Array]:
    """``(sn, cn, dn, am)(u | m)`` from ``landen(m, mc)``; u broadcasts with m.

    Derivatives (``jax.custom_jvp``) are analytic rather than those of the Landen and AGM
    iterations, whose derivatives in m lose ``ε/(1 − m)`` relative (all digits on a free
    body's separatrix, where 1 − m is a rounding error) and which reverse mode would
    otherwise transpose: ``∂am/∂u = dn``, ``∂am/∂m`` from ``_am_by_m``, and
    ``sn' = cn am'``, ``cn' = −sn am'``, ``dn' = −(sn² dm + 2m sn cn dam)/(2 dn)`` (from
    ``dn² = 1 − m sn²``; DLMF 22.13.1–3 for u). The tangent of m is that of m where m < ½ and
    minus that of mc elsewhere (the one given accurately; ``1 − m = mc`` is the caller's promise).
    """
    u, m, mc = jnp.broadcast_arrays(u, landen_data.m, landen_data.mc)
    return _jacobi(u, m, mc, landen_data.a, landen_data.c)


@jax.custom_jvp
def _jacobi(u, m, mc, a, c):
    at_one, valid, m_agm, mc_agm = _stand_in(m, mc)

    def step(phi, ac):
        a_i, c_i = ac
        return (phi + jnp.arcsin(c_i * jnp.sin(phi) / a_i)) / 2, None

    phi, _ = jax.lax.scan(step, 2.0**AGM_STEPS * a[-1] * u, (a, c), reverse=True)
    sn, cn = jnp.sin(phi), jnp.cos(phi)
    # 1 − m sn² written as (1 − m) + m cn²: no cancellation where sn² → 1 and m → 1.
    dn = jnp.sqrt(mc_agm + m_agm * cn * cn)
    values = (
        jnp.where(at_one, one, elliptic)
        for one, elliptic in zip(_at_one(u), (sn, cn, dn, phi), strict=True)
    )
    return tuple(jnp.where(valid, f, jnp.nan) for f in values)


@_jacobi.defjvp
def _jacobi_jvp(primals, tangents):
    _, m, mc, _, _ = primals
    du, dm, dmc, _, _ = tangents
    sn, cn, dn, am = out = _jacobi(*primals)
    dm = jnp.where(m < 0.5, dm, -dmc)
    slope = _am_by_m(sn, cn, dn, am, m, mc)
    d_am = dn * du + slope * dm
    dn_safe = jnp.where(dn > 0, dn, 1)
    d_dn = -m * sn * cn * du - (sn * sn + 2 * m * sn * cn * slope) / (2 * dn_safe) * dm
    return out, (cn * d_am, -sn * d_am, d_dn, d_am)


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

"""Exact torque-free motion of a rigid body: Jacobi elliptic functions and Legendre's Π.

Body angular momentum ``m = I ω`` in a principal frame obeys ``ṁ = m × ω``; |m| = G and the
energy 2T = m·ω are conserved. Labelling the axes (by a proper signed permutation, the
"Jacobi frame") so that axis 3 is the extremal axis about which m circulates and axis 2 is the
intermediate one, the solution is (Celledoni, Fassò, Säfström & Zanna, SIAM J. Sci. Comput.
30(4), 2084 (2008), §2, with the corrections of P. Leroy's note in Principia's
``documentation/Celledoni.tex``; derivation re-checked here)::

    m(t) = (A1 cn u, A2 sn u, A3 dn u),   u = λ t + u0,   parameter k² (= 1 − mc)
    Δj = G² − 2T Ij (cancellation-free: Δ1 = m2² I21/I2 + m3² I31/I3, ...), Ijh = Ij − Ih
    A1² = I1 Δ3/I13,  A2² = I2 Δ3/I23,  A3² = I3 Δ1/I31,  k² = Δ3 I21/(I23 Δ1),
    mc = I31 Δ2/(I32 Δ1),  λ = sgn(A1 A3 I31) √(Δ1 I32/(I1 I2 I3)),  u0 = F(φ0|k²)

with A2 > 0, sgn A1 = sgn m1(0) (so the initial amplitude ``φ0 = atan2(m2/A2, m1/A1)`` lies in
[−π/2, π/2], which keeps the separatrix k² = 1 finite) and sgn A3 = sgn m3(0). Axis 3 is the
largest moment when Δ2 >= 0 (below the separatrix) and the smallest when Δ2 < 0.

The orientation follows from the conservation of L^G = q m q*: with ``p(m)`` the shortest
rotation taking m/G onto ``e = sgn(m3) e3`` (``p = (G + m·e, m × e)/|·|``) and ``r_e(ψ)`` the
rotation by ψ about e, ``q(t) = q0 ⊗ p(m(0))* ⊗ r_e(ψ(t)) ⊗ p(m(t))`` where
``ψ̇ = G/I3 − (Δ3/(G I3)) / (1 + |m3|/G)``. Integrating (with β = |A3|/G and
``1 − n = I2 I31/(I1 I32)``, n = I3 I21/(I1 I23) <= 0)::

    ψ(t) = (G/I3) t + (G I31/(λ I1 I3)) [Φ(u) − Φ(u0)],
    Φ(u) = Π(n; am u | k²) − (β/√(1−n)) arctan(√(1−n) tan(am u)),

the arctangent taken continuously in am u, and Π continued quasi-periodically.

Degenerate bodies need no special formula: a symmetric top has k² = 0 exactly (sn = sin, dn = 1,
Π = φ: uniform precession), on either side of its symmetry axis. Only steady rotations (a
sphere, ω along a principal axis or in the plane of two equal moments, ω = 0) take the branch
``q(t) = q0 ⊗ exp(ω t/2)`` of ``_steady``, whose derivatives are those of the true flow (the
variational equations about it); within ``NEAR_AXIS`` of a principal axis the closed form keeps
the value and the steady rotation about the axis gives the derivatives.

Short arcs. Where the body-frame motion is slow (λ → 0: next to a plane of equal moments,
next to a sphere) the coefficient G I31/(λ I1 I3) is huge and Φ(u) − Φ(u0) tiny, and forming
u = u0 + v (v = λ t) rounds away v's digits: 3e-4 rad lost at 1e-12 from a top's plane of equal
moments. For ``|v| a max(1, |n|/(β(1 + |n|))) <= 1`` (a = √(1 − n)) u is never formed: with
``(s, c, d)`` the Jacobi functions at u0, v and u0 + v (indices 0, v, 1), the functions at
u0 + v follow from the addition theorems (DLMF 22.8.1–3, D = 1 − k² s0² sv²), and::

    Φ(u0 + v) − Φ(u0) = Π(n; am v) + (β/a) [atan2(a n s0 sv s1, β Q) − atan2(a sin Δ, C)]
    C = c1 c0 + a² s1 s0,   Q = 1 − n s1² + n s0 sv c1 d1,
    sin Δ = [s0 c0 cv (dv − 1) + sv d0 (c0² + s0² dv)] / D

(Δ = am(u0 + v) − am u0; the first arctangent is Π's addition theorem, cf. DLMF 19.11.4, in
arctangent form with its δ = (1 − n)(1 − k²/n) = a²/β², derived here; the second is
arctan(a tan φ1) − arctan(a tan φ0) as one angle). The bound keeps both angles within 1 rad,
on the principal branch; beyond it the difference of the two Φ loses at most about
ε |Φ(u0)| G I31/(λ I1 I3), within a few times the input-rounding floor ε |ω| t. On the arc
everything is written in products that stay finite and smooth as moments become equal (k², n
and λ alone have derivatives up to ~1e25 there, which the closed form's autodiff would have
to cancel): with ``S = sn(λt)/λ`` (its Maclaurin series in t for |λt| <= 0.03),
``cn v = √(1 − λ² S²)``, ``dn v = √(1 − k²λ² S²)`` and the Euler coefficients
``e = (I32/(I2 I3), I31/(I1 I3), I21/(I1 I2))`` (ṁ = (−e1 m2 m3, e2 m3 m1, −e3 m1 m2))::

    m1(t) = (m1 cn v − e1 m2 m3 S dn v)/D,   m2(t) = (m2 cn v dn v + e2 m1 m3 S)/D,
    m3(t) = (m3 dn v − e3 m1 m2 S cn v)/D,   D = 1 − e1 e3 m2² S²

(m without argument at t = 0), λ² = Δ1 I32/(I1 I2 I3), k²λ² = −Δ3 I21/(I1 I2 I3),
nλ² = −I21 Δ1/(I1² I2), k²/n = Δ3 I1/(Δ1 I3), and both arctangents as (y/x) atanc(ρ y/x)
with ρ = aλ/β = sgn(λ) G |I31|/(I1 I3).

Series arcs. Where also the arguments of Π/λ's Carlson integrals, ``1 − λ²S²``,
``1 − k²λ²S²``, 1 and ``1 − nλ²S²``, lie within ``CLOSE_SPREAD`` of 1, two duplications finish
them. Every body of a splitting step is on such an arc (|λh| ≲ 1e-2), and a batch entirely on
them skips, by one ``lax.cond``, what only the long branch needs: a Carlson run on three
arguments per body, the AGM and the Jacobi functions (ExactFreeSplitting's step ~5× cheaper).
Next to equal moments b, c (|n| >= SLOW_N: λ → 0, a → ∞) a series arc stays short past the
principal bound; its arctangents may then cross their branch cuts, which moves ψ by a multiple
of π, and the multiple comes from Simpson's rule on ψ̇ (``_precession``). That keeps such bodies
off the reduced-amplitude formulas, whose moment derivatives lose ~2e-17 over the moments'
relative gap, while |λt| <= SERIES_ARC (t <= 4e4 for moments 1e-12 apart and |ω| ≈ 1).

Accuracy wherever ω lies: the Jacobi functions are evaluated at ``u = p K + r`` with |r| <= K/2
(``jacobi_shifted``), and the initial point from the components of m rather than from φ0, so
that cn and dn keep their relative digits next to the intermediate axis (where k² → 1 and the
closed form would otherwise lose all of them, e.g. 1.3 rad at 1e-16 off the axis). On and
next to the separatrix (mc = 0, or a rounding error such as 2.8e-16) the Jacobi functions'
derivatives in k² are analytic (``spinax.special._jacobi``), finite at mc = 0, so the
derivatives across it are right.
"""

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import quaternion
from .._math import cross, safe_norm
from .._shapes import as_inexact, broadcast_batch, check_last_axis
from ..special._jacobi import jacobi_shifted, landen
from ..special._legendre import legendre_reduced, legendre_scaled, moved_characteristic, periods
from ..special._partials import per_element_jvp
from ._steady import steady_motion

Scalar = Float[Array, "*batch"]

# Relative distance |m_⊥|/|m| from a principal axis below which derivatives are the steady
# rotation's: their error O(δ) and the closed form's own, O(1e-16/δ), cross near 1e-8.
NEAR_AXIS = 1e-8
# Short arcs with |λt| <= SERIES_ARC take sn(λt)/λ from its series; where also the Carlson
# arguments of Π/λ lie within CLOSE_SPREAD of 1, CLOSE_STEPS duplications leave the Taylor
# series' error below (1.6e-2/16)⁶ ≈ 1e-18 (rf_and_rj).
SERIES_ARC = 0.03
CLOSE_SPREAD = 1.6e-2
CLOSE_STEPS = 2
# Next to equal moments b, c (|n| >= SLOW_N, λ → 0) series arcs stay short past the bound
# that keeps the arctangents principal (their branch from Simpson's rule, _precession).
SLOW_N = 1e4


def _sqrt(x: Scalar) -> Scalar:
    """√max(x, 0) with a finite (zero) derivative at 0 (amplitudes of steady rotations)."""
    positive = x > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, x, 1)), 0)


def _sign(x: Scalar) -> Scalar:
    """±1 with +1 at 0 (a sign choice, not a derivative)."""
    return jnp.where(x < 0, -1.0, 1.0).astype(x.dtype)


def _align(m: Float[Array, "*batch 3"], e: Float[Array, "*batch 3"], G: Scalar):
    """The shortest rotation taking m/|m| onto the unit vector e: ``(G + m·e, m × e)`` normalised.

    m·e >= 0 in every use, so the norm ``√(2G(G + m·e))`` vanishes only at m = 0 (identity).
    """
    w = G + jnp.sum(m * e, axis=-1)
    unnormalised = jnp.concatenate([w[..., None], cross(m, e)], axis=-1)
    norm = safe_norm(unnormalised)
    nonzero = norm > 0
    identity = quaternion.identity(norm.shape, norm.dtype)
    return jnp.where(
        nonzero[..., None], unnormalised / jnp.where(nonzero, norm, 1)[..., None], identity
    )


def _about(
    e: Float[Array, "*batch 3"], angle: Float[Array, "*batch 1"]
) -> Float[Array, "*batch 4"]:
    """Rotation by ``angle`` about the unit vector e: ``(cos(angle/2), sin(angle/2) e)``."""
    half = angle / 2
    return jnp.concatenate([jnp.cos(half), jnp.sin(half) * e], axis=-1)


def _apply(S: Float[Array, "*batch 3 3"], v: Float[Array, "*batch 3"]) -> Float[Array, "*batch 3"]:
    """``S v`` over the last axes (a 3×3 product written out: no batched matmul needed)."""
    return jnp.sum(S * v[..., None, :], axis=-1)


def _jacobi_frame(moments: Float[Array, "*batch 3"], m: Float[Array, "*batch 3"]):
    """The signed permutation S (a rotation) with ``m^J = S m``: Jacobi axes ``(a, b, c)``.

    ``a, b, c`` sort the moments so that b is intermediate and c is the axis m circulates
    about (largest moment if Δ2 >= 0, smallest otherwise); the first row's sign makes
    ``det S = +1``, so ṁ = m × ω keeps its form. Built from comparisons (the rank of each
    moment, ties broken by index) rather than a sort and gathers, which compile slowly.
    """
    below = moments[..., None, :] < moments[..., :, None]  # [i, j]: I_j < I_i
    earlier = jnp.broadcast_to(jnp.tril(jnp.ones((3, 3), dtype=bool), k=-1), below.shape)
    tie = (moments[..., None, :] == moments[..., :, None]) & earlier
    rank = jnp.sum(below | tie, axis=-1)  # position of moment i in ascending order
    positions = jnp.broadcast_to(jnp.arange(3)[:, None], below.shape)
    ascending = (rank[..., None, :] == positions).astype(m.dtype)  # [r, i]
    low, mid, high = (_apply(ascending, moments)[..., i] for i in range(3))
    m_low, _, m_high = (_apply(ascending, m)[..., i] for i in range(3))
    delta_mid = m_high**2 * (high - mid) / high + m_low**2 * (low - mid) / low
    S = jnp.where((delta_mid >= 0)[..., None, None], ascending, ascending[..., ::-1, :])
    det = jnp.sum(S[..., 0, :] * cross(S[..., 1, :], S[..., 2, :]), axis=-1)
    return S * jnp.stack([det, jnp.ones_like(det), jnp.ones_like(det)], axis=-1)[..., :, None]


def _deltas(moments: Float[Array, "*batch 3"], m: Float[Array, "*batch 3"]):
    """``Δj = G² − 2T Ij`` as sums of same-signed terms: ``Δ1 = m2² I21/I2 + m3² I31/I3``, ..."""
    I1, I2, I3 = moments[..., 0], moments[..., 1], moments[..., 2]
    m1, m2, m3 = m[..., 0], m[..., 1], m[..., 2]
    I21, I31, I32 = I2 - I1, I3 - I1, I3 - I2
    d1 = m2**2 * I21 / I2 + m3**2 * I31 / I3
    d2 = m3**2 * I32 / I3 - m1**2 * I21 / I1
    d3 = -(m1**2) * I31 / I1 - m2**2 * I32 / I2
    return d1, d2, d3


class _Elliptic:
    """Per-body constants of the elliptic solution in the Jacobi frame (module docstring)."""

    def __init__(self, moments: Float[Array, "*batch 3"], m: Float[Array, "*batch 3"]):
        I1, I2, I3 = moments[..., 0], moments[..., 1], moments[..., 2]
        m1, m2, m3 = m[..., 0], m[..., 1], m[..., 2]
        I21, I31, I32 = I2 - I1, I3 - I1, I3 - I2
        d1, d2, d3 = _deltas(moments, m)
        self.G = G = safe_norm(m)
        self.a1 = _sign(m1) * _sqrt(-I1 * d3 / I31)
        self.a2 = _sqrt(-I2 * d3 / I32)
        self.a3 = _sign(m3) * _sqrt(I3 * d1 / I31)
        # A top (I21 = 0): k² = I21 · (−Δ3/(I32 Δ1)) and mc ≡ 1 need no derivative through the
        # denominator (whose square underflows in float32 next to the plane of equal moments).
        denominator = I32 * d1
        denominator = jnp.where(I21 == 0, jax.lax.stop_gradient(denominator), denominator)
        k2 = -d3 * I21 / denominator
        mc = I31 * d2 / denominator
        # Each of k² and 1 − k² is accurate where it is small; take the other by subtraction.
        self.k2 = jnp.where(k2 < 0.5, k2, 1 - mc)
        self.mc = jnp.where(k2 < 0.5, 1 - k2, mc)
        self.lam = _sign(m1) * _sign(m3) * _sign(I31) * _sqrt(d1 * I32 / (I1 * I2 * I3))
        # The short arc's constants, as products that keep their derivatives where k², n and λ
        # alone do not (module docstring): λ², k²λ², nλ², n' = k²/n, the Euler coefficients.
        self.m0 = m1, m2, m3
        self.lam_sq = d1 * I32 / (I1 * I2 * I3)
        self.k2_lam_sq = -d3 * I21 / (I1 * I2 * I3)
        self.n_lam_sq = -I21 * d1 / (I1 * I1 * I2)
        # k²/n, used where n < −1 (legendre_scaled); 0 for |n| < 1/2 (no derivative through Δ1).
        moved = 2 * I3 * jnp.abs(I21) > I1 * jnp.abs(I32)
        self.n_moved = jnp.where(moved, d3 * I1 / (jnp.where(moved, d1, 1) * I3), 0)
        self.euler = I32 / (I2 * I3), I31 / (I1 * I3), I21 / (I1 * I2)
        # n sn0²/m2² = I3 I21/(I1 I2 Δ3) and its inverse (the one to use where it is large).
        self.g = I3 * I21 / (I1 * I2 * d3)
        self.g_inverse = I1 * I2 * d3 / (I3 * jnp.where(I21 == 0, 1, I21))
        self.c_inverse = I1 * d3 / I31  # −m1²/cn0²
        self.n = I3 * I21 / (I1 * (I2 - I3))
        self.root_1mn = jnp.sqrt(I2 * I31 / (I1 * I32))
        self.beta = jnp.abs(self.a3) / G
        self.rate = G / I3
        self.d3 = d3
        self.coefficient = G * I31 / (self.lam * I1 * I3)
        n_abs = jnp.abs(self.n)
        # The principal bound: |v| a max(β (1 + |n|), |n|) <= β (1 + |n|) (module docstring).
        self.short_scale = self.root_1mn * jnp.maximum(self.beta * (1 + n_abs), n_abs)
        self.short_limit = self.beta * (1 + n_abs)
        # The characteristic that Π/λ's R_J sees on a short arc.
        self.characteristic = moved_characteristic(self.lam_sq, self.n_lam_sq, self.n_moved)[1]

    def _long_arc_constants(self):
        """What only the reduced-amplitude branch needs: the AGM data, the complete integrals,
        the initial point ``u0 = p0 K + r0`` and the phase ``Φ(u0)``.

        One Carlson run gives F(φ0) and Π(n; φ0) (|φ0| <= π/2, no continuation), the complete
        K and Π(n|k²) for the continuation, and F(χ0) at the complementary amplitude
        (tan χ0 = cn0/(k' sn0): F(φ0) = sgn(φ0) (K − F(χ0)), DLMF 19.7.8) — stand-ins where
        mc = 0 (the separatrix: K = ∞, and am u never leaves (−π/2, π/2)). The initial point
        comes from the components, not from its amplitude φ0 = atan2(sn0, cn0), whose cosine
        loses its relative digits near ±π/2, next to the intermediate axis.
        """
        m1, m2, _ = self.m0
        x, y = jnp.abs(m1) * self.a2, m2 * jnp.abs(self.a1)
        polar = (x == 0) & (y == 0)  # rotation about axis 3, where φ0 = 0
        h = jnp.hypot(jnp.where(polar, 1, x), y)  # scaled: x², y² may underflow in float32
        sn0, cn0 = jnp.where(polar, 0, y / h), jnp.where(polar, 1, x / h)
        dn0 = jnp.sqrt(self.mc + self.k2 * cn0 * cn0)
        finite = self.mc > 0
        ones, zeros = jnp.ones_like(sn0), jnp.zeros_like(sn0)
        k2, mc = jnp.where(finite, self.k2, 0), jnp.where(finite, self.mc, 1)
        dn0_safe = jnp.where(finite, dn0, 1)
        f, pi = legendre_reduced(
            jnp.stack([self.n, self.n, self.n]),
            jnp.stack([sn0, ones, jnp.where(finite, cn0 / dn0_safe, 0)]),
            jnp.stack([cn0 * cn0, zeros, mc * sn0 * sn0 / (dn0_safe * dn0_safe)]),
            jnp.stack([self.k2, k2, k2]),
            jnp.stack([self.mc, mc, mc]),
        )
        # u0 = p0 K + r0 with the smaller remainder (the shifted Jacobi functions need |r| small).
        shift = finite & (f[2] < jnp.abs(f[0]))
        side = _sign(sn0)
        return _LongArc(
            landen=landen(self.k2, self.mc),
            finite=finite,
            quarter=f[1],
            pi_complete=pi[1],
            p0=jnp.where(shift, side, 0),
            r0=jnp.where(shift, -side * f[2], f[0]),
            phase0=pi[0] - self._arctan(sn0, cn0, jnp.arctan2(sn0, cn0)),
        )

    def _arctan(self, sn, cn, am):
        """``(β/a) arctan(a tan φ)``, continuous in φ = am:
        ``φ + atan((a − 1) sin φ cos φ / (cos²φ + a sin²φ))`` (the denominator stays > 0)."""
        a = self.root_1mn
        return self.beta / a * (am + jnp.arctan((a - 1) * sn * cn / (cn * cn + a * sn * sn)))

    def _squares(self, S):
        """``(cn² v, dn² v) = (1 − λ² S², 1 − k²λ² S²)`` from ``S = sn(λt)/λ``."""
        S_sq = S * S
        return 1 - self.lam_sq * S_sq, 1 - self.k2_lam_sq * S_sq

    def _m_on_arc(self, S):
        """``m^J(t)`` on a short arc from ``S = sn(λt)/λ`` (the addition theorems, module
        docstring), with ``cn v``, ``dn v`` and the denominator D."""
        m1, m2, m3 = self.m0
        e1, e2, e3 = self.euler
        cv, dv = (jnp.sqrt(x) for x in self._squares(S))
        D = 1 - e1 * e3 * m2 * m2 * (S * S)
        m = (
            (m1 * cv - e1 * m2 * m3 * S * dv) / D,
            (m2 * cv * dv + e2 * m1 * m3 * S) / D,
            (m3 * dv - e3 * m1 * m2 * S * cv) / D,
        )
        return m, cv, dv, D

    def _short_arc(self, S):
        """On a short arc (module docstring), from ``S = sn(λt)/λ``: ``m^J(t)`` and
        ``(Φ(u0 + v) − Φ(u0))/λ`` less its ``Π(n; am v)/λ``."""
        m1, m2, m3 = self.m0
        e1, e2, e3 = self.euler
        m, cv, dv, D = self._m_on_arc(S)
        S_sq = S * S
        rho = _sign(self.lam) * self.G * jnp.abs(e2)  # a λ / β
        # Π's angle: Y/Q scaled by 1/g where g is large (else 1 − g q cancels in the gradient).
        y, q = m2 * m[1] * S, m[1] * m[1] - e2 * m2 * S * m[0] * m[2]
        large = jnp.abs(self.g) * self.G**2 > 1
        Y = jnp.where(large, y, self.g * y)
        Q = jnp.where(large, self.g_inverse - q, 1 - self.g * q)
        # The amplitude's angle, Z/C (C = −(m1(t) m1 + m2(t) m2)/c_inverse).
        relax = 1 - e1 * e3 * m2 * m2 * S_sq / (1 + dv)
        Z = _sign(m3) / self.G * (m3 * S * relax - e3 * m1 * m2 * cv * S_sq / (1 + dv)) / D
        Z_over_C = -Z * self.c_inverse / (m[0] * m1 + m[1] * m2)
        turn = Z_over_C * _atanc(rho * Z_over_C)
        return jnp.stack(m, axis=-1), Y / Q * _atanc(rho * Y / Q) - turn

    def _arc_arguments(self, S):
        """Π/λ's arguments on a short arc: ``σ = sn v/λ = S``, ``cn² v``, ``dn² v``."""
        return S, *self._squares(S)

    def _long_branch(self, t: Scalar, short: Scalar, series: Scalar, S_series: Scalar):
        """What needs the long branch's constants: ``S = sn v/λ`` from the Jacobi functions
        on short arcs off the series, ``Π(n; am v)/λ`` on short arcs (the full duplication),
        and ``(m^J(t), ψ(t))`` by the reduced amplitude ``u = p K + r`` with Π continued
        quasi-periodically (one Carlson run serves both)."""
        c = self._long_arc_constants()
        v = self.lam * t
        w = c.r0 + v
        quarters = jnp.where(c.finite, jnp.round(w / jnp.where(c.finite, c.quarter, 1)), 0)
        r = w - quarters * jnp.where(c.finite, c.quarter, 0)
        sn, cn, dn, am, j = jacobi_shifted(
            c.landen, _sqrt(self.mc), jnp.where(short, 0, c.p0 + quarters), jnp.where(short, v, r)
        )
        S_jacobi = jnp.where(series | ~short, 0, sn) / jnp.where(series, 1, self.lam)
        sigma, c_sq, y = self._arc_arguments(jnp.where(series, S_series, S_jacobi))
        _, pi = legendre_scaled(
            jnp.where(short, sigma, jnp.where(j % 2 == 0, sn, -sn)),
            jnp.where(short, c_sq, cn * cn),
            jnp.where(short, y, self.mc + self.k2 * cn * cn),
            jnp.where(short, self.lam_sq, 1),
            jnp.where(short, self.n_lam_sq, self.n),
            self.n_moved,
        )
        phase = pi + periods(j, c.pi_complete) - self._arctan(sn, cn, am) - c.phase0
        m = jnp.stack([self.a1 * cn, self.a2 * sn, self.a3 * dn], axis=-1)
        return S_jacobi, pi, m, self.rate * t + self.coefficient * phase

    def arcs(self, t: Scalar) -> tuple[Scalar, Scalar, Scalar, Scalar]:
        """Per body: within the bound that keeps the short arc's arctangents on their principal
        branch; on a short arc (that, or a series arc next to equal moments b, c); also
        ``|λt| <= SERIES_ARC``; also Carlson arguments of Π/λ within ``CLOSE_SPREAD`` of 1
        (no long branch needed: ``S² <= t²``)."""
        v = jnp.abs(self.lam * t)
        principal = v * self.short_scale <= self.short_limit
        short = principal | ((v <= SERIES_ARC) & (jnp.abs(self.n) >= SLOW_N))
        series = short & (v <= SERIES_ARC)
        largest = jnp.maximum(
            jnp.maximum(self.lam_sq, self.k2_lam_sq), jnp.abs(self.characteristic)
        )
        return principal, short, series, series & (t * t * largest <= CLOSE_SPREAD)

    def _precession(self, t: Scalar, pi: Scalar, angles: Scalar, m3_t: Scalar, principal):
        """ψ(t) on a short arc, ``G/I3 t + G e2 (Π/λ + angles)``. Past the principal bound an
        arctangent may have crossed its branch cut, which moves ψ by a multiple of π: the
        multiple comes from Simpson's rule on ``ψ̇ = G/I3 − Δ3/(G I3 (1 + |m3|/G))`` at 0, t/2
        and t (its error ~|ψ| v⁴/2880 on a series arc, far below π/2)."""
        psi = self.rate * t + self.G * self.euler[1] * (pi + angles)
        m3_half = self._m_on_arc(sn_over_lam(t / 2, self.lam_sq, self.k2_lam_sq))[0][2]

        def rate(m3):
            return self.rate * (1 - self.d3 / (self.G * (self.G + jnp.abs(m3))))

        simpson = t / 6 * (rate(self.m0[2]) + 4 * rate(m3_half) + rate(m3_t))
        return psi + jnp.where(principal, 0, jnp.round((simpson - psi) / jnp.pi)) * jnp.pi

    def __call__(self, t: Scalar):
        """``(m^J(t), ψ(t))``. Bodies on close series arcs (every body of a splitting step)
        need no long-branch constants: sn(λt)/λ by its series, Π/λ by ``CLOSE_STEPS``
        duplications. A ``lax.cond`` skips the long branch when the whole batch is on them;
        their values are computed outside it, so a body's result never depends on which
        branch its batch took, bit for bit (under ``vmap`` over times both branches run)."""
        principal, short, series, close = self.arcs(t)
        S_series = sn_over_lam(jnp.where(series, t, 0), self.lam_sq, self.k2_lam_sq)
        zeros = jnp.zeros_like(S_series)
        S_jacobi, pi_short, m_long, psi_long = jax.lax.cond(
            jnp.all(close),
            lambda: (zeros, zeros, jnp.stack([zeros] * 3, axis=-1), zeros),
            lambda: self._long_branch(t, short, series, S_series),
        )
        S = jnp.where(series, S_series, S_jacobi)
        m_arc, angles = self._short_arc(S)
        _, pi_close = legendre_scaled(
            *self._arc_arguments(jnp.where(close, S, 0)),
            self.lam_sq,
            self.n_lam_sq,
            self.n_moved,
            steps=CLOSE_STEPS,
        )
        pi = jnp.where(close, pi_close, pi_short)
        t_arc = jnp.where(short, t, 0)
        psi_arc = self._precession(t_arc, pi, angles, m_arc[..., 2], principal | ~short)
        return jnp.where(short[..., None], m_arc, m_long), jnp.where(short, psi_arc, psi_long)


class _LongArc(NamedTuple):
    """The reduced-amplitude branch's constants (``_Elliptic._long_arc_constants``)."""

    landen: tuple
    finite: Array
    quarter: Array
    pi_complete: Array
    p0: Array
    r0: Array
    phase0: Array


def sn_over_lam(t: Scalar, lam_sq: Scalar, k2_lam_sq: Scalar) -> Scalar:
    """``sn(λt | k²)/λ`` by its Maclaurin series in t through t⁹, in ``A = λ²`` and ``B = k²λ²``
    only (DLMF 22.10.1; the t⁹ coefficient ``1 + 1228m + 5478m² + 1228m³ + m⁴`` from the same
    recurrence): for ``|λt| <= SERIES_ARC`` and ``k² <= 1`` the next term is below 1e-17 of it."""
    A, B = lam_sq, k2_lam_sq
    AB = A * B
    x = t * t
    c3 = (A + B) / 6
    c5 = (A * A + 14 * AB + B * B) / 120
    c7 = (A + B) * (A * A + 134 * AB + B * B) / 5040
    c9 = (A**4 + B**4 + 1228 * AB * (A * A + B * B) + 5478 * AB * AB) / 362880
    return t * (1 - x * (c3 - x * (c5 - x * (c7 - x * c9))))


def _atanc(z: Scalar) -> Scalar:
    """``arctan(z)/z``, with ``1 − z²/3 + z⁴/5`` for ``|z| < 1e-4`` (error below z⁶/7)."""
    small = jnp.abs(z) < 1e-4
    z_safe = jnp.where(small, 1, z)
    z_sq = z * z
    return jnp.where(small, 1 - z_sq / 3 + z_sq * z_sq / 5, jnp.arctan(z_safe) / z_safe)


def _check_times(t: ArrayLike) -> Array:
    t = as_inexact(t)
    if t.ndim > 1:
        raise ValueError(f"t must be a scalar or have shape (T,); got shape {t.shape}")
    return t


def over_times(at, t: Array):
    """``at(t)`` for a scalar t; for t of shape (T,), stacked along a new leading axis."""
    return jax.vmap(at)(t) if t.ndim == 1 else at(t)


def principal_flow(moments: Array, q0: Array, m0: Array, omega0: Array):
    """The exact flow of torque-free bodies from ``(q0, m0, ω0)`` in a principal frame, with
    ``m0 = I ω0`` the angular momentum (both given, as the caller has them: a splitting steps
    ``m``, ``free_motion`` starts from ``ω``; a steady rotation keeps ``ω0`` bit for bit).

    Returns ``at(t) -> (q^GP(t), m^P(t), ω^P(t))`` for times t of any shape broadcasting with
    the batch. Derivatives are ``_flow``'s: per body, forward-mode partials along those of its
    14 input components that are differentiated (``special._partials``), so that reverse mode
    transposes products, not the flow.
    """
    moments = check_last_axis(moments, 3, "moments")
    q0 = check_last_axis(q0, 4, "q0")
    m0 = check_last_axis(m0, 3, "m0")
    omega0 = check_last_axis(omega0, 3, "omega0")
    moments, q0, m0, omega0 = broadcast_batch((moments, 1), (q0, 1), (m0, 1), (omega0, 1))
    batch = moments.shape[:-1]

    def at(t):
        return _flow(moments, q0, m0, omega0, jnp.broadcast_to(t, batch))

    return at


@jax.custom_jvp
def _flow(moments: Array, q0: Array, m0: Array, omega0: Array, t: Array):
    """``(q^GP(t), m^P(t), ω^P(t))`` per body, all arguments of one batch shape (``t``: the
    batch shape itself); everything that does not depend on t is computed once under the
    ``vmap`` over times."""
    S = _jacobi_frame(moments, m0)
    S_transpose = jnp.swapaxes(S, -1, -2)
    moments_j = _apply(jnp.abs(S), moments)
    m0_j = _apply(S, m0)

    def to_principal(v):
        return _apply(S_transpose, v)

    d1, _, d3 = _deltas(moments_j, m0_j)
    # m an eigenvector of the inertia: along axis a, b or c, or in a plane of equal moments.
    steady = (
        (moments_j[..., 0] == moments_j[..., 2])
        | (moments_j[..., 1] == moments_j[..., 2])
        | (d1 == 0)
        | (d3 == 0)
        | ((m0_j[..., 0] == 0) & (m0_j[..., 2] == 0))
    )
    # Next to a principal axis the closed form's own derivatives lose digits (they pass through
    # √Δ and amplitudes ~ the distance δ from the axis): there the derivatives are those of the
    # steady rotation about the axis (error O(δ)), the value still the closed form's.
    G_sq = jnp.sum(m0 * m0, axis=-1, keepdims=True)
    nearest = jnp.argmax(m0 * m0, axis=-1, keepdims=True) == jnp.broadcast_to(
        jnp.arange(3), m0.shape
    )
    off_axis = jnp.sum(jnp.where(nearest, 0, m0 * m0), axis=-1, keepdims=True)
    near = (off_axis < NEAR_AXIS**2 * G_sq)[..., 0] & ~steady
    sg = jax.lax.stop_gradient
    # Harmless stand-ins keep the elliptic branch finite (values and gradients) where unused.
    dummy_moments = jnp.broadcast_to(jnp.array([1.0, 2.0, 3.0], moments.dtype), moments.shape)
    dummy_m = jnp.broadcast_to(jnp.array([0.1, 0.1, 1.0], moments.dtype), moments.shape)
    # Near an axis only the elliptic value is used: no derivative through it (it may overflow).
    elliptic = _Elliptic(
        jnp.where(
            steady[..., None], dummy_moments, jnp.where(near[..., None], sg(moments_j), moments_j)
        ),
        jnp.where(steady[..., None], dummy_m, jnp.where(near[..., None], sg(m0_j), m0_j)),
    )
    axis = to_principal(
        jnp.stack([jnp.zeros_like(d1), jnp.zeros_like(d1), _sign(m0_j[..., 2])], axis=-1)
    )
    start = quaternion.multiply(q0, quaternion.conjugate(_align(m0, axis, safe_norm(m0))))
    omega_axis = omega0 - sg(jnp.where(nearest, 0, omega0))
    # ω = 0 where unused keeps the steady branch's derivatives (exp(A t)) finite there.
    omega_steady = jnp.where(steady[..., None], omega0, jnp.where(near[..., None], omega_axis, 0))

    m_j, psi = elliptic(t)
    m = to_principal(m_j)
    q = quaternion.multiply(
        quaternion.multiply(start, _about(axis, psi[..., None])), _align(m, axis, elliptic.G)
    )
    omega = m / moments
    q_steady, omega_steady_t = steady_motion(moments, q0, omega_steady, t)
    m_steady_t = moments * omega_steady_t

    def chosen(steady_value, value):
        """The steady rotation's value where steady; near an axis the closed form's value
        with the steady rotation's derivatives (see above)."""
        near_value = steady_value + sg(value - steady_value)
        return jnp.where(
            steady[..., None], steady_value, jnp.where(near[..., None], near_value, value)
        )

    return chosen(q_steady, q), chosen(m_steady_t, m), chosen(omega_steady_t, omega)


@partial(_flow.defjvp, symbolic_zeros=True)
def _flow_jvp(primals, tangents):
    return per_element_jvp(_flow.fun, primals, tangents, primals[-1].shape)


def free_motion_principal(
    moments: Float[ArrayLike, "*batch 3"],
    q0: Float[ArrayLike, "*batch 4"],
    omega0: Float[ArrayLike, "*batch 3"],
    t: Float[ArrayLike, ""] | Float[ArrayLike, " T"],
) -> tuple[Float[Array, "*shape 4"], Float[Array, "*shape 3"]]:
    """Exact torque-free motion written in a principal frame P.

    Args:
        moments: principal moments ``(I1, I2, I3) > 0`` in any order, ``(*batch, 3)``; no
            triangle inequality is needed (the mathematical test bodies are allowed).
        q0: initial orientation ``q^GP``, ``(*batch, 4)``, unit.
        omega0: initial angular velocity in principal components, ``(*batch, 3)``.
        t: time, a scalar or a ``(T,)`` array (which adds a leading time axis).

    Returns:
        ``(q, omega)``: ``q^GP(t)`` of shape ``shape + (4,)`` and ``ω^P(t)`` of shape
        ``shape + (3,)``, where ``shape`` is ``(T, *batch)`` or ``batch``.

    The branch (asymmetric body above or below the separatrix or on it, symmetric top, steady
    rotation) is chosen per body with ``jnp.where``, so one batch may mix them; values and
    gradients are finite in all of them (see the module docstring for the formulas).
    """
    t = _check_times(t)
    moments = check_last_axis(moments, 3, "moments")
    omega0 = check_last_axis(omega0, 3, "omega0")
    moments, omega0 = broadcast_batch((moments, 1), (omega0, 1))
    flow = principal_flow(moments, q0, moments * omega0, omega0)

    def at(t):
        q, _, omega = flow(t)
        return q, omega

    return over_times(at, t)

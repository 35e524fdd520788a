"""The classical fourth-order Runge–Kutta method, written out."""

from typing import ClassVar

import diffrax as dfx
import jax.tree_util as jtu


def _weighted(h, weights, ks):
    """``h Σⱼ wⱼ kⱼ`` leaf by leaf."""

    def leaf(*k):
        total = weights[0] * k[0]
        for w, kj in zip(weights[1:], k[1:], strict=True):
            total = total + w * kj
        return h * total

    return jtu.tree_map(leaf, *ks)


def _combine(y0, h, weights, ks):
    """``y0 + h Σⱼ wⱼ kⱼ`` leaf by leaf."""
    return jtu.tree_map(lambda y, d: y + d, y0, _weighted(h, weights, ks))


class RK4(dfx.AbstractAdaptiveSolver):
    """Kutta's classical fourth-order method (Z. Math. Phys. 46, 435 (1901)) on any state,
    e.g. ``(q, ω) ∈ R⁷`` as a ``spinax.ComponentState``:

    ``fᵢ = f(t + cᵢ h, y + h aᵢ fᵢ₋₁)`` with ``c = (0, ½, ½, 1)``, ``a = (½, ½, 1)``, and
    ``y₁ = y + (h/6)(f₁ + 2f₂ + 2f₃ + f₄)``; four evaluations of the vector field. Written out
    rather than through diffrax's Butcher-tableau machinery, whose stage buffers cost more
    than the arithmetic on large batches (docs/benchmarks.md); the numbers are the same to
    round-off.

    A plain Runge–Kutta method: ``|q|`` drifts by ``O(h⁴)`` per unit time unless wrapped in
    ``spinax.solvers.Renormalise``. Its error estimate is the gap to the explicit midpoint
    rule ``y + h f₂``, of local error O(h³) (``error_order`` 3); it is meant for fixed steps.
    Dense output: third-order Hermite from ``f₁`` and ``f₄`` (as diffrax's RK4). Stable for
    damping ``−γ I ω`` only while ``γ h < 2.785`` (RK4's real-axis limit).
    """

    term_structure: ClassVar = dfx.AbstractTerm
    interpolation_cls: ClassVar = dfx.ThirdOrderHermitePolynomialInterpolation

    def order(self, terms):
        return 4

    def error_order(self, terms):
        return 3

    def init(self, terms, t0, t1, y0, args):
        return None

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        h = terms.contr(t0, t1)
        t_half = t0 + 0.5 * (t1 - t0)
        f1 = terms.vf(t0, y0, args)
        f2 = terms.vf(t_half, _combine(y0, h, (0.5,), (f1,)), args)
        f3 = terms.vf(t_half, _combine(y0, h, (0.5,), (f2,)), args)
        f4 = terms.vf(t1, _combine(y0, h, (1.0,), (f3,)), args)
        ks = (f1, f2, f3, f4)
        y1 = _combine(y0, h, (1 / 6, 1 / 3, 1 / 3, 1 / 6), ks)
        y_error = _weighted(h, (1 / 6, -2 / 3, 1 / 3, 1 / 6), ks)
        dense = dict(y0=y0, y1=y1, k0=_weighted(h, (1.0,), (f1,)), k1=_weighted(h, (1.0,), (f4,)))
        return y1, y_error, dense, None, dfx.RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)

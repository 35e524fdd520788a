"""RKMK4: the classical fourth-order Runge–Kutta method in Munthe-Kaas form."""

import diffrax as dfx
import numpy as np

from ..models import ComponentState
from ._base import AbstractRotationSolver
from ._rkmk import rkmk_step

CLASSICAL_RK4 = dfx.ButcherTableau(
    c=np.array([1 / 2, 1 / 2, 1]),
    b_sol=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    b_error=np.zeros(4),
    a_lower=(np.array([1 / 2]), np.array([0, 1 / 2]), np.array([0, 0, 1])),
)


class RKMK4(AbstractRotationSolver):
    """Runge–Kutta–Munthe-Kaas with the classical RK4 tableau (order 4).

    ``k = (dexp⁻¹_{−σ}(ω), ω̇)`` at ``(q₀ ⊗ Exp(σ), ω₀ + δ)`` for ``(σ, δ) = 0, h k₁/2,
    h k₂/2, h k₃``; ``(σ, δ) = h (k₁ + 2k₂ + 2k₃ + k₄)/6`` (Munthe-Kaas, Appl. Numer. Math.
    29, 115 (1999)). Four torque evaluations at their own stage times and
    orientations, four exponentials, three dexp⁻¹ per step; |q| = 1 to round-off.
    """

    def order(self, terms):
        return 4

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        y1, _ = rkmk_step(CLASSICAL_RK4, terms, t0, t1, y0, args)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

"""The classical fourth-order Runge–Kutta method from diffrax's tableau machinery."""

from collections.abc import Callable
from typing import ClassVar

import diffrax as dfx
import numpy as np

# Classical RK4 with the explicit midpoint rule (its second stage) as the embedded method:
# RK4's four stages admit no embedded third-order weights, so the estimate is second order.
_RK4 = dfx.ButcherTableau(
    c=np.array([1 / 2, 1 / 2, 1]),
    b_sol=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
    b_error=np.array([1 / 6, 1 / 3 - 1, 1 / 3, 1 / 6]),
    a_lower=(np.array([1 / 2]), np.array([0, 1 / 2]), np.array([0, 0, 1])),
)


class RK4(dfx.AbstractERK):
    """Kutta's classical fourth-order method (Z. Math. Phys. 46, 435 (1901)) on ``(q, ω) ∈ R⁷``.

    A plain Runge–Kutta method: ``|q|`` drifts by ``O(h⁴)`` per unit time unless wrapped in
    ``spinax.Renormalise``. Its error estimate is the gap to the explicit midpoint rule, of
    local error O(h³) (``error_order`` 3); it is meant for fixed steps. Four torque evaluations
    per step; stable for damping ``−γ I ω`` only while ``γ h < 2.785`` (RK4's real-axis limit).
    """

    tableau: ClassVar[dfx.ButcherTableau] = _RK4
    interpolation_cls: ClassVar[Callable[..., dfx.ThirdOrderHermitePolynomialInterpolation]] = (
        dfx.ThirdOrderHermitePolynomialInterpolation.from_k
    )

    def order(self, terms):
        return 4

    def error_order(self, terms):
        return 3

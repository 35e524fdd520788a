"""RKMK3(2): an adaptive Lie-group pair, Bogacki–Shampine in Munthe-Kaas form."""

import diffrax as dfx
import numpy as np

from ..models import ComponentState
from ._base import AbstractRotationSolver
from ._rkmk import rkmk_step

BOGACKI_SHAMPINE = dfx.ButcherTableau(
    c=np.array([1 / 2, 3 / 4, 1]),
    b_sol=np.array([2 / 9, 1 / 3, 4 / 9, 0]),
    b_error=np.array([2 / 9 - 7 / 24, 1 / 3 - 1 / 4, 4 / 9 - 1 / 3, -1 / 8]),
    a_lower=(np.array([1 / 2]), np.array([0, 3 / 4]), np.array([2 / 9, 1 / 3, 4 / 9])),
)


class RKMK32(dfx.AbstractAdaptiveSolver, AbstractRotationSolver):
    """Embedded RKMK pair of orders 3 and 2, for ``diffrax.PIDController`` (order 3).

    The Bogacki–Shampine 3(2) tableau (Appl. Math. Lett. 2, 321 (1989)) run as an RKMK method
    (Munthe-Kaas 1999): both solutions share the stages, and with the exact dexp⁻¹ each has
    its tableau's order on the group. The error estimate is their difference in the Lie
    algebra, ``h Σ (bᵢ − b̂ᵢ) kᵢ``: a ``ComponentState`` with the rotation vector in q's
    components 1-3 (component 0 zero) and the ω gap in ω's. Four torque evaluations per step
    (the last stage is not reused as the next first: its dexp⁻¹ differs there). Advances
    with the third-order solution.
    """

    def order(self, terms):
        return 3

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        y1, y_error = rkmk_step(BOGACKI_SHAMPINE, terms, t0, t1, y0, args)
        return y1, y_error, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

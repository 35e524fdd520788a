"""The geometric, symplectic, splitting and generic solvers' entries in the solver battery.

Same format as ``_solver_cases_dem.py``: ``(name, solver_factory, declared_order_q,
declared_order_omega, norm_preserving[, window])``. A declared order is an ``int`` for every battery
problem, or a dict by problem (``"free"``, ``"heavy_top"``, ``"driven"``) whose value ``None``
means the method is exact on that problem: its error must then be at round-off at every step.
"""

import diffrax as dfx

import spinax
from spinax import solvers

# Exact on the torque-free body (the free flow is spinax.exact's); Strang order 2 otherwise.
_EXACT_WHEN_FREE = {"free": None, "heavy_top": 2, "driven": 2}

# High orders reach their asymptotic range only near the float64 floor over t in [0, 2]; an
# optional sixth entry sets a longer span and the step sizes (dividing it), for all problems
# or by problem.
# Dopri8's slopes, by window (span, three steps), all within 0.1 of 8 here: free (5; 0.25,
# 0.2, 0.15625): 7.98/8.00; heavy top and driven (10; 0.2, 0.15625, 0.125): 8.06/7.95, 8.04/8.06.
_DOPRI8_WINDOW = {
    "span": {"free": 5.0, "heavy_top": 10.0, "driven": 10.0},
    "step_sizes": {
        "free": (0.25, 0.2, 0.15625),
        "heavy_top": (0.2, 0.15625, 0.125),
        "driven": (0.2, 0.15625, 0.125),
    },
}
# Tsit5's fifth-order error coefficients are made small on purpose (Tsitouras, Comput. Math.
# Appl. 62, 770 (2011)), so its sixth-order term dominates down to round-off: measured q/ω
# slopes 5.4-6.3 on the heavy top and the driven top for every span and step window we tried
# (T = 2, 5, 10; dt = 0.2 ... 0.0125). On the free body the fifth order shows over t in [0, 5].
_TSIT5 = {"free": 5}
_TSIT5_WINDOW = {"span": 5.0, "step_sizes": (0.1, 0.05, 0.025)}

CASES = [
    ("LieEuler", solvers.LieEuler, 1, 1, True),
    ("RKMK4", solvers.RKMK4, 4, 4, True),
    ("RKMK32", solvers.RKMK32, 3, 3, True),
    ("CommutatorFree4", solvers.CommutatorFree4, 4, 4, True),
    ("CrouchGrossman3", solvers.CrouchGrossman3, 3, 3, True),
    ("NoSquish", solvers.NoSquish, 2, 2, True),
    ("NoSquish4", solvers.NoSquish4, 4, 4, True),
    ("ExactFreeSplitting", solvers.ExactFreeSplitting, _EXACT_WHEN_FREE, _EXACT_WHEN_FREE, True),
    ("DampedSplitting", solvers.DampedSplitting, _EXACT_WHEN_FREE, _EXACT_WHEN_FREE, True),
    ("RK4", solvers.RK4, 4, 4, False),
    ("Renormalise(RK4)", lambda: spinax.Renormalise(solvers.RK4()), 4, 4, True),
    (
        "Renormalise(Tsit5)",
        lambda: spinax.Renormalise(dfx.Tsit5()),
        _TSIT5,
        _TSIT5,
        True,
        _TSIT5_WINDOW,
    ),
    ("Renormalise(Dopri8)", lambda: spinax.Renormalise(dfx.Dopri8()), 8, 8, True, _DOPRI8_WINDOW),
]

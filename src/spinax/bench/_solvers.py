"""The methods the benchmarks compare, with their torque evaluations per step."""

import diffrax as dfx

from .. import solvers
from ..solvers import Renormalise

# Torque (force-field) evaluations per step, the dominant cost in DEM and MD codes;
# splittings reuse the closing kick's torque (first same as last).
_TORQUES = {
    "RK4": 4,
    "NoSquish": 1,
    "NoSquish4": 3,
    "RKMK4": 4,
    "CommutatorFree4": 4,
    "CrouchGrossman3": 3,
    "LieEuler": 1,
    "Omelyan": 1,
    "Spiral": 1,
    "SpiralLeapfrog": 1,
    "Fincham": 1,
    "ZhaoVanWachem": 1,
    "DampedSplitting": 1,
    "ExactFreeSplitting": 1,
}


def torques_per_step(solver) -> int:
    """Torque evaluations per step: the table above, or a diffrax tableau's new stages."""
    inner = solver.solver if isinstance(solver, Renormalise) else solver
    name = type(inner).__name__
    if name in _TORQUES:
        return _TORQUES[name]
    tableau = inner.tableau
    return tableau.num_stages - (1 if tableau.fsal else 0)


def fixed_step(quick: bool) -> dict:
    """Methods run at fixed steps: spinax's (geometric and DEM) and diffrax's."""
    if quick:
        return {"RK4 (renormalised)": Renormalise(solvers.RK4()), "NoSquish": solvers.NoSquish()}
    return {
        "RK4 (renormalised)": Renormalise(solvers.RK4()),
        "NoSquish": solvers.NoSquish(),
        "NoSquish4": solvers.NoSquish4(),
        "RKMK4": solvers.RKMK4(),
        "CF4": solvers.CommutatorFree4(),
        "CG3": solvers.CrouchGrossman3(),
        "LieEuler": solvers.LieEuler(),
        "Omelyan": solvers.Omelyan(),
        "Spiral": solvers.Spiral(),
        "ZhaoVanWachem": solvers.ZhaoVanWachem(),
        "diffrax Tsit5 (renormalised, fixed)": Renormalise(dfx.Tsit5()),
    }


def adaptive(quick: bool) -> dict:
    """Methods run with ``PIDController`` over tolerances (diffrax's embedded pairs)."""
    if quick:
        return {"diffrax Tsit5 (renormalised, PID)": Renormalise(dfx.Tsit5())}
    return {
        "diffrax Tsit5 (renormalised, PID)": Renormalise(dfx.Tsit5()),
        "diffrax Dopri8 (renormalised, PID)": Renormalise(dfx.Dopri8()),
    }

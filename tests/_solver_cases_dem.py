"""The DEM schemes' entries in the shared solver battery (tests/test_solver_battery.py).

Each entry is ``(name, solver_factory, declared_order_q, declared_order_omega,
norm_preserving)``. A declared order is an ``int`` when it is the same on every battery problem,
or a dict by problem (``"free"``, ``"heavy_top"``, ``"driven"``) when it differs: several DEM
schemes freeze the torque over a step or advance the angular momentum by forward Euler, so they
are of higher order on a torque-free body than under an orientation- or time-dependent torque
(the reasons are in each solver's docstring). ``norm_preserving`` means
``|q| = 1`` to round-off after every step, by construction (exponentials, Cayley) or by the
scheme's own renormalisation.
"""

from spinax import solvers


def _orders(free: int, torqued: int) -> dict[str, int]:
    """Order ``free`` on the torque-free body, ``torqued`` on the heavy and the driven top."""
    return {"free": free, "heavy_top": torqued, "driven": torqued}


CASES = [
    ("DirectEuler", solvers.DirectEuler, 1, 1, True),
    ("Fincham", solvers.Fincham, 2, 2, True),
    ("FinchamYade", solvers.FinchamYade, 1, 1, True),
    ("Omelyan", solvers.Omelyan, 2, 2, True),
    ("Buss", solvers.Buss, _orders(2, 1), _orders(2, 1), True),
    ("Johnson", solvers.Johnson, _orders(4, 1), _orders(4, 1), True),
    ("ZhaoVanWachem", solvers.ZhaoVanWachem, 2, 2, True),
    ("Seelen", solvers.Seelen, 2, 2, True),
    ("Spiral", solvers.Spiral, _orders(2, 1), _orders(3, 1), True),
    ("SpiralLeapfrog", solvers.SpiralLeapfrog, 2, _orders(3, 2), True),
    ("Richardson", solvers.Richardson, 2, 2, True),
]

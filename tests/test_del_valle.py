"""The del Valle et al. (2024) cylinder benchmark (issue 4, item 6).

A steel cylinder spun up by a constant body torque; relative L1 errors of q and ω at t ≈ 1 s.
Each scheme's convergence slope must match the paper's (first order: DirectEuler, Buss, Johnson,
FinchamYade; second: Omelyan, SpiralLeapfrog's q; third: Spiral's ω; fourth: RK4), and where our
scheme is the one the authors ran, the error itself must match their data
(``Data/Latex_dt_error.csv`` at commit 8b888cd of github.com/cdelv/AlgorithmsForRotationalMotion).
Four of the paper's 20 step sizes here; the full table is ``python -m spinax.scenes.del_valle``.
"""

import diffrax as dfx
import jax.numpy as jnp
import numpy as np
import pytest

from spinax import State, quaternion, solvers
from spinax.scenes.del_valle import (
    OMEGA0,
    analytic_omega,
    cylinder_moments,
    del_valle_cylinder,
    errors,
    paper_dts,
    reference_quaternions,
)

# 1.44e-4, 6.16e-4, 1.27e-3, 2.64e-3 s: the asymptotic range of every scheme but RK4
DTS = paper_dts()[[10, 12, 13, 14]]
# RK4 reaches round-off below ~1e-3 s; 1.27e-3 ... 1.13e-2 s
DTS_RK4 = paper_dts()[[13, 14, 15, 16]]

# (solver, dts, slope of e_q, slope of e_ω, the paper's (e_q, e_ω) at dts[0] or None where the
# paper's scheme or metric differs from ours: their leapfrog ω is the half-step value compared
# at t − h/2, ours is synchronous; they have no textbook Fincham, PCDM, Seelen or Richardson)
CASES = {
    "DirectEuler": (solvers.DirectEuler(), DTS, 1, 1, (1.768932778596108e-3, 3.88921827416198e-4)),
    "Buss": (solvers.Buss(), DTS, 1, 1, (5.598583813916988e-5, 5.234402946282649e-5)),
    "Johnson": (solvers.Johnson(), DTS, 1, 1, (1.5430520359861252e-3, 5.257853609422414e-5)),
    "FinchamYade": (solvers.FinchamYade(), DTS, 1, 1, (5.006089250591279e-4, None)),
    "Fincham": (solvers.Fincham(), DTS, 2, 2, None),
    "Omelyan": (solvers.Omelyan(), DTS, 2, 2, (4.629323430492081e-6, None)),
    "SpiralLeapfrog": (
        solvers.SpiralLeapfrog(),
        DTS,
        2,
        3,
        (3.643939118810684e-8, 1.9526962662188663e-10),
    ),
    "Spiral": (solvers.Spiral(), DTS, 2, 3, (1.9209667738925692e-7, 1.953409737624325e-10)),
    "ZhaoVanWachem": (solvers.ZhaoVanWachem(), DTS, 2, 2, None),
    "Seelen": (solvers.Seelen(), DTS, 2, 2, None),
    "Richardson": (solvers.Richardson(), DTS, 2, 2, None),
    "RK4": (
        solvers.Renormalise(solvers.RK4()),
        DTS_RK4,
        4,
        4,
        (1.9071802675529147e-8, 6.363353008889871e-10),
    ),
}


def slope(dts, e):
    """Least-squares slope of log e against log dt."""
    return np.polyfit(np.log(dts), np.log(e), 1)[0]


def test_cylinder_moments_known_values():
    # M = 9.130254 kg, I_x = ½MR², I_y = I_z = MH²/12 + MR²/4 = 2 I_x
    axial, transverse, other = cylinder_moments()
    np.testing.assert_allclose(axial, 0.011412817, rtol=1e-8)
    np.testing.assert_allclose(transverse, 0.022825634, rtol=1e-8)
    assert other == transverse


def test_analytic_omega_solves_euler_equations():
    body, state0, _, _ = del_valle_cylinder()
    term = dfx.ODETerm(lambda t, w, args: body.omega_dot(t, State(state0.q, w), args))
    ts = jnp.array([0.0, 0.5, 1.0, 2.0])
    solution = dfx.diffeqsolve(
        term,
        dfx.Dopri8(),
        0.0,
        2.0,
        1e-3,
        jnp.array(OMEGA0),
        saveat=dfx.SaveAt(ts=ts),
        stepsize_controller=dfx.PIDController(rtol=1e-13, atol=1e-13),
        max_steps=100_000,
    )
    np.testing.assert_allclose(analytic_omega(ts), solution.ys, rtol=1e-10, atol=1e-11)
    # ω_x reaches 87.9 rad/s at t = 2 s: ω_x0 + τ t / I_x
    np.testing.assert_allclose(analytic_omega(2.0)[0], 87.92, atol=0.01)


def test_reference_matches_the_authors_reference():
    # the authors' tabulated solution at t = 1 s (Data/analytical_sol.csv, Rkt_* columns,
    # DifferentialEquations.jl at reltol 1e-12)
    q_theirs = [0.13656657563882518, -0.9829517989974978, 0.02612985147006132, -0.12030196227823624]
    omega_theirs = [44.11039293712387, -0.6927048185944615, -0.8307587100331568]
    q_ours = reference_quaternions(jnp.array([0.25, 0.5, 0.75, 1.0]))[-1]
    np.testing.assert_allclose(q_ours, q_theirs, atol=1e-10)
    np.testing.assert_allclose(analytic_omega(1.0), omega_theirs, rtol=1e-12)
    assert abs(float(quaternion.norm(q_ours)) - 1) < 1e-14


@pytest.mark.parametrize("name", list(CASES))
def test_slopes_match_the_paper(name):
    solver, dts, slope_q, slope_omega, paper = CASES[name]
    e_q, e_omega, times = errors(solver, dts)
    assert np.all(np.abs(times - 1) <= dts / 2)
    assert abs(slope(dts, e_q) - slope_q) <= 0.15, e_q
    assert abs(slope(dts, e_omega) - slope_omega) <= 0.15, e_omega
    if paper is not None:
        for ours, theirs in zip((e_q[0], e_omega[0]), paper, strict=True):
            if theirs is not None:
                # their evaluation time is within a step of ours: a few per cent at these dt
                np.testing.assert_allclose(ours, theirs, rtol=0.03)

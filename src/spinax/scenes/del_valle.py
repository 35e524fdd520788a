"""The del Valle et al. (2024) cylinder: a symmetric top spun up by a constant body torque.

C. A. del Valle, V. Angelidakis, S. Roy, J. D. Muñoz & T. Pöschel, "SPIRAL: An efficient
algorithm for the integration of the equation of rotational motion", Comput. Phys. Commun. 297,
109077 (2024), benchmark of their Fig./Table of errors against dt (data in
github.com/cdelv/AlgorithmsForRotationalMotion, ``Data/Latex_dt_error.csv``):
a solid steel cylinder (ρ = 7750 kg/m³, R = 0.05 m, H = 0.15 m, symmetry axis = body x),
``q(0) = 1``, ``ω^B(0) = (0.3, −0.9, 0.6)`` rad/s, body torque ``(0.5, 0, 0)`` N·m,
``t ∈ [0, 2]`` s.
Errors are relative L1 norms of q and ω^B at t ≈ 1 s for ``dt = logspace(−7, −1, 20)``.

Run ``python -m spinax.scenes.del_valle`` for the full table (a few minutes on one CPU core).
"""

import argparse
import math
import time
from typing import Any

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .. import quaternion
from ..dynamics import RigidBodyTerm
from ..models import BodyTorque, ComponentState, PrincipalMoments, RigidBody, State

DENSITY = 7750.0
RADIUS = 0.05
HEIGHT = 0.15
OMEGA0 = (0.3, -0.9, 0.6)
TORQUE = 0.5
T_END = 2.0
T_ERROR = 1.0


def cylinder_moments() -> tuple[float, float, float]:
    """``(I_x, I_⊥, I_⊥)`` of the solid cylinder about its centre, symmetry axis x (kg m²)."""
    mass = DENSITY * math.pi * RADIUS**2 * HEIGHT
    axial = mass * RADIUS**2 / 2
    transverse = mass * HEIGHT**2 / 12 + mass * RADIUS**2 / 4
    return axial, transverse, transverse


def analytic_omega(t: Float[Array, "*times"], torque: float = TORQUE) -> Float[Array, "*times 3"]:
    """The exact ``ω^B(t)``: ``ω_x = ω_x0 + τ t / I_x`` and ``(ω_y, ω_z)`` turned by ``−φ(t)``,
    ``φ = ((I_⊥ − I_x)/I_⊥)(ω_x0 t + τ t²/(2 I_x))`` (Euler's equations with ``I_y = I_z`` and
    the torque on the symmetry axis; del Valle et al. 2024)."""
    axial, transverse, _ = cylinder_moments()
    t = jnp.asarray(t)
    wx0, wy0, wz0 = OMEGA0
    phi = (transverse - axial) / transverse * (wx0 * t + torque * t**2 / (2 * axial))
    c, s = jnp.cos(phi), jnp.sin(phi)
    return jnp.stack([wx0 + torque * t / axial, wy0 * c + wz0 * s, -wy0 * s + wz0 * c], axis=-1)


def reference_quaternion(t: Float[Array, ""], rtol: float = 1e-13) -> Float[Array, "4"]:
    """``q(t)`` from ``q̇ = ½ q ⊗ [0, ω^B(t)]`` with the analytic ω, by Dopri8 at ``rtol``
    (the authors' reference is built the same way; ours agrees with it to ~1e-11)."""
    term = dfx.ODETerm(lambda s, q, args: quaternion.kinematics(q, analytic_omega(s)))
    solution = dfx.diffeqsolve(
        term,
        dfx.Dopri8(),
        0.0,
        t,
        1e-3,
        quaternion.identity(),
        stepsize_controller=dfx.PIDController(rtol=rtol, atol=rtol / 100),
        max_steps=1_000_000,
    )
    return quaternion.normalize(solution.ys[-1])


reference_quaternions = jax.jit(jax.vmap(reference_quaternion))
"""``reference_quaternion`` over a vector of times (jitted: one compilation per length)."""


def del_valle_cylinder(torque: float = TORQUE) -> tuple[RigidBody, State, tuple[float, float], Any]:
    """The scene: ``(body, state0, (0, 2), reference)`` with ``reference(t) -> State`` (the
    tight numerical q and the analytic ω at a scalar time ``t``)."""
    body = RigidBody(
        PrincipalMoments(jnp.array(cylinder_moments())), BodyTorque(jnp.array([torque, 0.0, 0.0]))
    )
    state0 = State(quaternion.identity(), jnp.array(OMEGA0))

    def reference(t):
        return State(reference_quaternion(t), analytic_omega(t, torque))

    return body, state0, (0.0, T_END), reference


def run_fixed_steps(solver, body: RigidBody, state0: State, dt, steps, args=None):
    """``steps`` fixed steps of ``dt`` from t = 0 by manual stepping (``solver.init``/``step``).

    The solver steps the ``ComponentState`` of ``state0`` (converted once here, and back at the
    end, as ``spinax.integrate`` does). ``dt`` and ``steps`` may be traced, so one compilation
    serves every step size. Returns the final ``State`` and the final ``solver_state``
    (leapfrog schemes keep half-step data there, as component tuples). Step ``i`` runs from
    ``i dt`` to ``(i + 1) dt``, so the end time is exactly ``steps · dt``.
    """
    terms = RigidBodyTerm(body)
    dt = jnp.asarray(dt, state0.omega.dtype)
    y0 = ComponentState.from_state(state0)
    solver_state = solver.init(terms, 0 * dt, dt, y0, args)

    def advance(i, carry):
        y, s = carry
        t = i * dt
        y, _, _, s, _ = solver.step(terms, t, t + dt, y, args, s, False)
        return y, s

    y, solver_state = jax.lax.fori_loop(0, steps, advance, (y0, solver_state))
    return y.to_state(), solver_state


def relative_l1(x: Float[Array, "... n"], reference: Float[Array, "... n"]) -> Float[Array, "..."]:
    """``‖x − x_ref‖₁ / ‖x_ref‖₁`` over the last axis."""
    return jnp.sum(jnp.abs(x - reference), axis=-1) / jnp.sum(jnp.abs(reference), axis=-1)


def errors(solver, dts, t_error: float = T_ERROR):
    """Relative L1 errors ``(e_q, e_ω, t_N)`` at ``t_N = N dt``, ``N = round(t_error / dt)``,
    for each ``dt`` (numpy arrays). The error of q is sign-blind (``min`` over ``±q``)."""
    e_q, e_omega, _, times = _errors(solver, dts, t_error)
    return e_q, e_omega, times


def _errors(solver, dts, t_error):
    """``errors`` and, for ``Omelyan`` and ``SpiralLeapfrog``, the relative L1 error of the
    staggered ``ω_{N−½}`` in ``solver_state`` against the exact ``ω(t_N − dt/2)``: the quantity
    del Valle et al. report for their leapfrog schemes (NaN for the others)."""
    body, state0, _, _ = del_valle_cylinder()
    run = jax.jit(lambda dt, n: run_fixed_steps(solver, body, state0, dt, n))
    steps = np.rint(t_error / np.asarray(dts)).astype(np.int64)
    times = steps * np.asarray(dts)
    q_ref = reference_quaternions(jnp.asarray(times))
    e_q, e_omega, e_half = [], [], []
    for dt, n, q, t in zip(dts, steps, q_ref, times, strict=True):
        y, solver_state = run(jnp.asarray(dt), jnp.asarray(n))
        e_q.append(min(float(relative_l1(y.q, q)), float(relative_l1(-y.q, q))))
        e_omega.append(float(relative_l1(y.omega, analytic_omega(t))))
        staggered = isinstance(solver, _staggered_omega())
        if staggered:
            half = relative_l1(jnp.stack(solver_state[0], -1), analytic_omega(t - dt / 2))
        else:
            half = np.nan
        e_half.append(float(half))
    return np.array(e_q), np.array(e_omega), np.array(e_half), times


def _staggered_omega():
    from ..solvers import Omelyan, SpiralLeapfrog

    return (Omelyan, SpiralLeapfrog)


def paper_dts() -> np.ndarray:
    """The benchmark's 20 step sizes, ``logspace(−7, −1, 20)`` s."""
    return np.logspace(-7, -1, 20)


def _methods():
    from .. import solvers
    from ..solvers import Renormalise

    return {
        "RK4 (renormalised)": Renormalise(solvers.RK4()),
        "DirectEuler": solvers.DirectEuler(),
        "Buss": solvers.Buss(),
        "Johnson": solvers.Johnson(),
        "FinchamYade": solvers.FinchamYade(),
        "Fincham": solvers.Fincham(),
        "Omelyan": solvers.Omelyan(),
        "SpiralLeapfrog": solvers.SpiralLeapfrog(),
        "Spiral": solvers.Spiral(),
        "ZhaoVanWachem": solvers.ZhaoVanWachem(),
        "Seelen": solvers.Seelen(),
        "Richardson": solvers.Richardson(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--min-dt", type=float, default=1e-7, help="skip smaller steps")
    parser.add_argument("--methods", nargs="*", help="subset of the methods")
    options = parser.parse_args()
    jax.config.update("jax_enable_x64", True)
    dts = paper_dts()
    dts = dts[dts >= options.min_dt * (1 - 1e-9)]
    for name, solver in _methods().items():
        if options.methods and name not in options.methods:
            continue
        start = time.perf_counter()
        e_q, e_omega, e_half, _ = _errors(solver, dts, T_ERROR)
        for dt, a, b, c in zip(dts, e_q, e_omega, e_half, strict=True):
            print(f"{name}\t{dt:.3e}\t{a:.3e}\t{b:.3e}\t{c:.3e}", flush=True)
        print(f"# {name}: {time.perf_counter() - start:.1f} s", flush=True)


if __name__ == "__main__":
    main()

"""SPIRAL (del Valle et al. 2024): synchronous and leapfrog forms."""

import diffrax as dfx

from .._components import scale
from ..models import ComponentState
from ._base import AbstractRotationSolver
from ._dem_common import explicit_start, ssprk3
from ._leapfrog import AbstractLeapfrog
from ._lie import translate


class Spiral(AbstractRotationSolver):
    """SPIRAL, synchronous form (del Valle, Angelidakis, Roy, Muñoz & Pöschel, Comput. Phys.
    Commun. 297, 109077 (2024); as in JaxDEM's ``Spiral``):

    ``q₁ = q₀ ⊗ Exp(h ω₀) ⊗ Exp(½ h² ω̇₀)`` with ``ω̇₀ = I⁻¹ (T₀ − ω₀ × I ω₀)``, and ``ω₁`` from
    one SSPRK3 step of Euler's equations.

    The torque is evaluated once, at ``(t₀, q₀, ω₀)``, and frozen during the step (also inside the
    SSPRK3 stages). Hence the orders: ω is third order and q second order when the torque is zero or
    constant in the body frame (the paper's claim and its benchmark), but with a torque that depends
    on the orientation or time the scheme is **first order** and its energy drifts (the solver
    battery and tests/test_dem_solvers.py show both). ``order()`` reports 1, the order for a general
    torque. Unit norm by construction (products of exponentials); one torque evaluation per step.
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, h, torque, omega_dot = explicit_start(terms, t0, t1, y0, args)
        q1 = translate(translate(y0.q, scale(h, y0.omega)), scale(h * h / 2, omega_dot))
        y1 = ComponentState(q1, ssprk3(body.inertia, y0.omega, torque, h))
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful


class SpiralLeapfrog(AbstractLeapfrog):
    """SPIRAL, leapfrog form (del Valle et al. 2024; Yade's ``rotAlgorithm='delValle2023'``):

    ``ω_{n+½} = SSPRK3(ω_{n−½}; T_n, h)``, ``q_{n+1} = q_n ⊗ Exp(h ω_{n+½})``.

    Nearly time-reversible: the drift is symmetric but the SSPRK3 kick only to O(h⁴) per step,
    so with an orientation-dependent torque the energy error stays bounded over long runs at
    moderate steps (1e5 steps of h = 0.01 on a heavy top) and drifts slowly at large ones (4-7x
    over 1e5 steps of h = 0.05 on a chaotic top). q is second order and the staggered ω third
    order for torque-free or constant-body-torque problems, second order in general.

    The half-step ``ω_{n+½}`` lives in ``solver_state`` (its three components; see
    ``AbstractLeapfrog`` for the offset).
    The user sees synchronous values: ``y_n = (q_n, ω_n)`` with ``ω_{n+1} = SSPRK3(ω_{n+½};
    T_n, h/2)`` (a second-order estimate; it is also the ω the torque sees at the next step).

    Start: ``init`` takes the initial half step backwards, ``ω_{−½} = SSPRK3(ω₀; T₀, −h/2)``.
    The torque is evaluated once per step, at ``(t_n, q_n, ω_n)``, and frozen over the kick.
    Unit norm by construction.
    """

    def order(self, terms):
        return 2

    def start(self, body, t, h, y0: ComponentState, args):
        """``ω_{−½}``: SSPRK3 half a step backwards from ``ω₀`` with the initial torque."""
        torque = body.torque(t, y0.q, y0.omega, args)
        return ssprk3(body.inertia, y0.omega, torque, -h / 2)

    def leap(self, body, t0, t1, h, y0: ComponentState, omega_half, offset, args):
        torque = body.torque(t0, y0.q, y0.omega, args)
        omega_half = ssprk3(body.inertia, omega_half, torque, offset + h / 2)
        q1 = translate(y0.q, scale(h, omega_half))
        return ComponentState(q1, ssprk3(body.inertia, omega_half, torque, h / 2)), omega_half

"""Lie–Euler: the first-order Lie-group method on S³ × R³."""

import diffrax as dfx

from .._components import axpy, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at, step_size
from ._lie import translate


class LieEuler(AbstractRotationSolver):
    """Lie–Euler (order 1): ``q₁ = q₀ ⊗ Exp(h ω₀)``, ``ω₁ = ω₀ + h ω̇(t₀, q₀, ω₀)``.

    The forward Euler method in the Lie algebra (Crouch & Grossman, J. Nonlinear Sci. 3, 1
    (1993)): the quaternion stays on the unit sphere to round-off, and it is the "direct
    Euler" of DEM codes with the exact exponential. One torque evaluation per step, at the
    start (torque frozen during the step). Stable for damping only while ``γ h < 2`` (forward
    Euler's interval).
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, t = body_at(terms, t0)
        h = step_size(terms, t0, t1, y0)
        q1 = translate(y0.q, scale(h, y0.omega))
        omega1 = axpy(h, body.omega_dot(t, y0.q, y0.omega, args), y0.omega)
        y1 = ComponentState(q1, omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

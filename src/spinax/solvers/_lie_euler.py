"""Lie–Euler: the first-order Lie-group method on S³ × R³."""

import diffrax as dfx

from ..models import State
from ._base import AbstractRotationSolver, omega_dot, step_size
from ._lie import translate


class LieEuler(AbstractRotationSolver):
    """Lie–Euler (order 1): ``q₁ = q₀ ⊗ Exp(h ω₀)``, ``ω₁ = ω₀ + h ω̇(t₀, q₀, ω₀)``.

    The forward Euler method in the Lie algebra (Crouch & Grossman, J. Nonlinear Sci. 3, 1
    (1993); integrators.md §5): the quaternion stays on the unit sphere to round-off, and it
    is the "direct Euler" of DEM codes with the exact exponential. One torque evaluation per
    step, at the start (torque frozen during the step). Stable for damping only while
    ``γ h < 2`` (forward Euler's interval).
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        h = step_size(terms, t0, t1, y0.omega)
        q1 = translate(y0.q, h * y0.omega)
        omega1 = y0.omega + h * omega_dot(terms, t0, y0.q, y0.omega, args)
        y1 = State(q1, omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

"""CG3: the third-order Crouch–Grossman method."""

import diffrax as dfx

from .._components import axpy, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at, step_size
from ._lie import translate

# Owren & Marthinsen, BIT 39, 116 (1999), the 3-stage order-3 Crouch–Grossman coefficients.
_C2, _C3 = 3 / 4, 17 / 24
_A21, _A31, _A32 = 3 / 4, 119 / 216, 17 / 108
_B1, _B2, _B3 = 13 / 51, -2 / 3, 24 / 17


class CrouchGrossman3(AbstractRotationSolver):
    """Crouch–Grossman method of order 3 (3 stages, 6 exponentials).

    Stage orientations are products of exponentials of the stage angular velocities ``Wᵢ``:
    ``Q₂ = q₀ ⊗ Exp(h a₂₁ W₁)``, ``Q₃ = q₀ ⊗ Exp(h a₃₁ W₁) ⊗ Exp(h a₃₂ W₂)``,
    ``q₁ = q₀ ⊗ Exp(h b₁ W₁) ⊗ Exp(h b₂ W₂) ⊗ Exp(h b₃ W₃)``; ω follows the same tableau as an
    ordinary Runge–Kutta method (Crouch & Grossman, J. Nonlinear Sci. 3, 1 (1993);
    coefficients ``c = (0, 3/4, 17/24)``, ``a₂₁ = 3/4``, ``a₃₁ = 119/216``, ``a₃₂ = 17/108``,
    ``b = (13/51, −2/3, 24/17)`` from Owren & Marthinsen, BIT 39, 116 (1999), whose order the
    solver battery measures). Three torque evaluations per step.
    """

    def order(self, terms):
        return 3

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, t_start = body_at(terms, t0)
        h = step_size(terms, t0, t1, y0)
        dt = t1 - t0
        q0, w1 = y0.q, y0.omega
        a1 = body.omega_dot(t_start, q0, w1, args)
        q2, w2 = translate(q0, scale(h * _A21, w1)), axpy(h * _A21, a1, w1)
        a2 = body.omega_dot(body_at(terms, t0 + _C2 * dt)[1], q2, w2, args)
        q3 = translate(translate(q0, scale(h * _A31, w1)), scale(h * _A32, w2))
        w3 = tuple(w + h * (_A31 * a + _A32 * b) for w, a, b in zip(w1, a1, a2, strict=True))
        a3 = body.omega_dot(body_at(terms, t0 + _C3 * dt)[1], q3, w3, args)
        q1 = q0
        for b, w in ((_B1, w1), (_B2, w2), (_B3, w3)):
            q1 = translate(q1, scale(h * b, w))
        omega1 = tuple(
            w + h * (_B1 * a + _B2 * b + _B3 * c) for w, a, b, c in zip(w1, a1, a2, a3, strict=True)
        )
        y1 = ComponentState(q1, omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

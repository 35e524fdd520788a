"""CF4: the commutator-free Lie-group method of order 4."""

import diffrax as dfx

from ..models import State
from ._base import AbstractRotationSolver, omega_dot, step_size
from ._lie import translate


class CommutatorFree4(AbstractRotationSolver):
    """Commutator-free method of Celledoni, Marthinsen & Owren (order 4, 4 stages, 5 exps).

    With ``F(y) = (ω, ω̇)`` and ``y·(σ, δ) = (q ⊗ Exp(σ), ω + δ)`` (right action):
    ``Y₂ = y₀·(h/2)F₁``, ``Y₃ = y₀·(h/2)F₂``, ``Y₄ = Y₂·h(F₃ − F₁/2)``,
    ``y₁ = y₀·(h/12)(3F₁ + 2F₂ + 2F₃ − F₄)·(h/12)(−F₁ + 2F₂ + 2F₃ + 3F₄)``
    (Celledoni, Marthinsen & Owren, Future Gener. Comput. Syst. 19, 341 (2003), the order-4
    scheme; integrators.md §5). No dexp⁻¹ and no commutators; the ω part is classical RK4.
    Four torque evaluations at their stage times ``(0, ½, ½, 1) h``.
    """

    def order(self, terms):
        return 4

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        h = step_size(terms, t0, t1, y0.omega)
        t_half = t0 + (t1 - t0) / 2
        q0, w0 = y0.q, y0.omega
        a1 = omega_dot(terms, t0, q0, w0, args)
        q2, w2 = translate(q0, h / 2 * w0), w0 + h / 2 * a1
        a2 = omega_dot(terms, t_half, q2, w2, args)
        q3, w3 = translate(q0, h / 2 * w2), w0 + h / 2 * a2
        a3 = omega_dot(terms, t_half, q3, w3, args)
        q4, w4 = translate(q2, h * (w3 - w0 / 2)), w0 + h * a3
        a4 = omega_dot(terms, t1, q4, w4, args)
        q_mid = translate(q0, h / 12 * (3 * w0 + 2 * w2 + 2 * w3 - w4))
        q1 = translate(q_mid, h / 12 * (-w0 + 2 * w2 + 2 * w3 + 3 * w4))
        y1 = State(q1, w0 + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4))
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

"""CF4: the commutator-free Lie-group method of order 4."""

import diffrax as dfx

from .._components import axpy, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at, step_size
from ._lie import translate


class CommutatorFree4(AbstractRotationSolver):
    """Commutator-free method of Celledoni, Marthinsen & Owren (order 4, 4 stages, 5 exps).

    With ``F(y) = (ω, ω̇)`` and ``y·(σ, δ) = (q ⊗ Exp(σ), ω + δ)`` (right action):
    ``Y₂ = y₀·(h/2)F₁``, ``Y₃ = y₀·(h/2)F₂``, ``Y₄ = Y₂·h(F₃ − F₁/2)``,
    ``y₁ = y₀·(h/12)(3F₁ + 2F₂ + 2F₃ − F₄)·(h/12)(−F₁ + 2F₂ + 2F₃ + 3F₄)``
    (Celledoni, Marthinsen & Owren, Future Gener. Comput. Syst. 19, 341 (2003), the order-4
    scheme). No dexp⁻¹ and no commutators; the ω part is classical RK4. Four torque
    evaluations at their stage times ``(0, ½, ½, 1) h``.
    """

    def order(self, terms):
        return 4

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, t_start = body_at(terms, t0)
        t_half = body_at(terms, t0 + (t1 - t0) / 2)[1]
        t_end = body_at(terms, t1)[1]
        h = step_size(terms, t0, t1, y0)
        q0, w0 = y0.q, y0.omega
        a1 = body.omega_dot(t_start, q0, w0, args)
        q2, w2 = translate(q0, scale(h / 2, w0)), axpy(h / 2, a1, w0)
        a2 = body.omega_dot(t_half, q2, w2, args)
        q3, w3 = translate(q0, scale(h / 2, w2)), axpy(h / 2, a2, w0)
        a3 = body.omega_dot(t_half, q3, w3, args)
        sigma4 = tuple(h * (c - a / 2) for a, c in zip(w0, w3, strict=True))
        q4, w4 = translate(q2, sigma4), axpy(h, a3, w0)
        a4 = body.omega_dot(t_end, q4, w4, args)
        ws = tuple(zip(w0, w2, w3, w4, strict=True))
        first = tuple(h / 12 * (3 * a + 2 * b + 2 * c - d) for a, b, c, d in ws)
        second = tuple(h / 12 * (-a + 2 * b + 2 * c + 3 * d) for a, b, c, d in ws)
        q1 = translate(translate(q0, first), second)
        omega1 = tuple(
            w + h / 6 * (a + 2 * b + 2 * c + d)
            for w, a, b, c, d in zip(w0, a1, a2, a3, a4, strict=True)
        )
        y1 = ComponentState(q1, omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

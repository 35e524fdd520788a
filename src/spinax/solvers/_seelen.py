"""Seelen, Padding & Kuipers (2016): the improved PCDM leapfrog (reconstructed)."""

import diffrax as dfx
import jax.numpy as jnp

from .._components import axpy, exp, multiply, rotate, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at, restart_if_jumped, step_size
from ._lie import translate


class Seelen(AbstractRotationSolver):
    """**Reconstructed**: the improved quaternion integration scheme of L. J. H. Seelen,
    J. T. Padding & J. A. M. Kuipers, Acta Mech. (2016), doi 10.1007/s00707-016-1670-x.
    The step below was rebuilt from a third-party implementation labelled "improved PCDM
    leapfrog"; it has not been checked against the
    paper. With q and ω at half steps and ``f(ω, T) = I⁻¹ (T − ω × I ω)``:

    1. ``ω_¾ = ω_{n+½} + (h/4) ω̇_n``; predictor ``q'_{n+1} = q_{n+½} ⊗ Exp((h/2) ω_¾)``;
    2. ``ω'_{n+1} = ω_{n+½} + (h/2) ω̇_n``;
    3. the torque at ``(t_{n+1}, q'_{n+1}, ω'_{n+1})``, ``ω̇_{n+1} = f(ω'_{n+1}, T_{n+1})``;
    4. ``ω_{n+3/2} = ω_{n+½} + h ω̇_{n+1}``, ``q_{n+3/2} = Exp(h R(q'_{n+1}) ω'_{n+1}) ⊗ q_{n+½}``.

    Second order in q and ω (the solver battery measures it), one torque evaluation per step
    at the whole step, unit norm by construction. ``solver_state`` holds ``(q_{n+½}, ω_{n+½},
    ω̇_n)`` (component tuples) and the offset ``δ`` of the half step after ``t_n``; for
    unequal steps the predictor spans ``h − δ``. The user sees the synchronous predictor
    ``(q'_n, ω'_n)``, the state the torque is evaluated at. Start: ``init`` takes the first
    half step with the same predictor, ``ω_½ = ω₀ + (h/2) ω̇₀`` and
    ``q_½ = q₀ ⊗ Exp((h/2)(ω₀ + (h/4) ω̇₀))``.
    """

    def order(self, terms):
        return 2

    def init(self, terms, t0, t1, y0: ComponentState, args):
        return _seelen_start(terms, t0, t1, y0, args)

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        h = step_size(terms, t0, t1, y0)
        q_half, omega_half, omega_dot, offset = restart_if_jumped(
            made_jump, lambda: _seelen_start(terms, t0, t1, y0, args), solver_state
        )
        span = h - offset
        q1 = translate(q_half, scale(span, axpy(span / 2, omega_dot, omega_half)))
        omega1 = axpy(span, omega_dot, omega_half)
        body, t = body_at(terms, t1, args)
        omega_dot = body.omega_dot(t, q1, omega1, args)
        kick = span + h / 2
        rotation = exp(scale(kick, rotate(q1, omega1)))
        state = (
            multiply(rotation, q_half),
            axpy(kick, omega_dot, omega_half),
            omega_dot,
            jnp.asarray(h / 2, offset.dtype),
        )
        y1 = ComponentState(q1, omega1)
        return y1, None, dict(y0=y0, y1=y1), state, dfx.RESULTS.successful


def _seelen_start(terms, t0, t1, y0: ComponentState, args):
    """``(q_½, ω_½, ω̇₀, h/2)``: the predictor of step 1 over the first half step."""
    body, t = body_at(terms, t0, args)
    h = step_size(terms, t0, t1, y0)
    omega_dot = body.omega_dot(t, y0.q, y0.omega, args)
    q_half = translate(y0.q, scale(h / 2, axpy(h / 4, omega_dot, y0.omega)))
    return q_half, axpy(h / 2, omega_dot, y0.omega), omega_dot, h / 2

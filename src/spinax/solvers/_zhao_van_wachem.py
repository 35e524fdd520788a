"""Zhao & van Wachem (2013): the predictor-corrector direct multiplication method (PCDM)."""

import diffrax as dfx

from .._components import axpy, exp, multiply, rotate, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at
from ._dem_common import explicit_start
from ._lie import translate, unit_in_float32


class ZhaoVanWachem(AbstractRotationSolver):
    """PCDM (F. Zhao & B. G. M. van Wachem, Acta Mech. 224, 3091 (2013); the form of
    QuaternionIntegrator.jl and Kratos' ``QuaternionIntegrationScheme``).
    Synchronous; with ``f(ω, T) = I⁻¹ (T − ω × I ω)`` in the body frame:

    1. ``ω̇₀ = f(ω₀, T(t₀, q₀, ω₀))``; ``ω_¼ = ω₀ + (h/4) ω̇₀``, ``ω_½ = ω₀ + (h/2) ω̇₀``;
    2. predictor ``q_½ = Exp((h/2) R(q₀) ω_¼) ⊗ q₀ = q₀ ⊗ Exp((h/2) ω_¼)``;
    3. ``ω̇_½ = f(ω_½, T(t_½, q_½, ω_½))``;
    4. corrector ``q₁ = Exp(h R(q_½) ω_½) ⊗ q₀``; ``ω₁ = ω₀ + h ω̇_½``.

    Second order, unit norm by construction (kept unit in float32, ``unit_in_float32``), not
    symplectic (energy drifts). The torque is evaluated twice per step, at ``t₀`` and at the
    predicted half step, as the method is formulated; DEM codes that reuse the ``t₀`` torque
    in step 3 (the inconsistency Seelen et al. 2016 point out) are first order in ω under a
    varying torque.
    """

    def order(self, terms):
        return 2

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, h, _, omega_dot = explicit_start(terms, t0, t1, y0, args)
        omega_half = axpy(h / 2, omega_dot, y0.omega)
        q_half = translate(y0.q, scale(h / 2, axpy(h / 4, omega_dot, y0.omega)))
        t_half = body_at(terms, (t0 + t1) / 2)[1]
        omega_dot_half = body.omega_dot(t_half, q_half, omega_half, args)
        rotation = exp(scale(h, rotate(q_half, omega_half)))
        q1 = unit_in_float32(multiply(rotation, y0.q))
        y1 = ComponentState(q1, axpy(h, omega_dot_half, y0.omega))
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

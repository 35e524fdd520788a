"""Zhao & van Wachem (2013): the predictor-corrector direct multiplication method (PCDM)."""

import diffrax as dfx

from .. import quaternion
from ..models import State, euler_equations
from ._base import AbstractRotationSolver, BodyAccess, step_size
from ._lie import translate


class ZhaoVanWachem(AbstractRotationSolver):
    """PCDM (F. Zhao & B. G. M. van Wachem, Acta Mech. 224, 3091 (2013); the form of
    QuaternionIntegrator.jl and Kratos' ``QuaternionIntegrationScheme``; integrators.md §4.6).
    Synchronous; with ``f(ω, T) = I⁻¹ (T − ω × I ω)`` in the body frame:

    1. ``ω̇₀ = f(ω₀, T(t₀, q₀, ω₀))``; ``ω_¼ = ω₀ + (h/4) ω̇₀``, ``ω_½ = ω₀ + (h/2) ω̇₀``;
    2. predictor ``q_½ = Exp((h/2) R(q₀) ω_¼) ⊗ q₀ = q₀ ⊗ Exp((h/2) ω_¼)``;
    3. ``ω̇_½ = f(ω_½, T(t_½, q_½, ω_½))``;
    4. corrector ``q₁ = Exp(h R(q_½) ω_½) ⊗ q₀``; ``ω₁ = ω₀ + h ω̇_½``.

    Second order, unit norm by construction, not symplectic (energy drifts). The torque is
    evaluated twice per step, at ``t₀`` and at the predicted half step, as the method is
    formulated; DEM codes that reuse the ``t₀`` torque in step 3 (the inconsistency Seelen et
    al. 2016 point out) are first order in ω under a varying torque.
    """

    def order(self, terms):
        return 2

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        access = BodyAccess(terms)
        inertia = access.body.inertia
        h = step_size(terms, t0, t1, y0.omega)
        omega_dot = euler_equations(inertia, y0.omega, access.torque(t0, y0.q, y0.omega, args))
        omega_half = y0.omega + (h / 2) * omega_dot
        q_half = translate(y0.q, (h / 2) * (y0.omega + (h / 4) * omega_dot))
        torque_half = access.torque((t0 + t1) / 2, q_half, omega_half, args)
        omega_dot_half = euler_equations(inertia, omega_half, torque_half)
        rotation = quaternion.from_rotvec(h * quaternion.rotate(q_half, omega_half))
        y1 = State(quaternion.multiply(rotation, y0.q), y0.omega + h * omega_dot_half)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

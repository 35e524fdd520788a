"""Buss (2000): the augmented second-order orientation update, in PFC's and del Valle's form."""

import diffrax as dfx

from .._components import axpy, cross, exp, multiply, rotate_inverse, scale
from ..models import ComponentState
from ._base import AbstractRotationSolver, kick
from ._dem_common import explicit_start
from ._lie import unit_in_float32


class Buss(AbstractRotationSolver):
    """Buss's augmented second-order method (S. R. Buss, "Accurate and efficient simulation of
    rigid-body rotations", J. Comput. Phys. 164, 377 (2000)) in the form of the PFC manual and
    del Valle et al. (2024), all in the global frame:

    ``ω̄ = ω + (h/2) ω̇ + (h²/12) ω̇ × ω``, ``q₁ = Exp(h ω̄) ⊗ q₀``, ``L₁ = L₀ + h T^G₀``,
    ``ω₁ = I⁻¹ R(q₁)ᵀ L₁``,

    with ``ω = R ω^B``, ``ω̇ = R I⁻¹ (T^B − ω^B × I ω^B)`` at ``(t₀, q₀, ω₀)`` and
    ``L^G = R I ω^B``. Computed in the body frame of ``q₀``, which is the same arithmetic
    rotated by ``R(q₀)ᵀ``: ``q₁ = q₀ ⊗ Exp(h ω̄^B)`` and ``ω₁ = I⁻¹ Exp(h ω̄^B)ᵀ (I ω₀ + h T^B₀)``;
    it never converts through ``q`` itself, so round-off in ``|q|`` (which such conversions
    would amplify, 1e7 steps at dt = 1e-7) cannot reach ω.

    Buss's paper gives the orientation update; how ``L`` is advanced under a torque is not
    stated there or in the PFC manual, and del Valle et al. take forward Euler, ``L₁ = L₀ +
    h T^G₀``, which we follow. Their notebook's code weights the correction by ``(h/4)²``
    where its text (and Buss) have ``h²/12``; we use ``h²/12``. Hence the orders: **first order**
    with a torque (the Euler update of ``L``; slope 1 in del Valle et al.'s benchmark), second
    order for a torque-free body (``L`` is then exact). Unit norm by construction; one torque
    evaluation per step, at ``(t₀, q₀, ω₀)``, frozen during the step. In float32 ``q₁`` is kept
    unit (``unit_in_float32``).
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, h, torque, omega_dot = explicit_start(terms, t0, t1, y0, args)
        correction = cross(omega_dot, y0.omega)
        omega_bar = axpy(h * h / 12, correction, axpy(h / 2, omega_dot, y0.omega))
        rotation = exp(scale(h, omega_bar))
        momentum = kick(body.inertia.apply(y0.omega), torque, h)
        omega1 = body.inertia.solve(rotate_inverse(rotation, momentum))
        y1 = ComponentState(unit_in_float32(multiply(y0.q, rotation)), omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

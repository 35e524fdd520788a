"""Buss (2000): the augmented second-order orientation update, in PFC's and del Valle's form."""

import diffrax as dfx

from .. import quaternion
from .._math import cross
from ..models import State, euler_equations
from ._base import AbstractRotationSolver, BodyAccess, step_size
from ._dem_common import momentum_global, omega_from_momentum


class Buss(AbstractRotationSolver):
    """Buss's augmented second-order method (S. R. Buss, "Accurate and efficient simulation of
    rigid-body rotations", J. Comput. Phys. 164, 377 (2000)) in the form of the PFC manual and
    del Valle et al. (2024), all in the global frame:

    ``ω̄ = ω + (h/2) ω̇ + (h²/12) ω̇ × ω``, ``q₁ = Exp(h ω̄) ⊗ q₀``, ``L₁ = L₀ + h T^G₀``,
    ``ω₁ = I⁻¹ R(q₁)ᵀ L₁``,

    with ``ω = R ω^B`` and ``ω̇ = R I⁻¹ (T^B − ω^B × I ω^B)`` at ``(t₀, q₀, ω₀)`` (the global
    form ``I_G⁻¹ (T^G − ω × L^G)`` of the same vector) and ``L^G = R I ω^B``.

    Buss's paper gives the orientation update; how ``L`` is advanced under a torque is not
    stated there or in the PFC manual, and del Valle et al. take forward Euler, ``L₁ = L₀ +
    h T^G₀``, which we follow. Their notebook's code weights the correction by ``(h/4)²``
    where its text (and Buss) have ``h²/12``; we use ``h²/12``. Hence the orders: **first order**
    with a torque (the Euler update of ``L``; slope 1 in del Valle et al.'s benchmark), second
    order for a torque-free body (``L`` is then exact). Unit norm by construction; one torque
    evaluation per step, at ``(t₀, q₀, ω₀)``, frozen during the step.
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        access = BodyAccess(terms)
        inertia = access.body.inertia
        h = step_size(terms, t0, t1, y0.omega)
        torque = access.torque(t0, y0.q, y0.omega, args)
        omega = quaternion.rotate(y0.q, y0.omega)
        omega_dot = quaternion.rotate(y0.q, euler_equations(inertia, y0.omega, torque))
        omega_bar = omega + (h / 2) * omega_dot + (h * h / 12) * cross(omega_dot, omega)
        q1 = quaternion.multiply(quaternion.from_rotvec(h * omega_bar), y0.q)
        momentum = momentum_global(inertia, y0.q, y0.omega) + h * quaternion.rotate(y0.q, torque)
        y1 = State(q1, omega_from_momentum(inertia, q1, momentum))
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

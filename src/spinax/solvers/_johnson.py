"""Johnson, Williams & Cook (2008), as reconstructed by del Valle et al. (2024) from PFC."""

import diffrax as dfx

from .. import quaternion
from ..models import State
from ._base import AbstractRotationSolver, BodyAccess, step_size
from ._dem_common import momentum_global, omega_from_momentum


class Johnson(AbstractRotationSolver):
    """**Reconstructed**: the quaternion scheme of S. M. Johnson, J. R. Williams & B. K. Cook,
    Int. J. Numer. Meth. Engng 74, 1303 (2008), in the form del Valle et al. (2024) benchmark
    as "Johnson" (their notebook ``Rotational_Algorithms_Comparison``, following the PFC
    manual). The paper's own update formulas could not be retrieved (integrators.md §4.5), so
    this is that reading, not a check against the paper:

    1. classical RK4 on ``q̇ = ½ [0, ω^G(q)] ⊗ q`` with ``ω^G(q) = R(q) I⁻¹ R(q)ᵀ L^G₀`` (the
       global angular momentum ``L^G₀ = R(q₀) I ω₀`` frozen over the stages, as in PFC), then
       ``q₁ = normalize(q)``;
    2. ``L^G₁ = L^G₀ + h T^G₁`` with the torque at the new orientation,
       ``T^G₁ = R(q₁) T^B(t₁, q₁, I⁻¹ R(q₁)ᵀ L^G₀)``; ``ω₁ = I⁻¹ R(q₁)ᵀ L^G₁``.

    (The paper is said to use a second-order predictor-corrector for ``L``; del Valle et al.
    use the Euler update above, which we follow.) Orders: **first order** with a torque (slope 1
    in their benchmark), fourth order for a torque-free body (``L^G`` is then exact and step 1
    is RK4 on an autonomous ODE in q alone). ``|q| = 1`` by renormalisation. One torque
    evaluation per step, at the end of the step.
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        access = BodyAccess(terms)
        inertia = access.body.inertia
        h = step_size(terms, t0, t1, y0.omega)
        momentum = momentum_global(inertia, y0.q, y0.omega)

        def rate(q):
            # ½ [0, ω^G] ⊗ q = ½ q ⊗ [0, I⁻¹ R(q̂)ᵀ L^G] for a stage q off the unit sphere
            omega = omega_from_momentum(inertia, quaternion.normalize(q), momentum)
            return quaternion.kinematics(q, omega)

        k1 = rate(y0.q)
        k2 = rate(y0.q + (h / 2) * k1)
        k3 = rate(y0.q + (h / 2) * k2)
        k4 = rate(y0.q + h * k3)
        q1 = quaternion.normalize(y0.q + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4))
        torque = access.torque(t1, q1, omega_from_momentum(inertia, q1, momentum), args)
        momentum = momentum + h * quaternion.rotate(q1, torque)
        y1 = State(q1, omega_from_momentum(inertia, q1, momentum))
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

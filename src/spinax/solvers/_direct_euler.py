"""Direct Euler: the forward-Euler rotation update of DEM codes."""

import diffrax as dfx

from .._components import axpy
from ..models import ComponentState
from ._base import AbstractRotationSolver
from ._dem_common import euler_quaternion_step, explicit_start


class DirectEuler(AbstractRotationSolver):
    """Direct Euler (order 1), as compared by del Valle et al. (2024):

    ``ω₁ = ω₀ + h I⁻¹ (T₀ − ω₀ × I ω₀)``, then ``q₁ = normalize(q₀ + h · ½ q₀ ⊗ [0, ω₁])``.

    The quaternion update uses the *new* body-frame ω, as in del Valle et al.'s reference
    implementation (the ``Direct_Euler_step`` of their notebook ``Rotational_Algorithms_Comparison``
    in github.com/cdelv/AlgorithmsForRotationalMotion; the scheme of MFIX-DEM, BlazeDEM and EDEM's
    default); the quaternion is renormalised every step, so ``|q| = 1`` to round-off by
    projection, not by construction. One torque evaluation per step, at ``(t₀, q₀, ω₀)``: the
    torque is frozen during the step. Compare ``LieEuler``, which uses the exact exponential.
    """

    def order(self, terms):
        return 1

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        _, h, _, omega_dot = explicit_start(terms, t0, t1, y0, args)
        omega1 = axpy(h, omega_dot, y0.omega)
        y1 = ComponentState(euler_quaternion_step(y0.q, omega1, h), omega1)
        return y1, None, dict(y0=y0, y1=y1), None, dfx.RESULTS.successful

"""LAMMPS ``fix rigid``: velocity-Verlet kicks of L^G and a Richardson-extrapolated quaternion."""

import diffrax as dfx

from .. import quaternion
from ..models import State
from ._base import AbstractRotationSolver, BodyAccess, step_size
from ._dem_common import (
    euler_quaternion_step,
    momentum_global,
    omega_from_momentum,
    restart_if_jumped,
)


class Richardson(AbstractRotationSolver):
    """The rotation update of LAMMPS ``fix rigid`` / ``fix rigid/small`` / ``fix nve/asphere``
    (``MathExtra::richardson`` in ``src/math_extra.cpp``; integrators.md §4.1). With the global
    angular momentum ``L^G`` and ``ω^B(q) = I⁻¹ R(q)ᵀ L^G``:

    1. half kick ``L ← L^G_n + (h/2) T^G_n``;
    2. ``q_full = normalize(q_n + h · ½ q_n ⊗ [0, ω^B(q_n)])``;
    3. ``q_half = normalize(q_n + (h/2) · ½ q_n ⊗ [0, ω^B(q_n)])``, then
       ``q_half ← normalize(q_half + (h/2) · ½ q_half ⊗ [0, ω^B(q_half)])``;
    4. ``q_{n+1} = normalize(2 q_half − q_full)`` (Richardson extrapolation);
    5. torque at ``(t_{n+1}, q_{n+1})``, half kick ``L^G_{n+1} = L + (h/2) T^G_{n+1}``.

    Second order (integrators.md measured 1.95–2.2), not symplectic (energy drifts; the LAMMPS
    manual recommends the ``/nve`` NO_SQUISH styles for energy conservation). ``|q| = 1`` by
    renormalisation. As in LAMMPS the end-of-step torque is reused for the next half kick
    (first same as last), so one torque evaluation per step: ``solver_state`` holds ``T^G_n``
    (recomputed after a jump). The torque at ``t_{n+1}`` sees ``ω^B = I⁻¹ R(q_{n+1})ᵀ L``, the
    half-kicked momentum, as a velocity-Verlet force loop does.
    """

    def order(self, terms):
        return 2

    def init(self, terms, t0, t1, y0: State, args):
        return _torque_global(terms, t0, y0, args)

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        inertia = BodyAccess(terms).body.inertia
        h = step_size(terms, t0, t1, y0.omega)
        torque = restart_if_jumped(
            made_jump, lambda: _torque_global(terms, t0, y0, args), solver_state
        )
        momentum = momentum_global(inertia, y0.q, y0.omega) + (h / 2) * torque

        def omega(q):
            return omega_from_momentum(inertia, q, momentum)

        q_full = euler_quaternion_step(y0.q, omega(y0.q), h)
        q_half = euler_quaternion_step(y0.q, omega(y0.q), h / 2)
        q_half = euler_quaternion_step(q_half, omega(q_half), h / 2)
        q1 = quaternion.normalize(2 * q_half - q_full)
        torque1 = _torque_global(terms, t1, State(q1, omega(q1)), args)
        momentum = momentum + (h / 2) * torque1
        y1 = State(q1, omega_from_momentum(inertia, q1, momentum))
        return y1, None, dict(y0=y0, y1=y1), torque1, dfx.RESULTS.successful


def _torque_global(terms, t, y: State, args):
    """``T^G = R T^B(t, q, ω)``."""
    return quaternion.rotate(y.q, BodyAccess(terms).torque(t, y.q, y.omega, args))

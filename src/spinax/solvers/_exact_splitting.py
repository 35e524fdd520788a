"""Strang splitting with the exact torque-free flow."""

from ..exact import free_motion
from ..models import RigidBody, State
from ._splitting import AbstractSplitting


class ExactFreeSplitting(AbstractSplitting):
    """Half kick, exact free rigid-body flow over ``h``, half kick (order 2).

    The free flow is ``spinax.exact.free_motion`` (Jacobi elliptic functions, Celledoni,
    Fassò, Säfström & Zanna, SIAM J. Sci. Comput. 30, 2084 (2008), as corrected in
    integrators.md §6), so a torque-free body is integrated exactly at any step size and the
    only splitting error comes from the torque. Symplectic and reversible for torques that
    depend on ``(t, q)`` only (Celledoni et al. 2008); one torque evaluation per step (see
    ``AbstractSplitting``), one elliptic-function evaluation per body and step.
    """

    def order(self, terms):
        return 2

    def flow(self, body: RigidBody, h, q, omega):
        free = free_motion(body.inertia, State(q, omega), h)
        return free.q, free.omega

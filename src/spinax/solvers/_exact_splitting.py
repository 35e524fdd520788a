"""Strang splitting with the exact torque-free flow."""

from .._components import stack, unstack
from ..exact import free_motion
from ..models import ComponentBody, State
from ._splitting import AbstractSplitting


def exact_free_drift(body: ComponentBody, h, q, omega):
    """The exact free flow over ``h`` from ``(q, ω)`` (``spinax.exact.free_motion``, which
    works on ``State`` arrays: the components are stacked for it and unstacked after)."""
    free = free_motion(body.body.inertia, State(stack(q), stack(omega)), h)
    return unstack(free.q), unstack(free.omega)


class ExactFreeSplitting(AbstractSplitting):
    """Half kick, exact free rigid-body flow over ``h``, half kick (order 2).

    The free flow is ``spinax.exact.free_motion`` (Jacobi elliptic functions, Celledoni,
    Fassò, Säfström & Zanna, SIAM J. Sci. Comput. 30, 2084 (2008)), so a torque-free body is
    integrated exactly at any step size and the only splitting error comes from the torque.
    Symplectic and reversible for torques that depend on ``(t, q)`` only (Celledoni et al.
    2008); one torque evaluation per step (see ``AbstractSplitting``), one elliptic-function
    evaluation per body and step.
    """

    def order(self, terms):
        return 2

    def drift(self, body: ComponentBody, h, q, momentum):
        q, omega = exact_free_drift(body, h, q, body.inertia.solve(momentum))
        return q, body.inertia.apply(omega)

"""Strang splitting with the exact torque-free flow."""

from ..exact import free_flow
from ..models import ComponentBody
from ._lie import unit_in_float32
from ._splitting import AbstractSplitting


class ExactFreeSplitting(AbstractSplitting):
    """Half kick, exact free rigid-body flow over ``h``, half kick (order 2).

    The free flow is that of ``spinax.exact.free_motion`` on ``(q, L^B)`` directly
    (``free_flow``: Jacobi elliptic functions, Celledoni,
    Fassò, Säfström & Zanna, SIAM J. Sci. Comput. 30, 2084 (2008)), so a torque-free body is
    integrated exactly at any step size and the only splitting error comes from the torque.
    Symplectic and reversible for torques that depend on ``(t, q)`` only (Celledoni et al.
    2008); one torque evaluation per step (see ``AbstractSplitting``), one elliptic-function
    evaluation per body and step.
    """

    def order(self, terms):
        return 2

    def drift(self, body: ComponentBody, h, q, momentum):
        q, momentum, _ = free_flow(body.inertia.principal, q, momentum)(h)
        return unit_in_float32(q), momentum  # float32: see unit_in_float32

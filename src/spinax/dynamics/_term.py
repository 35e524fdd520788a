"""``RigidBodyTerm``: the rigid-body ODE as a diffrax term that exposes the body."""

import diffrax as dfx
import equinox as eqx

from ..models import ComponentBody, ComponentState, RigidBody, State
from ._vector_field import vector_field


class BodyQuery(eqx.Module):
    """Passed as ``y`` to ``RigidBodyTerm.vf``, it asks for the body instead of a rate.

    ``terms.vf(t, BodyQuery(), args)`` returns ``(ComponentBody, t)`` with ``t`` the physical
    time. This is how structure-aware solvers reach the body through the terms diffrax hands
    them: diffrax wraps every term (and maps a backward run's times back to physical times) in
    ``vf``, its public interface, so the query needs no knowledge of the wrapper.
    """


class RigidBodyTerm(dfx.ODETerm):
    """The term ``d y = f(t, y, body) dt`` for ``diffrax.diffeqsolve``.

    A ``diffrax.ODETerm`` (so every diffrax ODE solver, explicit or implicit, and the PID
    controller's initial step selection treat it as one) for either layout of the state:

    * ``y = spinax.ComponentState`` (what ``spinax.integrate`` steps, and what the
      ``spinax.solvers`` expect): ``vf`` is ``ComponentBody.rates``, elementwise on the
      components with the inertia's loop invariants computed once, here;
    * ``y = spinax.State``: ``vf`` is ``spinax.vector_field``.

    ``contr(t0, t1) = t1 − t0``; ``prod(vf, dt)`` scales every leaf. ``vf(t, BodyQuery(),
    args)`` returns ``(ComponentBody, t)`` (see ``BodyQuery``).

    Attributes:
        body: the rigid body (inertia and torque law).
        components: ``body.components()``.
    """

    body: RigidBody
    components: ComponentBody

    def __init__(self, body: RigidBody):
        if not isinstance(body, RigidBody):
            raise ValueError(f"RigidBodyTerm needs a spinax.RigidBody; got {type(body)}")
        self.body = body
        self.components = body.components()
        self.vector_field = vector_field

    def vf(self, t, y, args):
        if isinstance(y, ComponentState):
            return self.components.rates(t, y, args)
        if isinstance(y, BodyQuery):
            return self.components, t
        if isinstance(y, State):
            return vector_field(t, y, self.body, args)
        raise ValueError(
            f"RigidBodyTerm: y must be a spinax.ComponentState or a spinax.State; got {type(y)}"
        )

"""``RigidBodyTerm``: the rigid-body ODE as a diffrax term that exposes the body."""

import diffrax as dfx

from ..models import RigidBody
from ._vector_field import vector_field


class RigidBodyTerm(dfx.ODETerm):
    """The term ``d State = vector_field(t, State, body) dt`` for ``diffrax.diffeqsolve``.

    A ``diffrax.ODETerm`` (so every diffrax ODE solver, explicit or implicit, and the PID
    controller's initial step selection treat it as one) whose vector field is fixed to
    ``spinax.vector_field``, with the body kept as ``.body`` for structure-aware solvers
    (``spinax.solvers``). ``y`` is a ``spinax.State``; ``contr(t0, t1) = t1 − t0``;
    ``prod(vf, dt)`` scales every leaf.

    Attributes:
        body: the rigid body (inertia and torque law).
    """

    body: RigidBody

    def __init__(self, body: RigidBody):
        if not isinstance(body, RigidBody):
            raise ValueError(f"RigidBodyTerm needs a spinax.RigidBody; got {type(body)}")
        self.body = body
        self.vector_field = vector_field

    def vf(self, t, y, args):
        return vector_field(t, y, self.body, args)

"""``RigidBodyTerm``: the rigid-body ODE as a diffrax term that exposes the body."""

import abc

import diffrax as dfx
from jaxtyping import Array, Real

from ..models import ComponentBody, ComponentState, RigidBody, State
from ._vector_field import vector_field


class AbstractBodyTerm(dfx.AbstractTerm):
    """A diffrax term that holds a rigid body: the term the spinax solvers declare.

    Every ``spinax.solvers.AbstractRotationSolver`` has ``term_structure = AbstractBodyTerm``,
    so ``diffrax.diffeqsolve`` rejects any other term (a plain ``diffrax.ODETerm``, say) with
    its own ``TermAndSolverIncompatible`` before the first step. The solvers read the body
    (its inertia and torque law) from ``body_at`` instead of only evaluating ``vf``.

    A term that wraps a body term and changes its time (a clock) subclasses this too, and
    maps the time in ``body_at`` as it does in ``vf``.
    """

    @abc.abstractmethod
    def body_at(self, t: Real[Array, ""]) -> tuple[ComponentBody, Real[Array, ""]]:
        """``(body, t_physical)``: the body and the physical time of the term's time ``t``
        (the time its ``vf(t, y, args)`` evaluates the torque at)."""


class RigidBodyTerm(dfx.ODETerm, AbstractBodyTerm):
    """The term ``d y = f(t, y, body) dt`` for ``diffrax.diffeqsolve``.

    A ``diffrax.ODETerm`` (so every diffrax ODE solver, explicit or implicit, and the PID
    controller's initial step selection treat it as one) for either layout of the state:

    * ``y = spinax.ComponentState`` (what ``spinax.integrate`` steps, and what the
      ``spinax.solvers`` expect): ``vf`` is ``ComponentBody.rates``, elementwise on the
      components with the inertia's loop invariants computed once, here;
    * ``y = spinax.State``: ``vf`` is ``spinax.vector_field``.

    ``contr(t0, t1) = t1 − t0``; ``prod(vf, dt)`` scales every leaf. ``body_at(t)`` is
    ``(components, t)`` (``AbstractBodyTerm``).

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
        if isinstance(y, State):
            return vector_field(t, y, self.body, args)
        raise ValueError(
            f"RigidBodyTerm: y must be a spinax.ComponentState or a spinax.State; got {type(y)}"
        )

    def body_at(self, t):
        return self.components, t

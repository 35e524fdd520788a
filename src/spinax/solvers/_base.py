"""What every spinax rotation solver shares: the diffrax plumbing and access to the body."""

from typing import Any, ClassVar

import diffrax as dfx
import jax.numpy as jnp
from jaxtyping import Array, Float, Real

from ..models import AbstractDiagonalInertia, RigidBody, State
from ._interpolation import SlerpInterpolation


class AbstractRotationSolver(dfx.AbstractSolver):
    """A one-step method for ``y = State(q, ω)`` on a ``spinax.RigidBodyTerm``.

    Subclasses give ``step`` and ``order``; the dense output is ``SlerpInterpolation`` (q stays
    on the unit sphere between steps). The step is always ``terms.contr(t0, t1)``, so backward
    time (diffrax negates the times and wraps the term) works unchanged.
    """

    term_structure: ClassVar = dfx.AbstractTerm
    interpolation_cls: ClassVar = SlerpInterpolation

    def init(self, terms, t0, t1, y0: State, args: Any) -> Any:
        return None

    def func(self, terms, t0, y0: State, args: Any) -> State:
        return terms.vf(t0, y0, args)


def step_size(terms, t0, t1, like: Array) -> Float[Array, ""]:
    """The signed step ``terms.contr(t0, t1)`` in the dtype of the state."""
    return jnp.asarray(terms.contr(t0, t1)).astype(like.dtype)


def omega_dot(
    terms, t: Real[Array, ""], q: Array, omega: Array, args: Any
) -> Float[Array, "*batch 3"]:
    """``ω̇^B`` at ``(t, q, ω)`` from the term's vector field (any term whose ``y`` is a State)."""
    return terms.vf(t, State(q, omega), args).omega


class BodyAccess:
    """The ``RigidBody`` behind a (possibly time-wrapped) ``RigidBodyTerm``.

    diffrax wraps every term in its (private) ``WrapTerm(term, direction)`` and hands the
    solver negated times when ``t1 < t0``; structure-aware solvers call the body directly, so
    they unwrap ``.term`` and map the solver's time back with ``direction``.
    """

    def __init__(self, terms):
        direction = 1
        while not hasattr(terms, "body") and hasattr(terms, "term"):
            direction = direction * getattr(terms, "direction", 1)
            terms = terms.term
        body = getattr(terms, "body", None)
        if not isinstance(body, RigidBody):
            raise ValueError(
                f"this solver needs a spinax.RigidBodyTerm (it uses the body's inertia and "
                f"torque); got {type(terms).__name__}"
            )
        self.body = body
        self.direction = direction

    def time(self, t: Real[Array, ""]) -> Real[Array, ""]:
        """The physical time of the solver's time ``t``."""
        return self.direction * t

    def torque(
        self, t: Real[Array, ""], q: Array, omega: Array, args: Any, body: RigidBody | None = None
    ) -> Float[Array, "*batch 3"]:
        """Body-frame torque ``T^B`` at solver time ``t`` on ``body`` (default: the term's)."""
        body = self.body if body is None else body
        return body.torque_on(self.time(t), State(q, omega), args)


def is_principal(inertia) -> bool:
    """Whether the body frame is principal (decided from the model's type, at trace time)."""
    return isinstance(inertia, AbstractDiagonalInertia)

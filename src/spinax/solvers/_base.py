"""What every spinax rotation solver shares: the diffrax plumbing and access to the body."""

from collections.abc import Callable
from typing import Any, ClassVar

import diffrax as dfx
import jax
import jax.numpy as jnp
from diffrax._term import WrapTerm  # not exported; how diffeqsolve hands a solver its terms
from jaxtyping import Array, Float, Real

from .._components import Torque, Vec, axpy
from ..dynamics import AbstractBodyTerm
from ..models import AbstractDiagonalInertia, ComponentBody, ComponentState
from ._interpolation import SlerpInterpolation


class AbstractRotationSolver(dfx.AbstractSolver):
    """A one-step method for ``y = ComponentState(q, ω)`` on a ``spinax.RigidBodyTerm``.

    ``term_structure`` is ``spinax.dynamics.AbstractBodyTerm`` (what ``RigidBodyTerm`` is), so
    ``diffrax.diffeqsolve`` refuses any other term with its own ``TermAndSolverIncompatible``.

    The state is the structure of arrays that ``spinax.integrate`` steps (four arrays for
    ``q``, three for ``ω``, each of the batch's shape); to call ``diffrax.diffeqsolve``
    directly, pass ``RigidBodyTerm(body)`` and ``ComponentState.from_state(state0)`` and read
    ``sol.ys.to_state()``. Subclasses give ``step`` and ``order``; the dense output is
    ``SlerpInterpolation`` (q stays on the unit sphere between steps). The step is always
    ``terms.contr(t0, t1)`` and the body and physical time come from ``body_at`` (read from the
    term), so backward time (diffrax negates the times and wraps the term) works unchanged.
    """

    term_structure: ClassVar = AbstractBodyTerm
    interpolation_cls: ClassVar = SlerpInterpolation

    def init(self, terms, t0, t1, y0: ComponentState, args: Any) -> Any:
        return None

    def func(self, terms, t0, y0: ComponentState, args: Any) -> ComponentState:
        return terms.vf(t0, y0, args)


def body_at(terms, t: Real[Array, ""]) -> tuple[ComponentBody, Real[Array, ""]]:
    """The body behind ``terms`` and the physical time of the solver's time ``t``.

    Read from the term itself (``AbstractBodyTerm.body_at``). ``diffrax.diffeqsolve`` hands
    the solver each term wrapped as ``WrapTerm(term, direction)`` (the times of a backward run
    negated, ``direction = −1``), whose ``vf`` evaluates the inner term at ``t · direction``;
    the same product gives the physical time here.

    Raises:
        ValueError: if ``terms`` is not an ``AbstractBodyTerm`` such as ``spinax.RigidBodyTerm``
            (possibly wrapped). ``diffeqsolve`` has already refused such a term, from the
            solver's ``term_structure``; this is for ``init``/``step`` called by hand.
    """
    while isinstance(terms, WrapTerm):
        t = t * terms.direction
        terms = terms.term
    if not isinstance(terms, AbstractBodyTerm):
        raise ValueError(
            "this solver needs a spinax.RigidBodyTerm (it uses the body's inertia and torque); "
            f"got {type(terms).__name__}"
        )
    return terms.body_at(t)


def step_size(terms, t0, t1, y0: ComponentState) -> Float[Array, ""]:
    """The signed step ``terms.contr(t0, t1)`` in the dtype of the state.

    Raises:
        ValueError: if ``y0`` is not a ``ComponentState`` (the spinax solvers' layout).
    """
    if not isinstance(y0, ComponentState):
        raise ValueError(
            "spinax solvers step a spinax.ComponentState (structure of arrays); got "
            f"{type(y0).__name__}: pass ComponentState.from_state(state0) to diffeqsolve, or "
            "use spinax.integrate, which converts"
        )
    return jnp.asarray(terms.contr(t0, t1)).astype(y0.omega[0].dtype)


def kick(momentum: Vec, torque: Torque, delta: Float[Array, ""]) -> Vec:
    """``L ← L + δ T``: an angular momentum (either frame) kicked by a torque impulse in the
    same frame; nothing for ``torque=None`` (a torque-free body)."""
    return momentum if torque is None else axpy(delta, torque, momentum)


def is_principal(inertia) -> bool:
    """Whether the body frame is principal (decided from the model's type, at trace time)."""
    return isinstance(inertia, AbstractDiagonalInertia)


def restart_if_jumped(made_jump, restart: Callable, carried):
    """``restart()`` after a jump in the vector field (diffrax ``made_jump``), else ``carried``.

    diffrax passes the Python constant ``False`` unless jumps are possible (``jump_ts``), so
    the usual case costs nothing; otherwise the restart is a ``lax.cond``.
    """
    if made_jump is False:
        return carried
    return jax.lax.cond(made_jump, restart, lambda: carried)

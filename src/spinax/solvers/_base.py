"""What every spinax rotation solver shares: the diffrax plumbing and access to the body."""

from collections.abc import Callable
from typing import Any, ClassVar

import diffrax as dfx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Real

from .._components import Torque, Vec, axpy
from ..dynamics import BodyQuery
from ..models import AbstractDiagonalInertia, ComponentBody, ComponentState
from ._interpolation import SlerpInterpolation


class AbstractRotationSolver(dfx.AbstractSolver):
    """A one-step method for ``y = ComponentState(q, ω)`` on a ``spinax.RigidBodyTerm``.

    The state is the structure of arrays that ``spinax.integrate`` steps (four arrays for
    ``q``, three for ``ω``, each of the batch's shape); to call ``diffrax.diffeqsolve``
    directly, pass ``RigidBodyTerm(body)`` and ``ComponentState.from_state(state0)`` and read
    ``sol.ys.to_state()``. Subclasses give ``step`` and ``order``; the dense output is
    ``SlerpInterpolation`` (q stays on the unit sphere between steps). The step is always
    ``terms.contr(t0, t1)`` and the body and physical time come from ``body_at``, so backward
    time (diffrax negates the times and wraps the term) works unchanged.
    """

    term_structure: ClassVar = dfx.AbstractTerm
    interpolation_cls: ClassVar = SlerpInterpolation

    def init(self, terms, t0, t1, y0: ComponentState, args: Any) -> Any:
        return None

    def func(self, terms, t0, y0: ComponentState, args: Any) -> ComponentState:
        return terms.vf(t0, y0, args)


def body_at(terms, t: Real[Array, ""], args: Any) -> tuple[ComponentBody, Real[Array, ""]]:
    """The body behind ``terms`` and the physical time of the solver's time ``t``.

    Asked through the term's public ``vf`` (``spinax.dynamics.BodyQuery``), so diffrax's time
    wrapping of backward runs applies as it does to any evaluation.

    Raises:
        ValueError: if ``terms`` is not a ``spinax.RigidBodyTerm`` (possibly wrapped).
    """
    try:
        found = terms.vf(t, BodyQuery(), args)
    except Exception as error:
        raise ValueError(
            "this solver needs a spinax.RigidBodyTerm (it uses the body's inertia and torque); "
            f"got {type(terms).__name__}"
        ) from error
    if not (isinstance(found, tuple) and isinstance(found[0], ComponentBody)):
        raise ValueError(
            "this solver needs a spinax.RigidBodyTerm (it uses the body's inertia and torque); "
            f"got {type(terms).__name__}"
        )
    return found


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

"""``AbstractLeapfrog``: the start and the half-step offset of the staggered DEM schemes."""

import abc
from typing import Any

import diffrax as dfx
import jax.numpy as jnp
from jaxtyping import Array, Float, PyTree, Real

from ..models import ComponentBody, ComponentState
from ._base import AbstractRotationSolver, body_at, restart_if_jumped, step_size


class AbstractLeapfrog(AbstractRotationSolver):
    """A staggered (leapfrog) scheme: some variables live half a step away from ``y``.

    The user sees synchronous values ``y_n`` at the step ends; the scheme's half-step
    variables (``ω_{n+½}``, ``L_{n+½}``, ...) live in ``solver_state`` as ``(staggered, δ)``,
    with ``δ`` the offset of the half step from ``t_n``: ``h_prev/2`` after a step of
    ``h_prev``. A step of a different length than the previous one (``SaveAt(ts=...)``
    clipping, ``StepTo``) therefore still kicks over the right interval, ``δ + h/2 =
    (h_prev + h)/2``, and after a jump in the vector field (diffrax ``made_jump``) the scheme
    starts again from the synchronous ``y_n``, as at ``t₀``. This is the arrangement of the
    DEM codes compared by del Valle et al. (Comput. Phys. Commun. 297, 109077 (2024)), whose
    start each subclass follows.

    Subclasses give ``start`` (the half-step variables from ``y₀`` and the first step) and
    ``leap`` (one step, given them).
    """

    @abc.abstractmethod
    def start(
        self,
        body: ComponentBody,
        t: Real[Array, ""],
        h: Float[Array, ""],
        y0: ComponentState,
        args: Any,
    ) -> PyTree:
        """The half-step variables at ``t₀ ± h/2`` from the synchronous ``y₀`` at ``t₀``.

        Args:
            body: the body; ``t``: the physical time of ``y₀``; ``h``: the signed first step.
        """

    @abc.abstractmethod
    def leap(
        self,
        body: ComponentBody,
        t0: Real[Array, ""],
        t1: Real[Array, ""],
        h: Float[Array, ""],
        y0: ComponentState,
        staggered: PyTree,
        offset: Float[Array, ""],
        args: Any,
    ) -> tuple[ComponentState, PyTree]:
        """One step of ``h`` from ``y₀``: ``(y₁, staggered₁)``.

        Args:
            t0, t1: the physical times of the step's ends; ``offset``: ``δ`` (see the class).
        """

    def init(self, terms, t0, t1, y0: ComponentState, args: Any) -> tuple[PyTree, Array]:
        body, t = body_at(terms, t0)
        h = step_size(terms, t0, t1, y0)
        return self.start(body, t, h, y0, args), h / 2

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        staggered, offset = restart_if_jumped(
            made_jump, lambda: self.init(terms, t0, t1, y0, args), solver_state
        )
        body, t_start = body_at(terms, t0)
        t_end = body_at(terms, t1)[1]
        h = step_size(terms, t0, t1, y0)
        y1, staggered = self.leap(body, t_start, t_end, h, y0, staggered, offset, args)
        state = (staggered, jnp.asarray(h / 2, offset.dtype))
        return y1, None, dict(y0=y0, y1=y1), state, dfx.RESULTS.successful

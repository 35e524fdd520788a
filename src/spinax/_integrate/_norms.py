"""Step-size control for a batch of bodies held in one state.

Two pieces, so that every body meets the tolerance and a body whose state is not finite takes
no part in the control of the others:

* ``PerBodyRMSNorm``: the RMS norm of each body's components, then the worst body.
* ``PerBodyController``: hides non-finite bodies from a ``diffrax.PIDController``. diffrax
  turns a NaN error into ``inf`` (rejecting the step) and, when any entry of a leaf of the
  candidate state is NaN, scales the error of *every* body of that leaf by the old state
  instead of ``max(|y0|, |y1|)``; both change the other bodies' steps. The wrapper gives the
  controller zeros in place of the non-finite bodies' states and errors, so the step sequence,
  and every other body's result, is the one without the poisoned bodies.
"""

import functools
import math
from collections.abc import Callable

import diffrax as dfx
import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
import optimistix as optx
from jaxtyping import Array, Bool, Float, PyTree


class PerBodyRMSNorm(eqx.Module):
    """``max_b RMS(x_b)``: the RMS norm of each body's components, then the worst body.

    With diffrax's default RMS norm over a whole batch, one body's large error is diluted by
    the others; taking the maximum makes every body meet the tolerance. A NaN body (one that is
    NaN at the start, where diffrax chooses the first step) is ignored, and an empty batch has
    norm 0.

    Attributes:
        batch_ndim: number of leading batch axes of every leaf.
    """

    batch_ndim: int = eqx.field(static=True)

    def __call__(self, x: PyTree[Float[Array, "*batch_and_core"]]) -> Float[Array, ""]:
        leaves = jtu.tree_leaves(x)
        b = self.batch_ndim
        square_sum = sum(
            jnp.sum(jnp.square(leaf), axis=tuple(range(b, leaf.ndim))) for leaf in leaves
        )
        count = sum(math.prod(leaf.shape[b:]) for leaf in leaves)
        return jnp.nanmax(jnp.sqrt(square_sum / count), initial=0)


def finite_bodies(batch_ndim: int, *trees: PyTree[Array]) -> Bool[Array, "*batch"]:
    """True for the bodies whose entries are finite in every leaf of every tree."""
    leaves = [leaf for tree in trees for leaf in jtu.tree_leaves(tree)]
    finite = [
        jnp.all(jnp.isfinite(leaf), axis=tuple(range(batch_ndim, leaf.ndim))) for leaf in leaves
    ]
    return functools.reduce(jnp.logical_and, finite)


class PerBodyController(dfx.AbstractAdaptiveStepSizeController):
    """A ``PIDController`` for a batch in which non-finite bodies leave step-size control.

    A body whose candidate state is not finite (NaN or ±inf in any component) is shown to the
    controller as zeros (state and error estimate), so it neither rejects a step nor changes
    the error scale of the others: its own state stays NaN (or inf) and the other bodies' step
    sequence, hence their results, are those of the batch without it. The inner controller's
    norm is used as it is (``integrate`` gives it ``PerBodyRMSNorm``).

    Attributes:
        controller: the PID controller that decides.
        batch_ndim: number of leading batch axes of every leaf of the state.
    """

    controller: dfx.PIDController
    batch_ndim: int = eqx.field(static=True)

    @property
    def rtol(self):
        return self.controller.rtol

    @property
    def atol(self):
        return self.controller.atol

    @property
    def norm(self) -> Callable[[PyTree], Float[Array, ""]]:
        return self.controller.norm

    def wrap(self, direction):
        return PerBodyController(self.controller.wrap(direction), self.batch_ndim)

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        return self.controller.init(terms, t0, t1, y0, dt0, args, func, error_order)

    def adapt_step_size(
        self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
    ):
        if y_error is not None:
            # Only the state decides: a failed implicit solve makes every body's error inf,
            # and that step must still be rejected.
            finite = finite_bodies(self.batch_ndim, y1_candidate)

            def hide(x):
                keep = finite.reshape(finite.shape + (1,) * (x.ndim - finite.ndim))
                return jnp.where(keep, x, 0)

            y0, y1_candidate, y_error = jtu.tree_map(hide, (y0, y1_candidate, y_error))
        return self.controller.adapt_step_size(
            t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
        )


def per_body_control(
    controller: dfx.AbstractStepSizeController, batch_ndim: int
) -> dfx.AbstractStepSizeController:
    """``controller`` made per-body for a batch: a ``PIDController`` (with diffrax's default RMS
    norm replaced by ``PerBodyRMSNorm``) wrapped in ``PerBodyController``; anything else, or an
    unbatched state, as it is."""
    if not batch_ndim or not isinstance(controller, dfx.PIDController):
        return controller
    if controller.norm is optx.rms_norm:
        controller = eqx.tree_at(lambda c: c.norm, controller, PerBodyRMSNorm(batch_ndim))
    return PerBodyController(controller, batch_ndim)

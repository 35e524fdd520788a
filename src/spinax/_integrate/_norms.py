"""Error norms for adaptive stepping of a batch of bodies held in one state."""

import math

import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, Float, PyTree


class PerBodyRMSNorm(eqx.Module):
    """``max_b RMS(x_b)``: the RMS norm of each body's components, then the worst body.

    With diffrax's default RMS norm over a whole batch, one body's large error is diluted by
    the others; taking the maximum makes every body meet the tolerance. A body whose error is
    NaN (a poisoned body) is ignored, so it cannot stall the step size of the others.

    Attributes:
        batch_ndim: number of leading batch axes of every leaf.
    """

    batch_ndim: int = eqx.field(static=True)

    def __call__(self, x: PyTree[Float[Array, "*batch_and_core"]]) -> Float[Array, ""]:
        leaves = jtu.tree_leaves(x)
        b = self.batch_ndim
        square_sum = sum(
            jnp.sum(jnp.square(leaf).reshape(*leaf.shape[:b], -1), -1) for leaf in leaves
        )
        count = sum(math.prod(leaf.shape[b:]) for leaf in leaves)
        return jnp.nanmax(jnp.sqrt(square_sum / count))

"""Shape checks at trace time: a wrong shape is a ValueError that names the argument."""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike


def check_last_axis(x: ArrayLike, size: int, name: str) -> Array:
    """Return ``x`` as an inexact array, raising ``ValueError`` unless its last axis is ``size``."""
    x = jnp.asarray(x)
    if x.ndim == 0 or x.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}); got shape {x.shape}")
    if not jnp.issubdtype(x.dtype, jnp.inexact):
        x = x.astype(jnp.result_type(float))
    return x

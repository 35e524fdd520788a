"""Argument handling shared by the special functions."""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike

from .._shapes import as_inexact


def float_arrays(*args: ArrayLike) -> list[Array]:
    """The arguments as inexact arrays (integers become the default float), broadcast together."""
    return jnp.broadcast_arrays(*(as_inexact(a) for a in args))

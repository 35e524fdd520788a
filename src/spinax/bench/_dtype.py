"""A benchmark's bodies and states in another floating dtype."""

import equinox as eqx
import jax


def as_dtype(tree, dtype):
    """``tree`` (a body, a state, a scene's pair) with every floating array cast to ``dtype``;
    ``spinax.integrate`` refuses a body and a state of different dtypes."""
    cast = lambda x: x.astype(dtype) if eqx.is_inexact_array(x) else x
    return jax.tree.map(cast, tree)

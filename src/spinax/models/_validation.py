"""Validation of model parameters: ValueError when concrete, ``eqx.error_if`` when traced.

A model built from concrete arrays (the usual case, outside ``jit``) is checked with NumPy and
raises a ``ValueError`` that names the violated condition. A model built inside a traced
function (``jit``, ``vmap``, ``grad``) cannot raise at trace time; its arrays go through
``eqx.error_if`` instead, which raises at run time (or gives NaN with ``EQX_ON_ERROR=nan``;
inside ``vmap`` only the offending element).
"""

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike

Condition = tuple[str, Callable[..., ArrayLike]]


def validated(model: str, value: Array, conditions: list[Condition]) -> Array:
    """Return ``value`` after checking each ``(description, holds)`` condition on it.

    ``holds(xp, value)`` returns booleans, ``True`` where the condition is met, computed with
    the array module ``xp``: NumPy for a concrete ``value`` (a failure raises ``ValueError``
    naming ``model`` and the condition), ``jax.numpy`` for a traced one (``eqx.error_if``).
    """
    if not isinstance(value, jax.core.Tracer):
        concrete = np.asarray(value)
        for description, holds in conditions:
            if not np.all(holds(np, concrete)):
                raise ValueError(f"{model}: {description} is violated")
        return value
    for description, holds in conditions:
        value = eqx.error_if(value, ~holds(jnp, value), f"{model}: {description} is violated")
    return value


def slack(x) -> float:
    """Relative slack allowed at equality boundaries such as I1 + I2 = I3: 64 ulps."""
    return 64 * float(np.finfo(x.dtype).eps)


FINITE: Condition = ("finite values", lambda xp, x: xp.isfinite(x))
POSITIVE: Condition = ("positivity (every moment > 0)", lambda xp, x: x > 0)
NON_NEGATIVE: Condition = ("non-negativity (>= 0)", lambda xp, x: x >= 0)


def triangle(xp, moments):
    """I1 + I2 >= I3 and permutations: the sum is at least twice the largest moment."""
    total = xp.sum(moments, axis=-1)
    return total - 2 * xp.max(moments, axis=-1) >= -slack(moments) * total


TRIANGLE: Condition = ("the triangle inequality I1 + I2 >= I3 (and permutations)", triangle)

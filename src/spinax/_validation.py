"""Validation of model parameters: ValueError when concrete, NaN in the bad body when traced.

A model built from concrete arrays (the usual case, outside ``jit``) is checked with NumPy and
raises a ``ValueError`` that names the model, the violated condition and the batch indices of
the offending bodies. A model built inside a traced function (``jit``, ``vmap``, ``grad``) cannot
raise; the parameters of the offending bodies become NaN instead (``spinax._shapes.reject``), so
that only those bodies' results are NaN and every other body, and its gradient, is unchanged
bit for bit. Parameters must be float32 or float64 (``ValueError`` otherwise, at trace time).
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike

from ._shapes import check_float_dtype, reject

Condition = tuple[str, Callable[..., ArrayLike]]


def validated(model: str, value: Array, conditions: list[Condition], core: int = 0) -> Array:
    """Return ``value`` after checking each ``(description, holds)`` condition on it.

    ``holds(xp, value)`` returns booleans, ``True`` where the condition is met, computed with
    the array module ``xp``: NumPy for a concrete ``value``, ``jax.numpy`` for a traced one.
    A body is bad when any of its entries fails: ``value`` is ``(*batch, *core_shape)`` with
    ``core`` trailing axes per body (1 for moments ``(*batch, 3)``, 2 for a tensor).

    Returns:
        ``value`` itself when every body is valid; when traced, ``value`` with the bad bodies'
        entries set to NaN.

    Raises:
        ValueError: for a dtype other than float32/float64, or when a concrete ``value`` fails a
            condition (naming ``model``, the condition and the batch indices).
    """
    check_float_dtype(value, f"{model} parameters")
    concrete = not isinstance(value, jax.core.Tracer)
    xp = np if concrete else jnp
    batch_ndim = value.ndim - core
    for description, holds in conditions:
        bad = ~xp.asarray(holds(xp, np.asarray(value) if concrete else value))
        bad = xp.any(bad, axis=tuple(range(batch_ndim, bad.ndim)))
        value = reject(value, bad, f"{model}: {description} is violated")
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

"""Input checks: shapes and dtypes at trace time, values when they are concrete.

The library's one policy (docs/errors.md says the same words):

A wrong shape, an unknown Euler sequence or a dtype other than float32 and float64 (complex,
float16, bfloat16) raises `ValueError` at trace time, naming the argument. A bad value raises
`ValueError` naming the argument, the problem and the batch indices when the values are concrete
(a single element has no index). Under `jit`, `vmap` or `grad` (traced values) the same input
gives NaN in exactly the offending batch elements, and no other element, nor its gradient,
changes because of them, bit for bit.

``reject`` implements the value half for the algebra, the models (``spinax._validation``) and
``integrate`` (``_integrate._checks``).
"""

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool


def as_inexact(x: ArrayLike) -> Array:
    """``x`` as an array of floating (or complex) dtype: integers become the default float."""
    x = jnp.asarray(x)
    if not jnp.issubdtype(x.dtype, jnp.inexact):
        x = x.astype(jnp.result_type(float))
    return x


def numpy_unless_traced(x: ArrayLike, dtype=None) -> np.ndarray | Array:
    """A concrete ``x`` as a NumPy array (no dispatch, no compilation: ``jnp.asarray`` of a
    Python scalar costs about 0.15 ms), a traced one as a JAX array; of ``dtype`` if given."""
    if isinstance(x, jax.core.Tracer):
        return x if dtype is None else jnp.asarray(x, dtype)
    return np.asarray(x, dtype)


def check_float_dtype(x: Array, name: str) -> Array:
    """Return ``x``, raising ``ValueError`` unless its dtype is float32 or float64.

    Complex values have no meaning as rotations, inertias or torques, and float16/bfloat16 lack
    the precision (and XLA on CPU the kernels) that the solvers need.
    """
    if x.dtype not in (jnp.float32, jnp.float64):
        raise ValueError(f"{name} must be float32 or float64; got dtype {x.dtype}")
    return x


def check_last_axis(x: ArrayLike, size: int, name: str) -> Array:
    """``x`` as a float array; ``ValueError`` unless its last axis is ``size`` and its dtype is
    float32 or float64 (``check_float_dtype``)."""
    x = jnp.asarray(x)
    if x.ndim == 0 or x.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}); got shape {x.shape}")
    return check_float_dtype(as_inexact(x), name)


def check_square(x: ArrayLike, size: int, name: str) -> Array:
    """``x`` as a float array; ``ValueError`` unless it is ``(..., size, size)`` of float32 or
    float64."""
    x = jnp.asarray(x)
    if x.ndim < 2 or x.shape[-2:] != (size, size):
        raise ValueError(f"{name} must have shape (..., {size}, {size}); got shape {x.shape}")
    return check_float_dtype(as_inexact(x), name)


def broadcast_batch(*arrays_and_core: tuple[Array, int]) -> list[Array]:
    """Broadcast the leading (batch) axes of arrays whose last ``core`` axes are not batch axes.

    ``broadcast_batch((q, 1), (v, 1))`` gives ``q (*b, 4)`` and ``v (*b, 3)`` with one batch
    shape ``b``; explicit, so it works with ``jax_numpy_rank_promotion="raise"``.
    """
    batch = jnp.broadcast_shapes(*(a.shape[: a.ndim - core] for a, core in arrays_and_core))
    return [jnp.broadcast_to(a, batch + a.shape[a.ndim - core :]) for a, core in arrays_and_core]


def reject(value: Array, bad: Bool[ArrayLike, "*batch"], problem: str) -> Array:
    """NaN in the batch elements where ``bad``; a ``ValueError`` first if ``bad`` is concrete.

    Args:
        value: the result, ``(*batch, ...)``: leading axes are the batch axes of ``bad``.
        bad: which batch elements got invalid input.
        problem: what is wrong, e.g. ``"q is a zero quaternion"``.

    Returns:
        ``value`` with the bad elements replaced by NaN; the others unchanged, bit for bit.
        Public functions run their arithmetic in a jitted core that returns ``(value, bad)``
        and call ``reject`` outside it, so that the check sees concrete values when the
        caller's are concrete.
    """
    if not isinstance(bad, jax.core.Tracer):
        bad = np.asarray(bad)
        if bad.ndim == 0 and bad:  # one element: no batch index to name
            raise ValueError(problem)
        where = np.argwhere(bad)
        if where.size:
            shown = ", ".join(str(tuple(int(i) for i in row)) for row in where[:5])
            more = f" and {len(where) - 5} more" if len(where) > 5 else ""
            raise ValueError(f"{problem} at batch index {shown}{more}")
        return value
    bad = bad.reshape(bad.shape + (1,) * (value.ndim - bad.ndim))
    return jnp.where(bad, jnp.nan, value)

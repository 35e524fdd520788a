"""The average of unit quaternions: Markley's eigenvector method."""

import functools

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..._eigen import dominant_eigenvector
from ..._shapes import as_inexact, check_last_axis, reject
from ..base import quaternion as _quaternion


def mean(
    q: Float[ArrayLike, "*batch 4"],
    weights: Float[ArrayLike, "*batch"] | None = None,
    axis: int | tuple[int, ...] | None = None,
) -> Float[Array, "*kept 4"]:
    """Weighted average rotation of unit quaternions, over the batch axes ``axis``.

    The average minimises ``Σ w_i ‖R(q_i) − R(q̄)‖²_F`` (the chordal L2 mean, as scipy's
    ``Rotation.mean``); it is the unit eigenvector of the largest eigenvalue of
    ``M = Σ w_i q_i q_iᵀ`` (4 × 4), so the sign of each ``q_i`` does not matter. The result is
    canonical (``q0 >= 0``, see :func:`spinax.quaternion.canonicalize`). Differentiable
    wherever the average is unique (largest eigenvalue of ``M`` simple), also when all ``q_i``
    coincide or are 180° rotations: see :func:`spinax._eigen.dominant_eigenvector`.

    Args:
        q: ``(*batch, 4)`` unit quaternions, scalar first.
        weights: ``(*batch,)`` or broadcastable to it, non-negative; ``None`` for equal weights.
        axis: the batch axes to average over (``None``: all of them), as in ``numpy.mean``.

    Returns:
        ``(*kept, 4)``: ``batch`` without the averaged axes.

    Raises:
        ValueError: an empty batch, an axis out of range, weights that do not broadcast or are
            negative (when concrete; under ``jit`` a negative weight gives NaN).

    Source: F. L. Markley, Y. Cheng, J. L. Crassidis, Y. Oshman, "Averaging quaternions",
    J. Guid. Control Dyn. 30 (2007) 1193, eq. (13).
    """
    q = check_last_axis(q, 4, "q")
    batch = q.shape[:-1]
    if 0 in batch:
        raise ValueError(f"q must hold at least one rotation to average; got shape {q.shape}")
    axes = _axes(axis, len(batch))
    if weights is None:
        weights = jnp.ones(batch, dtype=q.dtype)
    weights = as_inexact(weights).astype(q.dtype)
    try:
        weights = jnp.broadcast_to(weights, batch)
    except ValueError:
        raise ValueError(
            f"weights must broadcast to the rotations' shape {batch}; got shape {weights.shape}"
        ) from None
    return reject(*_mean(q, weights, axes), "weights has a negative entry")


def _axes(axis: int | tuple[int, ...] | None, ndim: int) -> tuple[int, ...]:
    """The averaged batch axes, non-negative, sorted and unique; ``ValueError`` if out of range."""
    if axis is None:
        return tuple(range(ndim))
    axes = (axis,) if isinstance(axis, int) else axis
    if not isinstance(axes, tuple) or not all(isinstance(a, int) for a in axes):
        raise ValueError(f"axis must be None, an int or a tuple of ints; got {axis!r}")
    if any(not -ndim <= a < ndim for a in axes):
        raise ValueError(f"axis {axis} is out of range for {ndim} batch axes")
    return tuple(sorted({a % ndim for a in axes}))


@functools.partial(jax.jit, static_argnums=2)
def _mean(q: Array, weights: Array, axes: tuple[int, ...]) -> tuple[Array, Array]:
    M = jnp.sum(weights[..., None, None] * q[..., :, None] * q[..., None, :], axis=axes)
    bad = jnp.any(weights < 0, axis=axes)
    # The sign of an eigenvector is arbitrary: make the result canonical.
    return _quaternion.canonicalize(dominant_eigenvector(M)), bad

"""``Slerp``: scipy's piecewise spherical linear interpolation of rotations."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..._shapes import as_inexact
from ..base import quaternion
from .rotation import Rotation, _of


class Slerp(eqx.Module):
    """Spherical linear interpolation between keyframe rotations, as scipy's ``Slerp``.

    Between consecutive keyframes ``t_k < t_{k+1}`` the rotation turns at constant angular
    velocity along the shortest path: ``q_k ⊗ exp(α log(q_k* ⊗ q_{k+1}))``,
    ``α = (t − t_k)/(t_{k+1} − t_k)`` (:func:`spinax.quaternion.slerp`; K. Shoemake,
    "Animating rotation with quaternion curves", SIGGRAPH 1985). A pytree: ``jit``, ``vmap``
    and ``grad`` (with respect to the times, the keyframes or the query times) pass through.

    Args:
        times: ``(n,)`` strictly increasing keyframe times, ``n >= 2``.
        rotations: a ``Rotation`` of shape ``(n,)``.

    Raises:
        ValueError: as scipy: fewer than 2 rotations, more than one batch axis, times not 1-D,
            of another length or (when concrete) not strictly increasing (NaN under ``jit``).
        TypeError: ``rotations`` is not a ``Rotation``.
    """

    times: Float[Array, " n"]
    rotations: Rotation

    def __init__(self, times: Float[ArrayLike, " n"], rotations: Rotation):
        if not isinstance(rotations, Rotation):
            raise TypeError("`rotations` must be a `Rotation` instance.")
        if rotations.single or len(rotations) <= 1:
            raise ValueError("`rotations` must be a sequence of at least 2 rotations.")
        if len(rotations.shape) > 1:
            raise ValueError("Rotations with more than 1 leading dimension are not supported.")
        times = as_inexact(times).astype(rotations.quaternion.dtype)
        if times.ndim != 1:
            raise ValueError(
                "Expected times to be specified in a 1 dimensional array, got "
                f"{times.ndim} dimensions."
            )
        if times.shape[0] != len(rotations):
            raise ValueError(
                f"times must have shape ({len(rotations)},), one per rotation; got {times.shape}"
            )
        increasing = jnp.all(jnp.diff(times) > 0)
        if not isinstance(increasing, jax.core.Tracer) and not increasing:
            raise ValueError("Times must be in strictly increasing order.")
        self.times = jnp.where(increasing, times, jnp.nan)
        self.rotations = rotations

    def __call__(self, times: Float[ArrayLike, "*m"]) -> Rotation:
        """The interpolated rotations at ``times`` (a scalar or 1-D, within the keyframes).

        A time outside ``[t_0, t_{n−1}]`` or NaN is a ``ValueError`` when concrete (scipy's),
        NaN in that element under ``jit`` (as scipy's JAX backend).
        """
        t = as_inexact(times).astype(self.times.dtype)
        if t.ndim > 1:
            raise ValueError("`times` must be at most 1-dimensional.")
        outside = ~((t >= self.times[0]) & (t <= self.times[-1]))  # NaN is outside
        if not isinstance(outside, jax.core.Tracer) and jnp.any(outside):
            raise ValueError(
                f"Interpolation times must be within the range [{self.times[0]}, "
                f"{self.times[-1]}], both inclusive."
            )
        k = jnp.clip(jnp.searchsorted(self.times, t) - 1, 0, self.times.shape[0] - 2)
        alpha = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        alpha = jnp.where(outside, jnp.nan, alpha)
        q = self.rotations.quaternion
        return _of(quaternion.slerp(q[k], q[k + 1], alpha))

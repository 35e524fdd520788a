"""Modified Rodrigues parameters (MRPs) ``p = n tan(θ/4)``."""

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..._shapes import check_last_axis, reject
from ..base.quaternion import normalize_core


@jax.jit
def from_mrp(p: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 4"]:
    """Unit quaternion ``((1 − |p|²), 2p) / (1 + |p|²)`` of modified Rodrigues parameters.

    ``p = n tan(θ/4)`` for a rotation by θ about the unit axis ``n``; ``|p| <= 1`` is the
    shortest rotation, and ``p`` and its shadow ``−p/|p|²`` give the same rotation. Any finite
    ``p`` is valid (no singularity); polynomial, so values and gradients are finite everywhere.

    Source: M. D. Shuster, "A survey of attitude representations", J. Astronaut. Sci. 41
    (1993) 439, section "Modified Rodrigues parameters".
    """
    p = check_last_axis(p, 3, "p")
    p_sq = jnp.sum(p * p, axis=-1, keepdims=True)
    return jnp.concatenate([1 - p_sq, 2 * p], axis=-1) / (1 + p_sq)


def to_mrp(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3"]:
    """Modified Rodrigues parameters ``p = vec(q) / (1 + q0)`` of the shortest rotation.

    ``q`` is normalised, and negated where ``q0 < 0``, so that ``|p| = tan(θ/4) <= 1`` with
    ``θ ∈ [0, π]`` (scipy's ``Rotation.as_mrp``). At exactly 180° (``q0 = 0``) both signs give
    ``|p| = 1`` and the sign of ``q`` as given is kept, as scipy does. The denominator is at
    least 1, so values and gradients are finite everywhere. A zero ``q`` is an error
    (``ValueError`` when concrete, NaN under ``jit``).

    Source: M. D. Shuster, J. Astronaut. Sci. 41 (1993) 439 (as in :func:`from_mrp`).
    """
    return reject(*_to_mrp(check_last_axis(q, 4, "q")), "q is a zero quaternion")


@jax.jit
def _to_mrp(q: Array) -> tuple[Array, Array]:
    unit, zero = normalize_core(q)
    unit = jnp.where(unit[..., :1] < 0, -unit, unit)
    return unit[..., 1:] / (1 + unit[..., :1]), zero

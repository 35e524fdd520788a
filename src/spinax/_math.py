"""Numerically safe building blocks shared by the algebra.

Each function keeps values *and* gradients finite where the naive formula divides by zero:
the "double where" of jaxlie, so that the untaken branch never sees a singular argument.
"""

import functools

import jax.numpy as jnp
import numpy as np
from jax import lax
from jaxtyping import Array, ArrayLike, Float

from . import _components


def safe_norm(x: Float[ArrayLike, "*batch n"]) -> Float[Array, "*batch"]:
    """Euclidean norm over the last axis whose gradient is 0 (not NaN) at x = 0; NaN stays NaN."""
    x = jnp.asarray(x)
    sq = jnp.sum(x * x, axis=-1)
    nonzero = sq != 0
    return jnp.where(nonzero, jnp.sqrt(jnp.where(nonzero, sq, 1)), 0)


def cross(
    a: Float[ArrayLike, "*batch 3"], b: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 3"]:
    """Cross product a × b over the last axis, broadcasting leading axes."""
    a, b = jnp.broadcast_arrays(jnp.asarray(a), jnp.asarray(b))
    return _components.stack(_components.cross(_components.unstack(a), _components.unstack(b)))


def hat(v: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3 3"]:
    """The skew matrix [v]× with [v]× w = v × w."""
    v = jnp.asarray(v)
    z = jnp.zeros_like(v[..., 0])
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    return jnp.stack(
        [
            jnp.stack([z, -v3, v2], axis=-1),
            jnp.stack([v3, z, -v1], axis=-1),
            jnp.stack([-v2, v1, z], axis=-1),
        ],
        axis=-2,
    )


def rescale(
    x: Float[ArrayLike, "*batch n"],
) -> tuple[Float[Array, "*batch n"], Float[Array, "*batch 1"]]:
    """Split ``x = s y`` exactly, with ``s`` the power of two at or below ``max_i |x_i|``.

    Dividing by a power of two is exact, and ``1 <= max_i |y_i| < 2``: ``y`` can be squared
    without overflow or underflow (quaternions of size 1e±200 in float64, 1e±20 in float32).
    ``s`` is the exponent bits of ``max_i |x_i|`` (a mask, no logarithms), or the smallest
    normal number where that is zero or subnormal. ``s`` is held constant under
    differentiation: every caller computes a quantity that does not depend on the choice of
    ``s``, so its derivative with respect to ``s`` is zero.
    """
    x = jnp.asarray(x)
    # The largest entry by elementwise maxima: XLA:CPU's reduction over a short last axis is
    # several times slower (the same number, exactly).
    scale = _power_of_two_below([x[..., i : i + 1] for i in range(x.shape[-1])])
    return x / scale, scale


def rescale_components(
    components: tuple[Array, ...],
) -> tuple[tuple[Array, ...], Array]:
    """:func:`rescale` of a vector held as its components (``spinax._components``): the same
    numbers, with no stacked axis, so that XLA:CPU keeps each component's loop vectorised."""
    scale = _power_of_two_below(components)
    return tuple(c / scale for c in components), scale


def _power_of_two_below(components) -> Array:
    """The power of two at or below ``max_i |c_i|`` (the smallest normal number where that is
    zero or subnormal), held constant under differentiation; see :func:`rescale`."""
    largest = functools.reduce(jnp.maximum, [jnp.abs(c) for c in components])
    largest = lax.stop_gradient(largest)
    info = jnp.finfo(largest.dtype)
    bits = jnp.dtype(f"uint{info.bits}")
    exponent_mask = np.array(((1 << info.nexp) - 1) << info.nmant, dtype=bits)
    power = lax.bitcast_convert_type(
        lax.bitcast_convert_type(largest, bits) & exponent_mask, largest.dtype
    )
    return jnp.where(power == 0, info.smallest_normal, power)


def unit_and_norm(
    x: Float[ArrayLike, "*batch n"],
) -> tuple[Float[Array, "*batch n"], Float[Array, "*batch"], Float[Array, "*batch"]]:
    """``(x / |x|, |x|, x == 0)`` over the last axis, without overflow or underflow.

    The direction is 0 where ``x = 0`` (the caller decides what that means); values and
    gradients stay finite there.
    """
    y, scale = rescale(x)
    n = safe_norm(y)
    zero = n == 0
    unit = y / jnp.where(zero, 1, n)[..., None]
    return unit, n * scale[..., 0], zero


def det3(m: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch"]:
    """Determinant of 3 × 3 matrices as the triple product of their columns, ``a · (b × c)``."""
    m = jnp.asarray(m)
    return jnp.sum(m[..., :, 0] * cross(m[..., :, 1], m[..., :, 2]), axis=-1)


def one_minus_exp_ratio(x: Float[Array, "*batch"]) -> Float[Array, "*batch"]:
    """``(1 − e^{−x})/x = −expm1(−x)/x``, with ``1 − x/2 + x²/6 − x³/24`` for ``|x| < 1e-4``
    (error below x⁴/120 ≈ 1e-18) so that x = 0, and its gradient, are exact."""
    small = jnp.abs(x) < 1e-4
    x_safe = jnp.where(small, 1, x)
    return jnp.where(small, 1 + x * (-1 / 2 + x * (1 / 6 - x / 24)), -jnp.expm1(-x_safe) / x_safe)

"""Component-wise arithmetic on the unit quaternions a ``Rotation`` holds (its hot paths).

A ``Rotation`` holds unit quaternions, so its conversions need neither the rescaling nor the
second normalisation that :mod:`spinax.quaternion`'s functions apply to quaternions of any
size. Each function works on the four components as separate arrays
(:mod:`spinax._components`): XLA on CPU vectorises that, where a reduction over a last axis
of length 4 runs several times slower (10⁶ rotations: normalising 27 ms against 150 ms).
Quaternions are scalar first ``(w, x, y, z)``.
"""

import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import _components


def _safe_sqrt(sq: Array) -> Array:
    """``√sq`` with gradient 0 (not NaN) at ``sq = 0``."""
    nonzero = sq != 0
    return jnp.where(nonzero, jnp.sqrt(jnp.where(nonzero, sq, 1)), 0)


def normalized(q: Float[Array, "*shape 4"], scalar_first: bool) -> Float[Array, "*shape 4"]:
    """``q / |q|``, scalar first, from ``q`` scalar first or last (scipy's ``from_quat``).

    ``|q|² = w² + x² + y² + z²``, as scipy computes it: a zero (or overflowing, |q| > 1e154
    in float64) quaternion gives NaN, which ``Rotation`` rejects first when concrete.
    """
    c = _components.unstack(q)
    w, x, y, z = c if scalar_first else (c[3], c[0], c[1], c[2])
    n = jnp.sqrt(w * w + x * x + y * y + z * z)
    return _components.stack((w / n, x / n, y / n, z / n))


def xyzw(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape 4"]:
    """``(x, y, z, w)`` of ``(w, x, y, z)``."""
    w, x, y, z = _components.unstack(q)
    return _components.stack((x, y, z, w))


def conjugate(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape 4"]:
    """``q* = (w, −x, −y, −z)``, the inverse rotation."""
    return _components.stack(_components.conjugate(_components.unstack(q)))


def product(a: Float[Array, "*a 4"], b: Float[Array, "*b 4"]) -> Float[Array, "*shape 4"]:
    """The Hamilton product ``a ⊗ b`` (apply ``b`` first), renormalised as scipy's ``__mul__``
    so that long chains stay unit; batch axes broadcast."""
    a, b = jnp.broadcast_arrays(a, b)
    w, x, y, z = _components.multiply(_components.unstack(a), _components.unstack(b))
    n = jnp.sqrt(w * w + x * x + y * y + z * z)
    return _components.stack((w / n, x / n, y / n, z / n))


def angle(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape"]:
    """Rotation angle ``θ = 2 atan2(|(x, y, z)|, |w|) ∈ [0, π]``, accurate near 0 and π."""
    w, x, y, z = _components.unstack(q)
    return 2 * jnp.atan2(_safe_sqrt(x * x + y * y + z * z), jnp.abs(w))


def rotvec(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape 3"]:
    """``θ n``, ``θ ∈ [0, π]``: the logarithm map :func:`spinax._components.log` (at exactly
    π the sign of ``q`` as held is kept, as scipy keeps it)."""
    return _components.stack(_components.log(_components.unstack(q)))


def mrp(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape 3"]:
    """Modified Rodrigues parameters ``±(x, y, z) / (1 + |w|)`` of the shortest rotation
    (sign of ``w``; kept at ``w = 0``), ``|p| = tan(θ/4) <= 1`` (Shuster, J. Astronaut. Sci.
    41 (1993) 439)."""
    w, x, y, z = _components.unstack(q)
    s = jnp.where(w < 0, -1, 1).astype(w.dtype) / (1 + jnp.abs(w))
    return _components.stack((s * x, s * y, s * z))


def matrix(q: Float[Array, "*shape 4"]) -> Float[Array, "*shape 3 3"]:
    """The rotation matrix ``R`` (``v^G = R v^B``) in the homogeneous form
    ``R11 = w² + x² − y² − z²`` (scipy's) rather than ``1 − 2(y² + z²)``.

    Both are the same for unit ``q``; the homogeneous diagonal is exact for quaternions such
    as ``(1, 0, 0, 1)/√2`` (``w² − z²`` cancels to 0), as scipy's tests require, and a
    ``Rotation(q, normalize=False)`` gives scipy's (non-orthogonal) matrix.
    """
    w, x, y, z = _components.unstack(q)
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    rows = (
        (ww + xx - yy - zz, 2 * (xy - wz), 2 * (xz + wy)),
        (2 * (xy + wz), ww - xx + yy - zz, 2 * (yz - wx)),
        (2 * (xz - wy), 2 * (yz + wx), ww - xx - yy + zz),
    )
    return jnp.stack([_components.stack(row) for row in rows], axis=-2)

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

from ... import _components
from ..conversions.euler.sequences import parse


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


def of_mrp(p: Float[Array, "*shape 3"]) -> Float[Array, "*shape 4"]:
    """The unit quaternion ``(1 − |p|², 2p) / (1 + |p|²)`` of modified Rodrigues parameters
    ``p = n tan(θ/4)`` (Shuster, J. Astronaut. Sci. 41 (1993) 439); as
    :func:`spinax.quaternion.from_mrp`, component by component."""
    x, y, z = _components.unstack(p)
    sq = x * x + y * y + z * z
    s = 2 / (1 + sq)
    return _components.stack(((1 - sq) / (1 + sq), s * x, s * y, s * z))


def of_euler(angles: Float[Array, "*shape 3"], seq: str) -> Float[Array, "*shape 4"]:
    """``q_a1(θ1) ⊗ q_a2(θ2) ⊗ q_a3(θ3)`` of the intrinsic axes ``a1 a2 a3`` of ``seq`` (any
    form :func:`spinax.euler.to_quaternion` takes), with ``q_a(θ) = (cos θ/2, sin θ/2 e_a)``.

    As :func:`spinax.euler.to_quaternion`, but with the vectorised sine and cosine of
    :func:`spinax._components.sincos` (XLA on CPU calls scalar libm for float64 ``sin``/``cos``,
    three times slower here; 1 ulp, for angles below 2²⁰ rad) and each factor applied as
    ``c q + s (q ⊗ e_a)`` with no products by zero.
    """
    sequence = parse(seq)
    angles = sequence.intrinsic_angles(angles)
    q = None
    for n, axis in enumerate(sequence.intrinsic_axes):
        # computed once: each is read by all four components (_components.materialised)
        s, c = _components.materialised(*_components.sincos(angles[..., n] / 2))
        if q is None:
            zero = jnp.zeros_like(c)
            q = [c, zero, zero, zero]
            q[1 + axis] = s
            continue
        w, x, y, z = q
        # q ⊗ e_x = (−x, w, z, −y), q ⊗ e_y = (−y, −z, w, x), q ⊗ e_z = (−z, y, −x, w)
        turned = ((-x, w, z, -y), (-y, -z, w, x), (-z, y, -x, w))[axis]
        q = [c * a + s * b for a, b in zip(q, turned, strict=True)]
    return _components.stack(tuple(q))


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
    return 2 * _components.atan2(_safe_sqrt(x * x + y * y + z * z), jnp.abs(w))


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
    # each component is read by up to nine entries: computed once (_components.materialised)
    w, x, y, z = _components.materialised(*_components.unstack(q))
    ww, xx, yy, zz = w * w, x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    rows = (
        (ww + xx - yy - zz, 2 * (xy - wz), 2 * (xz + wy)),
        (2 * (xy + wz), ww - xx + yy - zz, 2 * (yz - wx)),
        (2 * (xz - wy), 2 * (yz + wx), ww - xx - yy + zz),
    )
    return jnp.stack([_components.stack(row) for row in rows], axis=-2)


def scipy_sign(q: Float[Array, "*shape 4"], decision: tuple) -> Float[Array, "*shape 4"]:
    """``±q`` with the sign scipy's ``from_matrix`` gives: of ``decision = (R11, R22, R33,
    tr R)``, the first largest picks the component made positive, ``x, y, z`` or ``w``
    (Shepperd's method as scipy writes it: that component is computed as a positive root).
    ``decision = (x², y², z², w²)`` orders the same for a unit quaternion."""
    w, x, y, z = _components.unstack(q)
    r11, r22, r33, trace = decision
    first = (r11 >= r22) & (r11 >= r33) & (r11 >= trace)
    second = ~first & (r22 >= r33) & (r22 >= trace)
    third = ~first & ~second & (r33 >= trace)
    chosen = jnp.where(first, x, jnp.where(second, y, jnp.where(third, z, w)))
    s = jnp.where(chosen < 0, -1, 1).astype(q.dtype)
    return _components.stack((s * w, s * x, s * y, s * z))

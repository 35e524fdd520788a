"""Rotation algebra on components: a quaternion as four arrays, a vector as three.

The solvers hold a batch of bodies as a structure of arrays (``spinax.ComponentState``): one
array per component, each of the batch's shape, instead of ``(..., 4)`` and ``(..., 3)``.
XLA on CPU then emits loops with unit stride over the bodies that vectorise, where the
interleaved layout needs strided access (docs/benchmarks.md). The array functions of
``spinax.quaternion`` and ``spinax._math`` are these functions applied to the unstacked last
axis, so each formula has one home. Every function broadcasts its components.
"""

import math

import jax
import jax.numpy as jnp
from jax import lax
from jaxtyping import Array, ArrayLike

Quat = tuple[Array, Array, Array, Array]
Vec = tuple[Array, Array, Array]
Torque = Vec | None  # None: a torque-free body (no additions at all)


def unstack(x: ArrayLike) -> tuple[Array, ...]:
    """The components of ``x`` along its last axis."""
    x = jnp.asarray(x)
    return tuple(x[..., i] for i in range(x.shape[-1]))


def stack(components: tuple[ArrayLike, ...]) -> Array:
    """Inverse of ``unstack``: the components as the last axis (broadcast to one shape)."""
    return jnp.stack(jnp.broadcast_arrays(*components), axis=-1)


def add(a: tuple, b: tuple) -> tuple:
    """``a + b`` componentwise."""
    return tuple(x + y for x, y in zip(a, b, strict=True))


def axpy(alpha, x: tuple, y: tuple) -> tuple:
    """``y + α x`` componentwise (``α`` a scalar or an array of the batch's shape)."""
    return tuple(b + alpha * a for a, b in zip(x, y, strict=True))


def scale(alpha, x: tuple) -> tuple:
    """``α x`` componentwise."""
    return tuple(alpha * a for a in x)


def product(a: Vec, b: Vec) -> Vec:
    """The componentwise product ``(a1 b1, a2 b2, a3 b3)``, e.g. ``L = I ω`` in principal axes."""
    return tuple(x * y for x, y in zip(a, b, strict=True))


def dot(a: tuple, b: tuple) -> Array:
    """``a · b`` over the components."""
    out = a[0] * b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        out = out + x * y
    return out


def cross(a: Vec, b: Vec) -> Vec:
    """The cross product ``a × b``."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def multiply(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a ⊗ b = (a0 b0 − a·b, a0 b + b0 a + a × b)``."""
    av, bv = a[1:], b[1:]
    scalar = a[0] * b[0] - dot(av, bv)
    c = cross(av, bv)
    return (scalar, *(a[0] * bv[i] + b[0] * av[i] + c[i] for i in range(3)))


def conjugate(q: Quat) -> Quat:
    """``q* = (q0, −q1, −q2, −q3)``."""
    return (q[0], -q[1], -q[2], -q[3])


def times_pure(q: Quat, v: Vec) -> Quat:
    """``q ⊗ [0, v]``: twice the quaternion rate ``q̇ = ½ q ⊗ [0, ω^B]`` for ``v = ω^B``."""
    qv = q[1:]
    c = cross(qv, v)
    return (-dot(qv, v), *(q[0] * v[i] + c[i] for i in range(3)))


def rotate(q: Quat, v: Vec) -> Vec:
    """``v^G = q v^B q*`` for a unit ``q``, as ``v + (q0 t + u × t)`` with ``t = 2 u × v``
    (15 multiplications fewer than two Hamilton products).

    The increment is summed before it is added to ``v``: one rounding at the scale of ``v``,
    not two. For the small rotations of a time step the two roundings recur alike every step,
    and in float32 they drifted ``|L|``, so the energy, by 1.6e-3 over 10⁵ Buss steps
    (6e-5 with one; docs/float32.md)."""
    u = q[1:]
    t = scale(2, cross(u, v))
    c = cross(u, t)
    return tuple(v[i] + (q[0] * t[i] + c[i]) for i in range(3))


def rotate_inverse(q: Quat, v: Vec) -> Vec:
    """``v^B = q* v^G q``: global components to body components."""
    return rotate(conjugate(q), v)


# π/2 in parts whose products n·part are exact for the |n| that occur (Cody & Waite,
# "Software Manual for the Elementary Functions", 1980), so that r = x − n π/2 keeps its digits:
# float64 a 33-bit head (exact for |n| < 2²⁰) and the rest (r to ~1e-27 absolute); float32
# parts of 8, 11 and 24 bits (exact for |n| < 2¹³; the split of Cephes' sinf, S. L. Moshier,
# "Methods and Programs for Mathematical Functions", 1989).
_PI_2_PARTS = {
    jnp.dtype(jnp.float64): (1.5707963267341256, 6.077100506506192e-11),
    jnp.dtype(jnp.float32): (1.5703125, 4.837512969970703125e-4, 7.54978995489188216e-8),
}
# Taylor coefficients of (sin r − r)/r³ and (cos r − 1)/r² in z = r², exact to 1e-19 on
# |r| <= π/4; float32 takes the first 4 and 5 (their next terms are below 2⁻²⁸ there).
_SIN = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9))
_COS = tuple((-1) ** k / math.factorial(2 * k) for k in range(1, 10))
_TERMS = {jnp.dtype(jnp.float64): (8, 9), jnp.dtype(jnp.float32): (4, 5)}


def horner(z: Array, coefficients: tuple[float, ...]) -> Array:
    """``Σₖ cₖ zᵏ`` by Horner's rule (``coefficients`` from ``c₀``)."""
    acc = coefficients[-1]
    for c in coefficients[-2::-1]:
        acc = c + z * acc
    return acc


def materialised(*values: Array) -> tuple[Array, ...]:
    """``values``, unchanged, computed once into memory before their consumers run.

    XLA:CPU gives each output array of a step its own loop and copies a cheap producer (a
    cosine polynomial, say) into every loop that reads it: a value that all four components of
    a quaternion product read is computed four times. It does not copy a division, so each
    value is divided by a run-time one (``1 + 0·x``, exactly 1 for finite ``x``; a constant
    one would be folded away): the same numbers, fewer operations. (``lax.optimization_barrier``
    does not help: XLA:CPU removes it before fusing.)
    """
    one = 1 + 0 * values[0]
    return tuple(v / one for v in values)


def _reduced(x: Array) -> tuple[Array, Array, Array]:
    """``(quadrant, sin r, cos r − 1)`` for ``x = n π/2 + r``, ``r ∈ [−π/4, π/4]``,
    ``quadrant = n mod 4`` (see ``sincos``)."""
    n = jnp.round(x * (2 / math.pi))
    r = x
    for part in _PI_2_PARTS[x.dtype]:
        r = r - n * part
    z = r * r
    sin_terms, cos_terms = _TERMS[x.dtype]
    # n mod 4 in floating point (exact for every integer n of the dtype): a float → int
    # conversion has no AVX2 instruction for int64 and would make XLA:CPU scalarise the loop
    quadrant = n - 4 * jnp.floor(n / 4)
    return quadrant, r + r * z * horner(z, _SIN[:sin_terms]), z * horner(z, _COS[:cos_terms])


def _select(quadrant: Array, q0: Array, q1: Array, q2: Array, q3: Array) -> Array:
    return jnp.where(
        quadrant == 0, q0, jnp.where(quadrant == 1, q1, jnp.where(quadrant == 2, q2, q3))
    )


def sincos(x: Array) -> tuple[Array, Array]:
    """``(sin x, cos x)`` by arithmetic that XLA vectorises (within 1.3 units of 2⁻⁵³
    absolute in float64, of 2⁻²⁴ in float32, where numpy's float32 sine is within 1.15).

    XLA:CPU calls scalar libm for ``sin``/``cos`` (float32 too: LLVM's ``llvm.sin.v8f32`` is
    split into eight ``sinf`` calls); NO_SQUISH needs five pairs per body and step, which then
    dominate its cost. Here: reduction to ``r ∈ [−π/4, π/4]`` with ``x = n π/2 + r`` (valid for
    ``|x| < 2²⁰`` in float64 and ``|x| < 2¹³`` in float32, far beyond a rotation per
    sub-step), Taylor polynomials in ``r²``, and the quadrant ``n mod 4`` by selects. Gradients
    are those of the polynomials (``cos``, ``−sin`` to round-off). Other dtypes keep
    ``jnp.sin``/``jnp.cos``.
    """
    if x.dtype not in _PI_2_PARTS:
        return jnp.sin(x), jnp.cos(x)
    quadrant, s, c_minus_1 = _reduced(x)
    c = 1 + c_minus_1
    return _select(quadrant, s, c, -s, -c), _select(quadrant, c, -s, -c, s)


def sin_cosm1(x: Array) -> tuple[Array, Array]:
    """``(sin x, cos x − 1)``, the second to its own relative precision for ``|x| <= π/4``
    (``sincos``'s polynomial before its last addition), where ``cos x`` rounded next to 1
    would keep only ``eps/2`` absolute.

    For rotations by small angles applied as ``v + ((cos x − 1) v + sin x w)``: the rounding of
    ``cos x`` next to 1 is the same every step for a steady rotation, so ``c v + s w`` scales
    ``|v|`` by the same ``1 + O(eps)`` every step (in float32 a linear drift of ``|L|``, 1e-2 in
    energy over 10⁵ NO_SQUISH steps); the increment form leaves ``|v|`` exact to ``O(eps x²)``.
    """
    if x.dtype not in _PI_2_PARTS:
        return jnp.sin(x), jnp.cos(x) - 1
    quadrant, s, c_minus_1 = _reduced(x)
    return _select(quadrant, s, 1 + c_minus_1, -s, -1 - c_minus_1), _select(
        quadrant, c_minus_1, -s - 1, -2 - c_minus_1, s - 1
    )


# Cephes' atan (S. L. Moshier, "Methods and Programs for Mathematical Functions", 1989):
# atan t = t + t z P(z)/Q(z), z = t², to 1.8e-16 relative on |t| <= 0.66; coefficients from c₀.
_ATAN_P = (
    -6.485021904942025371773e1,
    -1.228866684490136173410e2,
    -7.500855792314704667340e1,
    -1.615753718733365076637e1,
    -8.750608600031904122785e-1,
)
_ATAN_Q = (
    1.945506571482613964425e2,
    4.853903996359136964868e2,
    4.328810604912902668951e2,
    1.650270098316988542046e2,
    2.485846490142306297962e1,
    1.0,
)
_PI_LOW = 1.2246467991473532e-16  # π − fl(π), added where π/4, π/2 or π is


def atan2(y: ArrayLike, x: ArrayLike) -> Array:
    """``atan2(y, x) ∈ [−π, π]`` by arithmetic that XLA vectorises (within 2 ulp in float64,
    where ``jnp.arctan2`` is within 1); other dtypes keep ``jnp.arctan2``.

    XLA:CPU calls scalar libm for float64 ``atan2``, the whole cost of an Euler-angle
    conversion (``python -m spinax.bench rotation`` measures it). The octant by selects
    (``t = min/max`` of ``|x|, |y|``), ``t > 0.66`` reduced by
    ``atan t = π/4 + atan((t − 1)/(t + 1))``, then Cephes' rational function. Signed zeros,
    infinities and NaN as ``jnp.arctan2``; subnormal inputs count as 0 (XLA:CPU flushes them).
    The derivative is ``jnp.arctan2``'s, ``(x dy − y dx)/(x² + y²)``.
    """
    if jnp.result_type(y, x) != jnp.float64:
        return jnp.arctan2(y, x)
    return _atan2(*jnp.broadcast_arrays(jnp.asarray(y, float), jnp.asarray(x, float)))


@jax.custom_jvp
def _atan2(y: Array, x: Array) -> Array:
    ax, ay = jnp.abs(x), jnp.abs(y)
    small, large = jnp.minimum(ax, ay), jnp.maximum(ax, ay)
    # t = small/large, reduced to (t − 1)/(t + 1) = (small − large)/(small + large): one
    # division (XLA:CPU gives each division with several readers a loop and an array of its
    # own). (0, 0) → 0 and (∞, ∞) → π/4 by the double where: their ratio is NaN.
    same = small == large
    reduced = (small > 0.66 * large) | (same & (large != 0))
    numerator = jnp.where(reduced, small - large, small)
    denominator = jnp.where(reduced, small + large, large)
    t = jnp.where(same, 0, numerator / jnp.where(same, 1, denominator))
    z = t * t
    r = t + t * z * (horner(z, _ATAN_P) / horner(z, _ATAN_Q))
    r = jnp.where(reduced, (math.pi / 4 + _PI_LOW / 4) + r, r)
    r = jnp.where(ay > ax, (math.pi / 2 + _PI_LOW / 2) - r, r)
    r = jnp.where(jnp.signbit(x), (math.pi + _PI_LOW) - r, r)
    return jnp.where(jnp.signbit(y), -r, r)


@_atan2.defjvp
def _atan2_jvp(primals, tangents):
    y, x = primals
    dy, dx = tangents
    return _atan2(y, x), (x * dy - y * dx) / (x * x + y * y)


# Taylor coefficients of cos(θ/2) and sin(θ/2)/θ in θ², exact to float64 round-off for θ² <= 1
# (next terms 6e-22 and 4e-20 there).
_COS_HALF = tuple((-1) ** k / (4**k * math.factorial(2 * k)) for k in range(9))
_SINC_HALF = tuple((-1) ** k / (2 * 4**k * math.factorial(2 * k + 1)) for k in range(8))
_SERIES_BOUND = 1.0  # θ² (or α²): a rotation of up to 1 rad per call


def series_or_closed(x: Array, series: tuple, closed) -> tuple:
    """``series`` where ``x <= 1``, ``closed(x)`` elsewhere, elementwise; ``closed`` runs only
    when some element of the batch needs it (one ``lax.cond``, a select under ``vmap``; for a
    single value always).

    The series values are computed outside the branch, so an element's result is the same bit
    for bit whichever branch its batch took: a fast body never changes a slow body's numbers.
    ``closed`` sees 1 in place of the series' elements (a safe argument, so gradients
    through the unused branch stay finite).
    """
    small = x <= _SERIES_BOUND

    def both(x):
        return tuple(
            jnp.where(small, a, b)
            for a, b in zip(series, closed(jnp.where(small, _SERIES_BOUND, x)), strict=True)
        )

    if x.size == 1:  # a branch costs more than the closed form of one value
        return both(x)
    return lax.cond(jnp.all(small), lambda _: series, both, x)


def _half_angle_closed(theta_sq: Array) -> tuple[Array, Array]:
    theta = jnp.sqrt(theta_sq)
    sin, cos = sincos(theta / 2)
    return cos, sin / theta


def half_angle(theta_sq: ArrayLike) -> tuple[Array, Array]:
    """``(cos(θ/2), sin(θ/2)/θ)`` as functions of ``θ²``: Taylor polynomials for ``θ² <= 1``
    (a rotation of up to 57°, every practical time step), ``sincos`` beyond.

    Horner's form rounds once, at the last addition: for a body turning steadily the same
    rounding recurs every step, and two roundings drifted |q| by 2e-13 over 1e4 steps. The
    polynomials keep values and gradients finite at ``θ = 0``.
    """
    theta_sq = jnp.asarray(theta_sq)
    series = (horner(theta_sq, _COS_HALF), horner(theta_sq, _SINC_HALF))
    return series_or_closed(theta_sq, series, _half_angle_closed)


def exp(r: Vec) -> Quat:
    """Exponential map: the rotation vector ``r = θ n`` to ``(cos θ/2, n sin θ/2)``, by
    ``half_angle`` (no trigonometry for rotations of up to 57°, the vectorised ``sincos``
    beyond it)."""
    cos_half, s = half_angle(dot(r, r))
    return (cos_half, *(s * x for x in r))


def log(q: Quat) -> Vec:
    """Logarithm map of a unit quaternion: ``θ n`` with ``θ ∈ [0, π]`` (the shorter arc;
    ``q`` and ``−q`` give the same vector, except at exactly ``θ = π``).

    ``θ/|v| = 2 atan2(|v|, |w|)/|v|`` with ``(w, v) = ±q``, ``w >= 0``; for ``|v|² < 1e-5`` the
    series ``(2/w)(1 − x²/3 + x⁴/5)``, ``x = |v|/w``, is exact to round-off (next term x⁶/7) and
    keeps the gradient finite at the identity (double ``where``).
    """
    sign = jnp.where(q[0] < 0, -1, 1).astype(q[0].dtype)
    w, v = sign * q[0], scale(sign, q[1:])
    v_sq = dot(v, v)
    small = v_sq < 1e-5
    v_norm = jnp.sqrt(jnp.where(small, 1, v_sq))
    w_small = jnp.where(small, w, 1)
    x_sq = v_sq / (w_small * w_small)
    series = (2 / w_small) * (1 - x_sq / 3 + x_sq * x_sq / 5)
    exact = 2 * atan2(v_norm, jnp.where(small, 1, w)) / v_norm  # the vectorised atan2
    return scale(jnp.where(small, series, exact), v)


def slerp(q0: Quat, q1: Quat, s: ArrayLike) -> Quat:
    """Spherical linear interpolation ``q₀ ⊗ Exp(s Log(q₀* ⊗ q₁))`` between unit quaternions
    along the shorter arc: unit norm for every ``s``, ``q₀`` at ``s = 0`` and ``±q₁`` at
    ``s = 1`` (Shoemake, SIGGRAPH 1985)."""
    return multiply(q0, exp(scale(s, log(multiply(conjugate(q0), q1)))))


def normalize(q: Quat) -> Quat:
    """``q / |q|`` as ``q · (√s / s)``, ``s = q·q``: one square root and one division for four
    products.

    Not ``lax.rsqrt`` (nor ``1 / √s``, which XLA rewrites to it): XLA:CPU's float64 reciprocal
    square root took 4× as long as a square root and a division (41.8 against 10.5 µs per 1e4
    values on a 2-core AMD EPYC, AVX2), which give the same number to within one ulp.

    No guard for ``q = 0``: a zero quaternion becomes NaN (a select here keeps XLA:CPU from
    vectorising the fused step; ``spinax.integrate`` rejects zero quaternions at entry).
    """
    squared = dot(q, q)
    r = jnp.sqrt(squared) / squared
    return tuple(x * r for x in q)

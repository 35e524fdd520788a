"""The component algebra's series-or-closed-form switch (``spinax._components.series_or_closed``):
accuracy on both sides of the bound, the closed form skipped for a batch of small arguments, and
one body's numbers independent of the others' branch."""

import jax
import jax.numpy as jnp
import mpmath
import numpy as np

from spinax import _components as C
from spinax.solvers import _lie

# θ² (or α²) on both sides of the bound 1, the bound itself included
ARGUMENTS = np.concatenate([np.linspace(0.0, 1.0, 401), np.linspace(1.0, 30.0, 117)[1:]])


def test_half_angle_matches_numpy_on_both_sides_of_the_bound():
    """``(cos θ/2, sin(θ/2)/θ)``: Taylor polynomials for θ² <= 1, sincos beyond, to 2 ulp."""
    cos_half, sinc_half = C.half_angle(jnp.asarray(ARGUMENTS))
    theta = np.sqrt(ARGUMENTS)
    safe = np.where(theta > 0, theta, 1.0)
    np.testing.assert_allclose(cos_half, np.cos(theta / 2), rtol=0, atol=2.3e-16)
    expected = np.where(theta > 0, np.sin(theta / 2) / safe, 0.5)
    np.testing.assert_allclose(sinc_half, expected, rtol=4.5e-16, atol=0)


def test_dexpinv_coefficient_matches_40_digits_on_both_sides_of_the_bound():
    """``c(α) = (1 − (α/2) cot(α/2)) / α²``: its Bernoulli series for α² <= 1, where the closed
    form cancels, and the closed form beyond, against mpmath."""
    mpmath.mp.dps = 40
    angle_sq = ARGUMENTS[1:]

    def exact(x):
        half = mpmath.sqrt(mpmath.mpf(float(x))) / 2
        return float((1 - half * mpmath.cot(half)) / mpmath.mpf(float(x)))

    expected = np.array([exact(x) for x in angle_sq])
    actual = np.asarray(_lie._dexpinv_coefficient(jnp.asarray(angle_sq)))
    series = angle_sq <= 1
    np.testing.assert_allclose(actual[series], expected[series], rtol=3e-16, atol=0)
    # the closed form: a few roundings, those of x cot x amplified by the cancellation in
    # 1 − x cot x (x = α/2), by 8.4 at α² = 1.25 and below 1 from α² = 10
    x = np.sqrt(angle_sq[~series]) / 2
    condition = np.abs(x / np.tan(x)) / np.abs(1 - x / np.tan(x))
    error = np.abs(actual[~series] / expected[~series] - 1)
    assert np.all(error <= np.finfo(float).eps * (3 + condition))
    assert float(_lie._dexpinv_coefficient(jnp.asarray([0.0, 0.0]))[0]) == 1 / 12


def test_closed_form_is_skipped_for_a_batch_of_small_arguments(monkeypatch):
    """A batch whose arguments are all within the series' bound never evaluates the closed form
    (replaced here by NaN); a batch with one large argument does, for that one only."""
    monkeypatch.setattr(C, "_half_angle_closed", lambda t: (t * jnp.nan, t * jnp.nan))
    small = jnp.asarray(ARGUMENTS[:401])
    assert np.all(np.isfinite(np.asarray(C.half_angle(small))))
    mixed = C.half_angle(jnp.append(small, 4.0))
    assert np.all(np.isfinite(np.asarray(mixed)[:, :-1])) and np.all(np.isnan(mixed[0][-1]))


def test_a_large_argument_leaves_the_small_ones_bit_for_bit():
    """Which branch a batch takes changes none of its small elements' values or gradients."""

    def values_and_grads(theta_sq):
        values = C.half_angle(theta_sq)
        grads = jax.grad(lambda t: sum(jnp.sum(v) for v in C.half_angle(t)))(theta_sq)
        return jnp.stack([*values, grads])

    small = jnp.asarray(ARGUMENTS[:401])
    alone = jax.jit(values_and_grads)(small)
    beside = jax.jit(values_and_grads)(jnp.append(small, 4.0))
    np.testing.assert_array_equal(beside[:, :-1], alone)


def test_sincos_matches_numpy_in_both_dtypes_and_compiles_without_libm():
    """``sincos`` against float64 numpy over every quadrant up to its bounds (|x| < 2²⁰ in
    float64, 2¹³ in float32): within 1.3 units of 2⁻⁵³ and 2⁻²⁴ absolute (1.25 measured; numpy's own
    float32 sine: 1.15); no ``sine``/``cosine`` left in the compiled program (XLA:CPU would
    call scalar libm for them, float32 included)."""
    for dtype, bound, unit in ((np.float64, 2.0**20, 2.0**-53), (np.float32, 2.0**13, 2.0**-24)):
        x = np.concatenate([np.linspace(-7.0, 7.0, 20001), np.linspace(-bound, bound, 20001)])
        x = jnp.asarray(x.astype(dtype))
        compiled = jax.jit(C.sincos).lower(x).compile()
        assert "sine(" not in compiled.as_text() and "cosine(" not in compiled.as_text()
        sin, cos = compiled(x)
        assert sin.dtype == cos.dtype == dtype
        exact = np.asarray(x, np.float64)
        for value, expected in ((sin, np.sin(exact)), (cos, np.cos(exact))):
            error = np.max(np.abs(np.asarray(value, np.float64) - expected)) / unit
            assert error <= 1.3, (dtype, error)

"""spinax.special: Jacobi elliptic functions and elliptic integrals against known values,
scipy.special, quadrature and the DETEST B5 ODE; jit/vmap, gradients and float32."""

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest
import scipy.integrate
import scipy.special as sp

from spinax import special
from spinax.special._carlson import rf_and_rj
from spinax.special._partials import per_element_jvp

ellipj = jax.jit(special.ellipj)
ellipk = jax.jit(special.ellipk)
ellipkinc = jax.jit(special.ellipkinc)
ellippiinc = jax.jit(special.ellippiinc)
ellippi = jax.jit(special.ellippi)


def _parameters(rng, n):
    """Parameters m over [0, 1 − 1e-9]: uniform, log-spaced towards 1 and the end points."""
    return np.concatenate(
        [rng.uniform(0, 1, n), 1 - 10 ** rng.uniform(-9, 0, n), [0.0, 1e-300, 1e-12, 1 - 1e-9]]
    )


# --- Jacobi elliptic functions ---


def test_ellipj_matches_scipy(rng):
    m = _parameters(rng, 1500)
    u = rng.uniform(-100, 100, m.size)
    sn, cn, dn, am = (np.asarray(f) for f in ellipj(u, m))
    sn_ref, cn_ref, dn_ref, am_ref = sp.ellipj(u, m)
    np.testing.assert_allclose(sn, sn_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(cn, cn_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(am, am_ref, rtol=1e-13, atol=1e-13)
    # scipy's own dn (Cephes cos φ0/cos(φ1 − φ0)) errs by up to 6e-13 near m = 1 and 1.2e-13
    # at (u, m) = (−94.02, 0.0603), where ours equals mpmath's to the last bit: the identity
    # dn² = 1 − m + m cn² on scipy's cn is the oracle here, plus the mpmath values below.
    np.testing.assert_allclose(dn, np.sqrt((1 - m) + m * cn_ref**2), rtol=0, atol=1e-13)
    np.testing.assert_allclose(dn, dn_ref, rtol=0, atol=1e-12)


def test_ellipj_known_values():
    # 20-digit values from mpmath.ellipfun (dps = 40); the first is where scipy's dn errs 3.5e-13.
    u = np.array([33.475561957367916, 99.12805314640318, 50.0, 7.5])
    m = np.array([0.9999999966836806, 0.999999763582417, 0.5, 0.999999])
    expected = np.array(
        [
            [-0.99999999999850088618, 1.7315390983636161036e-6, 5.7613519844923624289e-5],
            [-0.99999999982602606584, -1.8653360777280983313e-5, 4.865855841894956688e-4],
            [-0.99909910609881069582, -0.042437909851421856737, 0.70774323599472054872],
            [0.99999961265413675842, 8.8016565284402612482e-4, 1.3321752143706659991e-3],
        ]
    )
    sn, cn, dn, _ = ellipj(u, m)
    np.testing.assert_allclose(np.stack([sn, cn, dn], -1), expected, rtol=2e-12, atol=1e-14)


def test_ellipj_limits():
    u = np.linspace(-40, 40, 81)
    sn, cn, dn, am = ellipj(u, np.zeros_like(u))
    np.testing.assert_allclose(
        np.stack([sn, cn, dn, am]), [np.sin(u), np.cos(u), 1 + 0 * u, u], atol=1e-14
    )
    sn, cn, dn, am = ellipj(u, np.ones_like(u))
    gd = 2 * np.arctan(np.tanh(u / 2))
    sech = 1 / np.cosh(u)
    np.testing.assert_allclose(np.stack([sn, cn, dn, am]), [np.tanh(u), sech, sech, gd], atol=1e-15)
    outside = ellipj(np.array([1.0, 1.0]), np.array([-0.1, 1.1]))
    assert np.all(np.isnan(np.asarray(outside)))


def test_ellipj_detest_b5_ode():
    """DETEST B5 (Hull et al. 1972): y' = (y2 y3, −y1 y3, −0.51 y1 y2), y(0) = (0, 1, 1) has
    the solution (sn, cn, dn)(t | 0.51): an oracle independent of scipy.special."""

    def rhs(t, y):
        return [y[1] * y[2], -y[0] * y[2], -0.51 * y[0] * y[1]]

    t = np.linspace(0, 20, 81)
    sol = scipy.integrate.solve_ivp(
        rhs, (0, 20), [0, 1, 1], "DOP853", t_eval=t, rtol=1e-13, atol=1e-13
    )
    sn, cn, dn, _ = ellipj(t, np.full_like(t, 0.51))
    np.testing.assert_allclose(np.stack([sn, cn, dn]), sol.y, rtol=0, atol=1e-11)


def test_ellipk_matches_scipy(rng):
    m = np.concatenate([_parameters(rng, 500), -(10 ** rng.uniform(-3, 2, 50))])
    np.testing.assert_allclose(ellipk(m), sp.ellipk(m), rtol=1e-14)
    assert np.isinf(ellipk(np.array([1.0]))[0]) and np.isnan(ellipk(np.array([1.5]))[0])


# --- Legendre and Carlson integrals ---


def test_ellipkinc_matches_scipy(rng):
    m = _parameters(rng, 1500)
    phi = rng.uniform(-20, 20, m.size)
    np.testing.assert_allclose(ellipkinc(phi, m), sp.ellipkinc(phi, m), rtol=1e-13, atol=1e-13)
    at_one = np.array([-1.2, 0.3, 1.5])
    np.testing.assert_allclose(
        ellipkinc(at_one, np.ones(3)), np.arctanh(np.sin(at_one)), rtol=1e-14
    )


def test_carlson_match_scipy(rng):
    x, y, z, p = (10 ** rng.uniform(-5, 3, 2000) for _ in range(4))
    x[:100] = 0  # R(0, y, z): the complete integrals
    np.testing.assert_allclose(special.elliprf(x, y, z), sp.elliprf(x, y, z), rtol=1e-14)
    np.testing.assert_allclose(special.elliprj(x, y, z, p), sp.elliprj(x, y, z, p), rtol=1e-13)
    np.testing.assert_allclose(special.elliprc(x, y), sp.elliprc(x, y), rtol=1e-14)
    # Near-equal arguments take R_C's series branch.
    near = y * (1 + rng.uniform(-1e-5, 1e-5, y.size))
    np.testing.assert_allclose(special.elliprc(y, near), sp.elliprc(y, near), rtol=1e-15)


def _pi_quad(n, phi, m):
    integrand = lambda th: 1 / ((1 - n * np.sin(th) ** 2) * np.sqrt(1 - m * np.sin(th) ** 2))
    return scipy.integrate.quad(integrand, 0, phi, epsabs=0, epsrel=1e-13, limit=500)[0]


def test_ellippiinc_known_values_and_quadrature(rng):
    # mpmath.ellippi (dps 40), DLMF convention, including amplitudes beyond π/2.
    n = np.array([-3.0, 0.5, -40.0, 0.9])
    phi = np.array([1.2, -0.8, 7.0, 2.0])
    m = np.array([0.7, 0.3, 0.9, 0.99])
    expected = [
        0.77539440699219742979,
        -0.91921186005692192743,
        1.3392589163351319879,
        37.809479899700824195,
    ]
    np.testing.assert_allclose(ellippiinc(n, phi, m), expected, rtol=1e-13)
    n = -(10 ** rng.uniform(-2, 3, 12))
    phi = rng.uniform(-12, 12, 12)
    m = rng.uniform(0, 0.999, 12)
    quad = [_pi_quad(*args) for args in zip(n, phi, m, strict=True)]
    np.testing.assert_allclose(ellippiinc(n, phi, m), quad, rtol=1e-12)
    complete = [_pi_quad(a, np.pi / 2, b) for a, b in zip(n, m, strict=True)]
    np.testing.assert_allclose(ellippi(n, m), complete, rtol=1e-12)


def test_ellippiinc_at_large_negative_characteristics():
    """n from −2 to −5e11 (a free body with two nearly equal moments), where the duplication's
    arguments would spread beyond its fixed steps (1.6% wrong at n = −5e11 before n' = m/n,
    DLMF 19.7.9): within 1e-13 of mpmath (dps 40), small amplitudes included."""
    n = np.repeat([-2.0, -1e3, -1e6, -5e11], 3)
    m = np.tile([0.0, 0.36, 0.92], 4)
    phi = np.array([0.3, 1.2, -0.7, 1e-6, 4.0, 1.5, -2.5, 0.9, 1e-3, 7.0, -1.1, 3e-7])
    mpmath.mp.dps = 40
    expected = [float(mpmath.ellippi(*args)) for args in zip(n, phi, m, strict=True)]
    np.testing.assert_allclose(ellippiinc(n, phi, m), expected, rtol=1e-13)


def test_legendre_integrals_continuous_across_half_periods():
    m = np.full(4, 0.8)
    n = np.full(4, -2.0)
    for k in (1, -3):
        edge = k * np.pi / 2
        phi = edge + np.array([-1e-9, 1e-9, -1e-12, 1e-12])
        for f in (lambda p: ellipkinc(p, m), lambda p: ellippiinc(n, p, m)):
            values = np.asarray(f(phi))
            assert abs(values[0] - values[1]) < 5e-9 and abs(values[2] - values[3]) < 5e-12


# --- jit, vmap, gradients, float32 ---


def test_vmap_equals_batched_call(rng):
    u, m = rng.uniform(-5, 5, 7), rng.uniform(0, 1, 7)
    mapped = jax.vmap(special.ellipj)(u, m)
    for a, b in zip(mapped, ellipj(u, m), strict=True):
        np.testing.assert_array_equal(a, b)
    phi = rng.uniform(-5, 5, 7)
    np.testing.assert_allclose(
        jax.vmap(special.ellippiinc)(-m, phi, m), ellippiinc(-m, phi, m), rtol=1e-15
    )


def test_ellipj_derivatives(rng):
    """d/du (sn, cn, dn, am) = (cn dn, −sn dn, −m sn cn, dn) (DLMF 22.13.1–3); d/dm against
    central differences; finite at m = 0 and m = 1."""
    u = np.concatenate([rng.uniform(-30, 30, 10), [0.0, 3.0, 3.0]])
    m = np.concatenate([rng.uniform(0.01, 0.99, 10), [0.5, 0.0, 1.0]])
    jac_u = jax.jit(jax.vmap(jax.jacfwd(special.ellipj, argnums=0)))
    jac_m = jax.jit(jax.vmap(jax.jacrev(special.ellipj, argnums=1)))
    sn, cn, dn, _ = ellipj(u, m)
    expected = np.stack([cn * dn, -sn * dn, -m * sn * cn, dn])
    np.testing.assert_allclose(np.stack(jac_u(u, m)), expected, atol=1e-12)
    dm = np.stack(jac_m(u, m))
    assert np.all(np.isfinite(dm[:, :-1])), "finite d/dm for m in [0, 1)"
    h = 1e-6
    fd = (np.stack(ellipj(u, m + h)) - np.stack(ellipj(u, m - h))) / (2 * h)
    np.testing.assert_allclose(dm[:, :10], fd[:, :10], rtol=1e-6, atol=1e-6)


def test_integral_derivatives_in_amplitude(rng):
    phi = rng.uniform(-8, 8, 9)
    m = rng.uniform(0, 0.99, 9)
    n = -rng.uniform(0, 20, 9)
    s2 = np.sin(phi) ** 2
    d_f = jax.jit(jax.vmap(jax.grad(special.ellipkinc)))(phi, m)
    d_pi = jax.jit(jax.vmap(jax.grad(special.ellippiinc, argnums=1)))(n, phi, m)
    np.testing.assert_allclose(d_f, 1 / np.sqrt(1 - m * s2), rtol=1e-12)
    np.testing.assert_allclose(d_pi, 1 / ((1 - n * s2) * np.sqrt(1 - m * s2)), rtol=1e-12)


def test_float32(rng):
    u = rng.uniform(-20, 20, 50).astype(np.float32)
    m = rng.uniform(0, 0.99, 50).astype(np.float32)
    out = ellipj(u, m)
    assert all(f.dtype == jnp.float32 for f in out)
    ref = sp.ellipj(u.astype(np.float64), m.astype(np.float64))
    np.testing.assert_allclose(np.stack(out[:3]), np.stack(ref[:3]), atol=2e-5)
    phi = rng.uniform(-5, 5, 50).astype(np.float32)
    f = ellipkinc(phi, m)
    assert f.dtype == jnp.float32
    np.testing.assert_allclose(
        f, sp.ellipkinc(phi.astype(np.float64), m.astype(np.float64)), rtol=2e-6
    )


@pytest.mark.parametrize("fn", [special.elliprf, special.elliprc])
def test_integer_arguments_become_float(fn):
    args = (1, 2, 3)[: 3 if fn is special.elliprf else 2]
    assert jnp.issubdtype(fn(*args).dtype, jnp.floating)


def test_carlson_with_few_duplications_for_close_arguments(rng):
    """``rf_and_rj(..., steps=2)`` (the exact flow's series arcs) for arguments within 1.6e-2
    of their common scale, which runs R_C by its series: scipy's values to 1e-15."""
    scale = rng.uniform(0.1, 10.0, 400)
    x, y, z, p = (scale * (1 + rng.uniform(-1.6e-2, 1.6e-2, 400)) for _ in range(4))
    rf, rj = rf_and_rj(x, y, z, p, steps=2)
    np.testing.assert_allclose(rf, sp.elliprf(x, y, z), rtol=1e-15, atol=0)
    np.testing.assert_allclose(rj, sp.elliprj(x, y, z, p), rtol=1e-15, atol=0)


def _jacobi_stack(u, m):
    sn, cn, dn, am = special.ellipj(u, m)
    return jnp.stack([sn, cn, dn, am])


def test_ellipj_derivative_rule_against_mpmath():
    """The analytic derivatives of (sn, cn, dn, am) in u and m, forward and reverse mode, against
    mpmath's numerical derivatives (dps 30) at ordinary points, past a half period (am > π/2),
    and at the edges u = 0, m = 0, m = 1 − 1e-12 and m = 1 (the free body's separatrix)."""
    u = np.array([0.7, -2.5, 12.0, 1.3, 0.0, 2.0, 2.0, -1.5, 4.0])
    m = np.array([0.3, 0.8, 0.6, 0.0, 0.5, 1 - 1e-12, 1.0, 1.0, 1e-300])
    expected = []
    with mpmath.workdps(30):
        for ui, mi in zip(u, m, strict=True):
            mi = mpmath.mpf(mi)

            def f(name, x, y):
                return mpmath.ellipfun(name, x, m=y)

            sn, cn = f("sn", ui, mi), f("cn", ui, mi)
            # mpmath differentiates numerically about m (complex beyond m = 1: take the real part)
            d = [
                [
                    complex(mpmath.diff(lambda x, n=n, y=mi: f(n, x, y), ui)).real
                    for n in ("sn", "cn", "dn")
                ],
                [
                    complex(mpmath.diff(lambda y, n=n, x=ui: f(n, x, y), mi)).real
                    for n in ("sn", "cn", "dn")
                ],
            ]
            dn_du = complex(f("dn", ui, mi)).real  # d am/du = dn
            d_sn_dm, d_cn_dm = d[1][0], d[1][1]
            am_dm = float(cn) * d_sn_dm - float(sn) * d_cn_dm  # am = atan2(sn, cn)
            expected.append([[*d[0], dn_du], [*d[1], am_dm]])
    expected = np.array(expected)  # (point, u | m, function)
    forward = jax.jit(jax.vmap(jax.jacfwd(_jacobi_stack, argnums=(0, 1))))(u, m)
    reverse = jax.jit(jax.vmap(jax.jacrev(_jacobi_stack, argnums=(0, 1))))(u, m)
    for jac in (forward, reverse):
        got = np.stack([np.asarray(jac[0]), np.asarray(jac[1])], axis=1)
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


def test_ellipk_derivative_against_mpmath():
    m = np.array([0.0, 0.3, 0.9, 1 - 1e-12])
    with mpmath.workdps(30):
        expected = [float(mpmath.diff(mpmath.ellipk, mpmath.mpf(x))) for x in m]
    got = jax.jit(jax.vmap(jax.grad(special.ellipk)))(m)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    _, tangent = jax.jit(lambda x: jax.jvp(special.ellipk, (x,), (jnp.ones_like(x),)))(m)
    np.testing.assert_allclose(tangent, expected, rtol=1e-12)


def test_carlson_derivative_rule_against_mpmath():
    """R_F's and R_J's partial derivatives (the duplication's forward-mode derivatives, given to
    reverse mode as elementwise products), forward and reverse mode, against mpmath at ordinary
    points and with equal arguments (all four; p equal to one or two of x, y, z)."""
    points = np.array(
        [[0.3, 1.2, 2.5, 0.7], [1.0, 1.0, 1.0, 1.0], [0.5, 0.5, 2.0, 0.5], [1.0, 2.0, 3.0, 2.0]]
    )
    expected = []
    with mpmath.workdps(30):
        for point in points:
            args = [mpmath.mpf(a) for a in point]
            row = []
            for fn, arity in ((mpmath.elliprf, 3), (mpmath.elliprj, 4)):
                orders = [tuple(int(i == k) for i in range(arity)) for k in range(4)]
                row.append(
                    [
                        float(mpmath.diff(fn, args[:arity], n)) if k < arity else 0.0
                        for k, n in enumerate(orders)
                    ]
                )
            expected.append(row)
    expected = np.array(expected)  # (point, R_F | R_J, argument)

    def both(x, y, z, p):
        return jnp.stack(rf_and_rj(x, y, z, p))

    columns = (*points.T,)
    for jac in (jax.jacfwd, jax.jacrev):
        got = jax.jit(jax.vmap(jac(both, argnums=(0, 1, 2, 3))))(*columns)
        np.testing.assert_allclose(np.stack(got, axis=-1), expected, rtol=1e-11, atol=1e-13)


def test_partials_of_the_inputs_held_fixed_are_left_out(rng):
    """``per_element_jvp`` in a rule with symbolic zeros: each input's gradient alone, or any
    two together, is that input's block of the analytic gradient (the basis runs along the
    differentiated inputs only, so their order must line up with the tangents')."""

    @jax.custom_jvp
    def f(x, v, s):  # per element: sin(x) |v|² e^s
        return jnp.sin(x) * jnp.sum(v * v, axis=-1) * jnp.exp(s)

    f.defjvp(
        lambda primals, tangents: per_element_jvp(f.fun, primals, tangents, primals[0].shape),
        symbolic_zeros=True,
    )
    x, v, s = rng.normal(size=4), rng.normal(size=(4, 3)), rng.normal(size=4)
    value = np.sin(x) * np.sum(v * v, axis=-1) * np.exp(s)
    analytic = (value / np.tan(x), 2 * v * (value / np.sum(v * v, axis=-1))[:, None], value)

    def loss(*args):
        return jnp.sum(f(*args))

    for argnums in ((0,), (1,), (2,), (0, 2), (1, 2), (0, 1, 2)):
        got = jax.grad(loss, argnums=argnums)(x, v, s)
        for i, g in zip(argnums, got, strict=True):
            np.testing.assert_allclose(g, analytic[i], rtol=1e-13)

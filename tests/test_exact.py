"""spinax.exact: the exact torque-free and damped motions against closed forms, the GNI and
DETEST problems, the Dzhanibekov flip, scipy's DOP853/Radau, and central differences."""

import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate
import scipy.special as sp
from scipy.spatial.transform import Rotation

import spinax
from spinax import quaternion
from spinax.exact import damped_motion, free_motion, free_motion_principal

free_principal = jax.jit(free_motion_principal)
free = jax.jit(free_motion)
damped = jax.jit(damped_motion)


# --- oracles ---


def _qmul(a, b):
    a0, av, b0, bv = a[..., :1], a[..., 1:], b[..., :1], b[..., 1:]
    scalar = a0 * b0 - np.sum(av * bv, -1, keepdims=True)
    return np.concatenate([scalar, a0 * bv + b0 * av + np.cross(av, bv)], -1)


def _integrate(tensor, q0, w0, t, gamma=0.0, method="DOP853", tol=1e-13):
    """scipy reference for N bodies at once: q̇ = ½ q ⊗ [0, ω], I ω̇ = I ω × ω − γ I ω.

    ``tensor`` (N, 3, 3) in body components. Returns q (T, N, 4) and ω (T, N, 3).
    """
    tensor, q0, w0 = np.asarray(tensor), np.asarray(q0), np.asarray(w0)
    n = len(q0)

    def rhs(_, y):
        y = y.reshape(n, 7)
        q, w = y[:, :4], y[:, 4:]
        L = np.einsum("nij,nj->ni", tensor, w)
        w_dot = np.linalg.solve(tensor, np.cross(L, w)[..., None])[..., 0] - gamma * w
        q_dot = 0.5 * _qmul(q, np.concatenate([np.zeros((n, 1)), w], -1))
        return np.concatenate([q_dot, w_dot], -1).ravel()

    y0 = np.concatenate([q0, w0], -1).ravel()
    sol = scipy.integrate.solve_ivp(
        rhs, (t[0], t[-1]), y0, method=method, t_eval=t, rtol=tol, atol=tol
    )
    y = sol.y.T.reshape(len(t), n, 7)
    return y[..., :4], y[..., 4:]


def _diag(moments):
    return np.einsum("ni,ij->nij", np.asarray(moments), np.eye(3))


def _orientation_error(q, q_ref):
    """max over components of min(|q − q_ref|, |q + q_ref|): q and −q are one orientation."""
    q, q_ref = np.asarray(q), np.asarray(q_ref)
    return np.minimum(np.abs(q - q_ref).max(-1), np.abs(q + q_ref).max(-1))


def _unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


T30 = np.linspace(0.0, 30.0, 31)
N_BATCH = 16


def _random_bodies(rng, n):
    moments = rng.uniform(0.5, 3.0, (n, 3))
    return moments, _unit_quaternions(rng, n), 2 * rng.normal(size=(n, 3))


# --- asymmetric bodies, mixed batches: DOP853 ---


@pytest.mark.parametrize("n", [N_BATCH, pytest.param(100, marks=pytest.mark.slow, id="100-bodies")])
def test_random_bodies_match_dop853(rng, n):
    moments, q0, w0 = _random_bodies(rng, n)
    q_ref, w_ref = _integrate(_diag(moments), q0, w0, T30)
    q, w = free_principal(moments, q0, w0, T30)
    assert q.shape == (31, n, 4) and w.shape == (31, n, 3)
    assert _orientation_error(q, q_ref).max() < 1e-10
    np.testing.assert_allclose(w, w_ref, rtol=0, atol=1e-10)


def _mixed_batch(rng):
    """Spheres, tops about each axis (oblate and prolate), asymmetric bodies on both sides of
    the separatrix, steady rotations (about each axis, in a top's equal-moment plane, ω = 0)."""
    moments = np.array(
        [
            [2.0, 2.0, 2.0],  # sphere
            [1.5, 1.5, 1.5],  # sphere
            [3.0, 3.0, 5.0],  # oblate top, axis 3
            [5.0, 3.0, 3.0],  # oblate top, axis 1
            [3.0, 5.0, 3.0],  # oblate top, axis 2
            [4.0, 4.0, 2.0],  # prolate top, axis 3
            [2.0, 4.0, 4.0],  # prolate top, axis 1
            [1.0, 2.0, 3.0],  # asymmetric, about axis 3
            [3.0, 1.0, 2.0],  # asymmetric, about axis 2 (the smallest moment)
            [1.0, 2.0, 3.0],  # near the separatrix
            [1.0, 2.0, 3.0],  # steady about the intermediate axis
            [1.0, 2.0, 3.0],  # steady about axis 1
            [2.0, 3.0, 1.0],  # steady about axis 2
            [3.0, 3.0, 5.0],  # in the equal-moment plane
            [2.0, 4.0, 4.0],  # in the equal-moment plane
            [1.0, 2.0, 3.0],  # at rest
        ]
    )
    w0 = np.array(
        [
            [0.3, -1.2, 0.7],
            [0.0, 0.0, 2.0],
            [0.4, 1.0, 1.4],
            [1.4, 0.4, -1.0],
            [-0.3, 1.2, 0.8],
            [1.0, -0.5, 1.5],
            [0.7, -1.1, 0.9],
            [0.2, 0.6, 1.5],
            [-0.2, 2.0, 0.3],
            [1e-3, 1.0, 1e-3],
            [0.0, 1.3, 0.0],
            [-1.7, 0.0, 0.0],
            [0.0, 0.9, 0.0],
            [0.6, -0.8, 0.0],
            [0.0, 0.6, -0.8],
            [0.0, 0.0, 0.0],
        ]
    )
    return moments, _unit_quaternions(rng, len(moments)), w0


def test_mixed_batch_matches_dop853(rng):
    moments, q0, w0 = _mixed_batch(rng)
    q_ref, w_ref = _integrate(_diag(moments), q0, w0, T30)
    q, w = free_principal(moments, q0, w0, T30)
    assert _orientation_error(q, q_ref).max() < 1e-10
    np.testing.assert_allclose(w, w_ref, rtol=0, atol=1e-10)
    # Spheres and steady rotations: exactly q0 ⊗ exp(ω t/2) and constant ω.
    steady = [0, 1, 10, 11, 12, 13, 14, 15]
    expected = _qmul(
        q0[steady], np.asarray(quaternion.from_rotvec(T30[:, None, None] * w0[steady]))
    )
    assert _orientation_error(q[:, steady], expected).max() < 1e-14
    np.testing.assert_array_equal(w[:, steady], np.broadcast_to(w0[steady], (31, 8, 3)))


def test_flow_properties(rng):
    """Invariants (|q| = 1, |L|, energy, L^G), the group property φ_{s+t} = φ_t ∘ φ_s and time
    reversal, on the random and mixed batches (same shapes: no new compilation)."""
    moments, q0, w0 = _random_bodies(rng, N_BATCH)
    moments[8:], q0[8:], w0[8:] = (a[8:] for a in _mixed_batch(rng))
    q, w = (np.asarray(a) for a in free_principal(moments, q0, w0, T30))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)
    L = moments * w
    G = np.linalg.norm(L, axis=-1)
    np.testing.assert_allclose(G, np.broadcast_to(G[0], G.shape), rtol=1e-13)
    energy = np.sum(L * w, -1)
    np.testing.assert_allclose(energy, np.broadcast_to(energy[0], energy.shape), rtol=1e-13)
    L_global = np.asarray(quaternion.rotate(q, L))
    np.testing.assert_allclose(L_global, np.broadcast_to(L_global[0], L_global.shape), atol=1e-12)
    # From the state at t = 10, times T30 reach 10 + T30: the original at T30[10:] for 0..20.
    q_later, w_later = free_principal(moments, q[10], w[10], T30)
    assert _orientation_error(q_later[:21], q[10:]).max() < 1e-12
    np.testing.assert_allclose(w_later[:21], w[10:], atol=1e-12)
    q_back, w_back = free_principal(moments, q[30], w[30], -T30)
    assert _orientation_error(q_back, q[::-1]).max() < 1e-12
    np.testing.assert_allclose(w_back, w[::-1], atol=1e-12)


def test_one_bad_body_leaves_the_others_bitwise_unchanged(rng):
    moments, q0, w0 = _mixed_batch(rng)
    q, w = free_principal(moments, q0, w0, T30)
    w0[7] = np.nan
    q_bad, w_bad = free_principal(moments, q0, w0, T30)
    others = np.arange(len(w0)) != 7
    np.testing.assert_array_equal(q_bad[:, others], q[:, others])
    np.testing.assert_array_equal(w_bad[:, others], w[:, others])
    assert np.all(np.isnan(w_bad[:, 7]))


# --- known problems on one time grid (one compiled call) ---

T100 = np.linspace(0.0, 100.0, 401)
B5_SCALE = np.array([-np.sqrt(1 / (3 * 0.51)), np.sqrt(1 / (3 * 0.51)), 1.0])


def _known_problems():
    """Rows: GNI body, two symmetric tops, Dzhanibekov, DETEST B5 as a body, a separatrix, and a
    body whose frame is not principal. All as ``InertiaTensor``s, so ``free_motion`` goes through
    ``principal()`` (eigh: sorted moments, a permuted principal frame) even for diagonal ones.

    DETEST B5 (y' = (y2 y3, −y1 y3, −0.51 y1 y2), y(0) = (0, 1, 1)) is Euler's equation of
    I = (2, 1, 3) (axis 1 intermediate) for y = α ω with α = (−√(1/1.53), √(1/1.53), 1).
    The separatrix body I = (3, 4, 6), L = (1, 2, 1) has Δ2 = L3² I32/I3 − L1² I21/I1 = 0 exactly.
    """
    moments = np.array(
        [
            [2.0, 1.0, 2 / 3],
            [3.0, 3.0, 5.0],
            [3.0, 9.0, 9.0],
            [1.0, 2.0, 3.0],
            [2.0, 1.0, 3.0],
            [3.0, 4.0, 6.0],
            [1.3, 0.7, 2.1],
        ]
    )
    L0 = np.array(
        [
            [np.cos(1.1), 0.0, np.sin(1.1)],
            [0.0, 5.0, 7.0],
            [7.0, 0.0, 5.0],
            [0.0, 2.0, 0.01],
            [0.0, 1.0, 1.0] / B5_SCALE * [2.0, 1.0, 3.0],
            [1.0, 2.0, 1.0],
            [0.5, -0.8, 1.6],
        ]
    )
    tensors = _diag(moments)
    V = Rotation.from_rotvec([0.4, -1.3, 0.9]).as_matrix()
    tensors[6] = V @ tensors[6] @ V.T
    return moments, tensors, L0 / moments


@pytest.fixture(scope="module")
def known():
    moments, tensors, w0 = _known_problems()
    q0 = np.asarray(Rotation.from_rotvec([[0.3, -0.2, 0.5]] * len(w0)).as_quat(scalar_first=True))
    inertia = spinax.InertiaTensor(tensors, physical=False)
    state = free(inertia, spinax.State(q0, w0), T100)
    return inertia, tensors, moments, q0, w0, np.asarray(state.q), np.asarray(state.omega)


def test_symmetric_top_closed_forms(known):
    """I = (3,3,5), L^B(0) = (0,5,7): L^B(t) = (5 sin Ωt, 5 cos Ωt, 7), Ω = −14/15;
    I = (3,9,9), L^B(0) = (7,0,5): L^B(t) = (7, 5 sin Ωt, 5 cos Ωt), Ω = 14/9; L^G constant."""
    _, _, moments, _, _, q, w = known
    moments, q, w = moments[:6], q[:, :6], w[:, :6]
    L = moments * w
    t = T100
    oblate = np.stack([5 * np.sin(-14 / 15 * t), 5 * np.cos(-14 / 15 * t), 7 + 0 * t], -1)
    prolate = np.stack([7 + 0 * t, 5 * np.sin(14 / 9 * t), 5 * np.cos(14 / 9 * t)], -1)
    np.testing.assert_allclose(L[:, 1], oblate, rtol=0, atol=1e-12)
    np.testing.assert_allclose(L[:, 2], prolate, rtol=0, atol=1e-12)
    L_global = np.asarray(quaternion.rotate(q, L))
    np.testing.assert_allclose(L_global, np.broadcast_to(L_global[0], L_global.shape), atol=1e-12)


def test_gni_free_rigid_body(known):
    """Hairer, Lubich & Wanner, GNI §IV.1: I = (2, 1, 2/3), m(0) = (cos 1.1, 0, sin 1.1)."""
    _, _, moments, q0, w0, q, w = known
    q_ref, w_ref = _integrate(_diag(moments[:1]), q0[:1], w0[:1], T100)
    assert _orientation_error(q[:, :1], q_ref).max() < 1e-10
    np.testing.assert_allclose(w[:, :1], w_ref, rtol=0, atol=1e-10)
    m = moments[0] * w[:, 0]
    np.testing.assert_allclose(np.linalg.norm(m, axis=-1), 1.0, rtol=1e-14)
    energy = np.sum(m * w[:, 0], -1)
    np.testing.assert_allclose(energy, energy[0], rtol=1e-14)


def test_detest_b5_through_the_free_body(known):
    w = known[-1]
    sn, cn, dn, _ = sp.ellipj(T100, 0.51)
    np.testing.assert_allclose(B5_SCALE * w[:, 4], np.stack([sn, cn, dn], -1), rtol=0, atol=1e-12)


def test_separatrix_matches_dop853(known):
    _, _, moments, q0, w0, q, w = known
    L0 = moments[5] * w0[5]
    assert L0[2] ** 2 * (6 - 4) / 6 - L0[0] ** 2 * (4 - 3) / 3 == 0
    # On the separatrix m(t) tends to the unstable axis; DOP853's error grows there, so 0..20.
    t = T100[:81]
    q_ref, w_ref = _integrate(_diag(moments[5:6]), q0[5:6], w0[5:6], t)
    assert _orientation_error(q[:81, 5:6], q_ref).max() < 1e-10
    np.testing.assert_allclose(w[:81, 5:6], w_ref, rtol=0, atol=1e-10)
    L = moments[5] * w[:, 5]
    # m1 and m3 are both ∝ sech u: their ratio stays 1 while they decay; m2 → ±G.
    np.testing.assert_allclose(L[:, 0] / L[:, 2], 1.0, rtol=1e-12)
    assert abs(L[-1, 0]) < 1e-8 and abs(abs(L[-1, 1]) - np.sqrt(6.0)) < 1e-12


def _sign_changes(t, values, f):
    """Zeros of a sampled function, refined by bisection on the exact solution f."""
    brackets = np.nonzero(np.diff(np.sign(values)))[0]
    lo, hi = t[brackets], t[brackets + 1]
    for _ in range(60):
        mid = (lo + hi) / 2
        f_mid = f(mid)
        left = np.sign(f_mid) == np.sign(f(lo))
        lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
    return (lo + hi) / 2


def test_dzhanibekov_flips(known):
    """I = (1, 2, 3), L^B(0) = (0, 2, 0.01), t in [0, 100]: L_y flips between ±2 four times,
    at the times DOP853's event detection finds."""
    inertia, _, moments, q0, w0, _, w = known
    L_y = moments[3, 1] * w[:, 3, 1]

    def L_y_at(times):  # the same compiled call: pad the times to the grid's shape
        padded = np.zeros_like(T100)
        padded[: len(times)] = times
        state = free(inertia, spinax.State(q0, w0), padded)
        return moments[3, 1] * np.asarray(state.omega[: len(times), 3, 1])

    flips = _sign_changes(T100, L_y, L_y_at)
    assert len(flips) == 4
    # Between flips L_y dwells near ±2 with alternating signs, starting from +2.
    middles = L_y_at((flips[:-1] + flips[1:]) / 2)
    np.testing.assert_allclose(np.abs(middles), 2.0, atol=1e-4)
    np.testing.assert_array_equal(np.sign(middles), [-1, 1, -1])

    def rhs(_, m):
        return np.cross(m, m / moments[3])

    event = lambda _, m: m[1]
    sol = scipy.integrate.solve_ivp(
        rhs, (0, 100), [0, 2, 0.01], "DOP853", events=event, rtol=1e-13, atol=1e-13
    )
    np.testing.assert_allclose(flips, sol.t_events[0], rtol=1e-11)


# --- the inertia models' frames ---


def test_full_inertia_tensor_matches_dop853(known):
    _, tensors, _, q0, w0, q, w = known
    t = T100[:121]
    q_ref, w_ref = _integrate(tensors[6:], q0[6:], w0[6:], t)
    assert _orientation_error(q[:121, 6:], q_ref).max() < 1e-10
    np.testing.assert_allclose(w[:121, 6:], w_ref, rtol=0, atol=1e-10)


def test_time_and_batch_shapes_and_errors():
    inertia = spinax.SymmetricTop(2.0, 3.0)
    state = spinax.State(jnp.zeros((2, 3, 4)).at[..., 0].set(1), jnp.ones((2, 3, 3)))
    out = jax.eval_shape(damped_motion, inertia, jnp.ones((2, 3)), state, jnp.zeros(5))
    assert out.q.shape == (5, 2, 3, 4) and out.omega.shape == (5, 2, 3, 3)
    with pytest.raises(ValueError, match="t must be a scalar"):
        free_motion(inertia, state, jnp.zeros((2, 2)))
    with pytest.raises(ValueError, match="moments"):
        free_motion_principal(jnp.ones(2), jnp.ones(4), jnp.ones(3), 0.0)


# --- gradients ---


def _loss(moments, w0, t, q0, weights):
    q, w = free_motion_principal(moments, q0, w0, t)
    return jnp.sum(weights[..., :4] * q) + jnp.sum(weights[..., 4:] * w)


loss_and_grad = jax.jit(jax.value_and_grad(_loss, argnums=(0, 1, 2)))


def loss(*args):  # the value from the same compiled function: one compilation, not two
    return loss_and_grad(*args)[0]


# ~40 s of compilation; the gradient battery checks integrate's exact path at the same special
# motions in the default tier (tests/test_gradients.py).
@pytest.mark.slow
def test_gradients_match_central_differences(rng):
    """Asymmetric bodies away from the separatrix, a sphere, tops (equal moments) and steady
    spins from q0 = identity and a 180° turn: jax.grad of a loss on q(t), ω(t) with respect to
    the moments, ω0 and t, against central differences (the last body, a steady spin about the
    unstable intermediate axis, only finite: differences of its exponential growth e^{λt} ≈ 150
    are not accurate to 1e-6)."""
    moments = np.array(
        [[1.0, 2.0, 3.0], [2.5, 0.8, 1.7], [2.0, 2.0, 2.0], [3.0, 3.0, 5.0], [3.0, 9.0, 9.0]]
        + [[1.0, 2.0, 3.0]] * 3
    )
    generic = [[0.3, 0.5, 1.2], [1.1, -0.4, 0.6], [0.3, -0.6, 0.8], [0.4, 1.0, 1.4]]
    w0 = np.array([*generic, [0.8, 0.5, -0.7], [0.0, 0.0, 2.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    half_turn = np.array([0.0, 1.0, 0.0, 0.0])
    q0 = np.concatenate([_unit_quaternions(rng, 5), [[1.0, 0, 0, 0], half_turn, half_turn]])
    weights = rng.normal(size=(8, 7))
    t = 2.5
    g_moments, g_w0, g_t = (np.asarray(g) for g in loss_and_grad(moments, w0, t, q0, weights)[1])
    assert all(np.all(np.isfinite(g)) for g in (g_moments, g_w0, g_t))

    def central(x, index, h):
        plus, minus = x.copy(), x.copy()
        plus[index] += h
        minus[index] -= h
        return plus, minus

    h = 1e-5
    for body in range(7):
        for axis in range(3):
            plus, minus = central(moments, (body, axis), h)
            fd = (loss(plus, w0, t, q0, weights) - loss(minus, w0, t, q0, weights)) / (2 * h)
            np.testing.assert_allclose(g_moments[body, axis], fd, rtol=1e-6, atol=1e-8)
            plus, minus = central(w0, (body, axis), h)
            fd = (loss(moments, plus, t, q0, weights) - loss(moments, minus, t, q0, weights)) / (
                2 * h
            )
            np.testing.assert_allclose(g_w0[body, axis], fd, rtol=1e-6, atol=1e-8)
    fd = (loss(moments, w0, t + h, q0, weights) - loss(moments, w0, t - h, q0, weights)) / (2 * h)
    np.testing.assert_allclose(g_t, fd, rtol=1e-6)


# --- damping proportional to I ω ---


@pytest.mark.parametrize(
    "gamma, method",
    [
        # ~16 s of compilation on 2 cores: with -m slow. The damped motion is the free motion at
        # the time s(γ, t), checked at γ = 50 by test_damping_time_map_near_zero
        pytest.param(50.0, "Radau", marks=pytest.mark.slow),
        (0.7, "DOP853"),
    ],
)
def test_damped_motion_matches_scipy(known, gamma, method):
    """Damping torque −γ I ω: DOP853, and Radau for the stiff γ = 50 (bodies of `known`)."""
    inertia, tensors, _, q0, w0, _, _ = known
    state = damped(inertia, np.full(len(w0), gamma), spinax.State(q0, w0), T100)
    t = T100[:41]  # 0..10: e^{-γt} has decayed to 1e-3 even for γ = 0.7
    bodies = [0, 3, 6]  # GNI, Dzhanibekov, the full tensor: Radau's cost grows with the size
    q_ref, w_ref = _integrate(
        tensors[bodies], q0[bodies], w0[bodies], t, gamma=gamma, method=method, tol=1e-12
    )
    assert _orientation_error(state.q[:41, bodies], q_ref).max() < 1e-9
    np.testing.assert_allclose(state.omega[:41, bodies], w_ref, rtol=0, atol=1e-9)


def test_damped_motion_at_zero_damping_is_the_free_motion(known):
    """At γ = 0, s(t) = t and e^{−γt} = 1 exactly, so the damped program computes the free
    motion's numbers: bit for bit with XLA's default emitters (CI's SPINAX_TEST_XLA_DEFAULTS
    step runs this test so); the elemental emitters that the suite compiles with
    (conftest.py) fuse the two programs differently, within a few ulp of each vector's size."""
    inertia, _, _, q0, w0, q, w = known
    state = damped(inertia, np.zeros(len(w0)), spinax.State(q0, w0), T100)
    for got, want in ((state.q, q), (state.omega, w)):
        if os.environ.get("SPINAX_TEST_XLA_DEFAULTS"):
            np.testing.assert_array_equal(got, want)
        else:
            size = np.max(np.abs(np.asarray(want)), axis=-1, keepdims=True)
            ulp = np.finfo(np.float64).eps * size
            assert np.all(np.abs(np.asarray(got) - np.asarray(want)) <= 4 * ulp)


def test_damping_time_map_near_zero():
    """s(γ, t) = (1 − e^{−γt})/γ through expm1 and its series: value and ∂s/∂γ = −t²/2 at 0."""
    from spinax._math import one_minus_exp_ratio

    s = jax.jit(jax.vmap(lambda g, t: t * one_minus_exp_ratio(g * t)))
    ds = jax.jit(jax.vmap(jax.grad(lambda g, t: t * one_minus_exp_ratio(g * t))))
    gamma = np.array([0.0, 1e-12, 1e-6, 2e-5, 1e-3, 0.5, 50.0, -0.3])
    t = np.full_like(gamma, 2.0)
    np.testing.assert_allclose(
        s(gamma, t),
        np.where(gamma == 0, t, -np.expm1(-gamma * t) / np.where(gamma == 0, 1, gamma)),
        rtol=1e-15,
    )
    exact = np.where(
        np.abs(gamma) < 1e-3,
        -(t**2) / 2 + gamma * t**3 / 3,
        (t * np.exp(-gamma * t) * gamma + np.expm1(-gamma * t))
        / np.where(gamma == 0, 1, gamma) ** 2,
    )
    np.testing.assert_allclose(ds(gamma, t), exact, rtol=1e-6)


@pytest.mark.slow
def test_damped_motion_gradient_in_gamma(known):
    inertia, _, _, q0, w0, _, _ = known

    def loss_at(gamma):
        s = damped_motion(inertia, gamma, spinax.State(q0, w0), 1.5)
        return jnp.sum(s.omega * inertia.apply(s.omega)) + jnp.sum(s.q[..., 1])

    grad = jax.jit(jax.grad(loss_at))
    for gamma in (0.0, 0.3):
        h = 1e-5
        fd = (loss_at(gamma + h) - loss_at(gamma - h)) / (2 * h)
        np.testing.assert_allclose(grad(gamma), fd, rtol=1e-6)


# --- float32 ---


@pytest.mark.slow  # ~20 s; tests/test_float32.py checks the closed form's float32 floor by default
def test_float32_runs_and_is_accurate(rng):
    moments, q0, w0 = _mixed_batch(rng)
    t = np.linspace(0.0, 10.0, 11)
    q32, w32 = free_principal(
        moments.astype(np.float32),
        q0.astype(np.float32),
        w0.astype(np.float32),
        t.astype(np.float32),
    )
    assert q32.dtype == jnp.float32 and w32.dtype == jnp.float32
    q64, w64 = free_principal(moments, q0, w0, t)
    assert _orientation_error(q32, q64).max() < 1e-4
    np.testing.assert_allclose(w32, w64, rtol=0, atol=1e-4)

"""spinax.exact at special motions (issue 12): next to and exactly on steady spins about each
principal axis, on both sides of and on the separatrix, symmetric tops in their plane of equal
moments, full tensors, long times. Values against DOP853 at rtol = atol = 1e-13 (and an
elementary closed form in 40-digit mpmath for tops at long times); jax.grad, jax.jvp and
jax.jacfwd against central differences of DOP853."""

import jax
import jax.numpy as jnp
import mpmath
import numpy as np
import pytest
import scipy.special
from scipy.spatial.transform import Rotation
from test_exact import _diag, _integrate, _orientation_error
from test_solver_battery import run

import spinax
from spinax import solvers
from spinax.exact import _free, free_motion, free_motion_principal

free_principal = jax.jit(free_motion_principal)

Q0 = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_quat(scalar_first=True)


def _special_motions():
    """(moments, ω0) rows: ε = 1e-16 … 1e-6 off (and exactly on) each principal axis of
    I = (1, 2, 3) and of (2.5, 0.8, 1.7), the issue's separatrix body on it and 1e-9 to either
    side, symmetric tops in their plane of equal moments and along and next to their axis,
    and the slow motions next to equal moments and spheres."""
    rows = []
    for moments, spin in [((1.0, 2.0, 3.0), 2.0), ((2.5, 0.8, 1.7), -1.3)]:
        for axis in range(3):
            for eps in (0.0, 1e-16, 1e-14, 1e-12, 1e-9, 1e-6):
                w = np.array([eps, -0.7 * eps, 0.4 * eps])
                w[axis] = spin
                rows.append((moments, w))
    for offset in (0.0, 1e-9, -1e-9):  # Δ2 = 0 at (1, 0.3, 1): m3² I32/I3 = m1² I21/I1
        rows.append(((1.0, 2.5, 3.0), np.array([1.0 + offset, 0.3, 1.0])))
    rows += [
        ((1.0, 1.0, 2.0), np.array([0.3, -1.0, 0.0])),
        ((3.0, 9.0, 9.0), np.array([0.0, 0.6, -0.8])),
        ((3.0, 9.0, 9.0), np.array([1.2, 0.0, 0.0])),
        ((3.0, 9.0, 9.0), np.array([1.2, 1e-12, 0.0])),
    ]
    # Slow body-frame motion (λ → 0): tops 1e-12 … 1e-6 off their plane of equal moments,
    # nearly equal moments (an oblate and a prolate pair, in and next to their plane) and
    # bodies 1e-12 … 1e-6 from a sphere; at t = 2 some are past the short arc.
    for eps in (1e-12, 1e-9, 1e-6):
        rows += [
            ((1.0, 1.0, 2.0), np.array([0.3, -1.0, eps])),
            ((3.0, 9.0, 9.0), np.array([eps, 0.6, -0.8])),
            ((1.0, 1.0 + eps, 2.0), np.array([0.3, -1.0, eps])),
            ((1.0, 1.0 + eps, 2.0), np.array([0.3, -1.0, 0.0])),
            ((3.0, 9.0, 9.0 + eps), np.array([eps, 0.6, -0.8])),
            ((2.0, 2.0, 2.0 + eps), np.array([0.3, -1.0, 0.7])),
            ((2.0, 2.0 + eps, 2.0 + 2 * eps), np.array([0.3, -1.0, 0.7])),
            ((2.0, 2.0 + eps, 2.0 - eps), np.array([-1.1, 0.2, 0.5])),
        ]
    moments, w0 = (np.array(c) for c in zip(*rows, strict=True))
    return moments, np.broadcast_to(Q0, (len(w0), 4)).copy(), w0


T_VALUES = np.array([0.0, 1.0, 2.0])


@pytest.fixture(scope="module")
def special():
    moments, q0, w0 = _special_motions()
    q_ref, w_ref = _integrate(_diag(moments), q0, w0, T_VALUES)
    return moments, q0, w0, q_ref, w_ref


def test_values_at_special_motions(special):
    """Angle error at most 1e-12 at t = 1 and 2 (the issue: 1.2e-4 rad at ε = 1e-12 and 1.33 rad
    at ε = 1e-16 off the intermediate axis). At these times a one-ulp change of ω0 moves the
    reference by about e^{λt} ε_mach |ω| t < 1e-13, so 1e-12 is the binding bound (by t = 5 the
    growth e^{λt} ≈ 320 next to the intermediate axis makes the floor, and DOP853's own error,
    comparable to it)."""
    moments, q0, w0, q_ref, w_ref = special
    q, w = free_principal(moments, q0, w0, T_VALUES)
    angle = 2 * _orientation_error(q, q_ref)
    assert angle.max() < 1e-12, np.unravel_index(angle.argmax(), angle.shape)
    np.testing.assert_allclose(w, w_ref, rtol=0, atol=1e-12)


def test_full_tensor_along_its_float64_intermediate_eigenvector():
    """A full InertiaTensor with ω0 along its numerically computed intermediate eigenvector
    (the issue: 0.36 rad), and 1e-12 off it."""
    V = Rotation.from_rotvec([0.4, -1.3, 0.9]).as_matrix()
    tensor = V @ np.diag([1.3, 2.1, 0.7]) @ V.T
    axis = np.linalg.eigh(tensor)[1][:, 1]
    w0 = np.stack([2 * axis, 2 * axis + np.array([1e-12, -1e-12, 0.0])])
    q0 = np.broadcast_to(Q0, (2, 4))
    tensors = np.broadcast_to(tensor, (2, 3, 3))
    t = np.array([0.0, 2.0, 4.0])
    state = jax.jit(free_motion)(
        spinax.InertiaTensor(tensors, physical=False), spinax.State(q0, w0), t
    )
    q_ref, w_ref = _integrate(tensors, q0, w0, t)
    assert 2 * _orientation_error(state.q, q_ref).max() < 1e-12
    np.testing.assert_allclose(state.omega, w_ref, rtol=0, atol=1e-12)


def test_exact_free_splitting_next_to_the_intermediate_axis():
    """ExactFreeSplitting (dt = 0.01, torque-free) inherits the flow: the issue found 6e-3 rad
    at ε = 1e-12; 200 exact steps now stay within 200 roundings of the reference."""
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    w0 = np.array([1e-12, 2.0, 1e-12])
    state0 = spinax.State(jnp.asarray(Q0), jnp.asarray(w0))
    y = run(solvers.ExactFreeSplitting(), body, state0, jnp.asarray(0.01), jnp.asarray(200))
    q_ref, w_ref = _integrate(_diag([[1.0, 2.0, 3.0]]), Q0[None], w0[None], np.array([0.0, 2.0]))
    assert 2 * _orientation_error(y.q, q_ref[-1, 0]) < 1e-12
    np.testing.assert_allclose(y.omega, w_ref[-1, 0], rtol=0, atol=1e-12)


def test_maclaurin_series_of_sn_on_series_arcs():
    """``sn(λt | m)/λ`` from its series at the arc's end, |λt| = SERIES_ARC: scipy's sn to
    1e-15 relative for m from 0 to 1 (a wrong t⁹ coefficient would leave ~1e-14)."""
    lam = 2.0
    m = np.array([0.0, 0.3, 0.7, 0.99, 1.0])
    for t in (_free.SERIES_ARC / lam, -_free.SERIES_ARC / lam):
        series = _free.sn_over_lam(jnp.asarray(t), lam**2, m * lam**2)
        sn = scipy.special.ellipj(lam * t, m)[0]
        np.testing.assert_allclose(series, sn / lam, rtol=1e-15, atol=0)


@pytest.mark.slow  # three compilations of the flow; the splitting solvers' tests cover the branch
def test_one_splitting_step_at_the_special_motions(special, monkeypatch):
    """Over one step of a splitting solver (t = ±0.01) every special motion is on a close
    series arc, so the whole batch skips the long branch: with it replaced by NaN the values
    still match DOP853 (angle within 1e-13), and the normal program gives the same bodies,
    bit for bit, alongside a fast spinner that sends the batch down the long branch."""
    moments, q0, w0, _, _ = special
    fast = (np.array([[1.0, 2.0, 3.0]]), Q0[None], np.array([[300.0, 1.0, 2.0]]))
    mixed = [np.concatenate(pair) for pair in zip((moments, q0, w0), fast, strict=True)]
    times = (0.01, -0.01)
    for t in times:
        together = free_principal(*mixed, t)
        for a, b in zip(free_principal(moments, q0, w0, t), together, strict=True):
            np.testing.assert_array_equal(a, b[:-1])

    def nan(self, t, *flags):
        return (jnp.nan * t,) * 2 + (jnp.stack([t] * 3, axis=-1) * jnp.nan, jnp.nan * t)

    monkeypatch.setattr(_free._Elliptic, "_long_branch", nan)
    for t in times:
        q_ref, w_ref = _integrate(_diag(moments), q0, w0, np.array([0.0, t]))
        q, w = jax.jit(lambda *args: free_motion_principal(*args))(moments, q0, w0, t)
        assert 2 * _orientation_error(q, q_ref[-1]).max() < 1e-13
        np.testing.assert_allclose(w, w_ref[-1], rtol=0, atol=1e-13)


def test_short_arc_across_its_branch_cut_next_to_equal_moments(monkeypatch):
    """Moments 1e-6 and 1e-8 apart, ω almost along the intermediate of the nearly equal pair:
    the slow body-frame motion stays on a series arc for hundreds of seconds while the
    amplitude's arctangent crosses its branch cut (ψ then moves by π: ~2.8 rad off without
    the branch from Simpson's rule). Angle within 1e-12 of DOP853, and wrong without it."""
    moments = np.array([[1.0, 1.0 + 1e-6, 0.3], [1.0, 1.0 + 1e-8, 0.3], [2.0, 2.0 + 2e-6, 0.6]])
    w0 = np.array([[3e-7, 1e-2, -3e-7], [3e-8, 1e-2, -3e-8], [6e-7, 2e-2, -6e-7]])
    q0 = np.broadcast_to(Q0, (3, 4))
    q_ref, w_ref = _integrate(_diag(moments), q0, w0, np.array([0.0, 450.0]))
    q, w = free_principal(moments, q0, w0, 450.0)
    assert 2 * _orientation_error(q, q_ref[-1]).max() < 1e-12
    np.testing.assert_allclose(w, w_ref[-1], rtol=0, atol=1e-12)

    def principal_branch(self, t, pi, angles, m3_t, principal):
        return self.rate * t + self.G * self.euler[1] * (pi + angles)

    monkeypatch.setattr(_free._Elliptic, "_precession", principal_branch)
    q, _ = jax.jit(lambda *args: free_motion_principal(*args))(moments, q0, w0, 450.0)
    assert np.all(2 * _orientation_error(q, q_ref[-1]) > 1)


# --- derivatives of the true flow ---

GRADIENT_CASES = [  # (moments, ω0, t)
    ((1.0, 2.0, 3.0), (0.0, 0.0, 2.0), 10.0),  # issue 2: exactly about the major axis
    ((1.0, 1.0, 2.0), (0.3, -1.0, 0.0), 3.0),  # issue 2: in the plane of equal moments
    ((1.0, 2.5, 3.0), (1.0, 0.3, 1.0), 5.0),  # issue 3: exactly on the separatrix
    ((1.0, 2.5, 3.0), (1.0 + 1e-9, 0.3, 1.0), 5.0),  # just off it
    ((1.0, 2.0, 3.0), (0.0, 2.0, 0.0), 2.0),  # exactly about the intermediate axis
    ((1.0, 2.0, 3.0), (1e-12, 2.0, -1e-12), 2.0),  # next to it
    ((1.0, 2.0, 3.0), (2.0, 1e-9, 1e-9), 3.0),  # next to the minor axis
    ((2.5, 0.8, 1.7), (3e-8, -1.3, 3e-8), 3.0),  # next to an axis of another body
    ((2.5, 0.8, 1.7), (0.6, 1e-16, -0.9), 2.5),  # ω2 = 1e-16 (not steady)
    ((3.0, 9.0, 9.0), (1.2, 0.0, 0.0), 4.0),  # a prolate top about its axis
    ((2.0, 2.0, 2.0 + 1e-12), (0.3, -1.0, 0.7), 2.0),  # issue 4: 1e-12 from a sphere
    ((2.0, 2.0 + 1e-12, 2.0 + 2e-12), (0.3, -1.0, 0.7), 2.0),  # three moments 1e-12 apart
    ((1.0, 1.0, 2.0), (0.3, -1.0, 1e-12), 2.0),  # a top 1e-12 off its plane of equal moments
    ((1.0, 1.0 + 1e-12, 2.0), (0.3, -1.0, 1e-12), 1.0),  # nearly equal moments, short arc
    # Nearly equal moments past the principal bound (λt ≈ 2e-6, 9e-7; 2e-5 and 3e-5 off before
    # the series arcs took them), and one whose short-arc arctangent crosses its branch cut.
    ((1.0, 1.0 + 1e-12, 2.0), (0.3, -1.0, 1e-12), 3.0),
    ((3.0, 9.0, 9.0 + 1e-12), (2e-13, 0.6, -0.8), 2.0),
    ((1.0, 1.0 + 1e-9, 2.0), (0.3, -1.0, 1e-9), 3.0),
    ((1.0, 1.0 + 1e-6, 0.3), (3e-7, 0.1, -3e-7), 45.0),
    # One splitting step: close series arcs, without the long branch.
    ((1.0, 2.0, 3.0), (0.3, 0.5, 1.2), 0.01),
    ((1.0, 1.0 + 1e-12, 2.0), (0.3, -1.0, 1e-12), 0.01),
    ((1.0, 2.5, 3.0), (1.0, 0.3, 1.0), 0.01),
    ((1.0, 2.0, 3.0), (1e-12, 2.0, -1e-12), 0.01),
    ((2.0, 2.0, 2.0 + 1e-12), (0.3, -1.0, 0.7), 0.01),
    ((2.5, 0.8, 1.7), (0.6, 1e-16, -0.9), -0.01),
]


def _state(moments, w0, t):
    """(q, ω) at t as one vector of 7, for one body."""
    q, w = free_motion_principal(moments, jnp.asarray(Q0), w0, t)
    return jnp.concatenate([q, w])


_jacobian = jax.jit(jax.vmap(jax.jacfwd(_state, argnums=(0, 1))))
_weights = np.random.default_rng(12).normal(size=7)
_gradient = jax.jit(
    jax.vmap(jax.grad(lambda moments, w, t: _weights @ _state(moments, w, t), argnums=(0, 1)))
)
_directional = jax.jit(
    jax.vmap(
        lambda moments, w, t, dI, dw: jax.jvp(_state, (moments, w, t), (dI, dw, jnp.zeros_like(t)))
    )
)


def _reference_jacobian(cases):
    """∂(q, ω)/∂(I, ω0) of DOP853 by central differences (h = 1e-5): (N, 7, 6)."""
    moments, w0, t = (np.array(c, dtype=float) for c in zip(*cases, strict=True))
    h = 1e-5
    steps = np.concatenate([h * np.eye(6), -h * np.eye(6)])  # (12, 6): ±h along each input
    ends = np.zeros((len(t), 12, 7))
    for span in np.unique(t):  # one DOP853 run per final time, all cases and steps together
        cases = np.nonzero(t == span)[0]
        bodies = (moments[cases, None] + steps[:, :3]).reshape(-1, 3)
        w = (w0[cases, None] + steps[:, 3:]).reshape(-1, 3)
        q, omega = _integrate(
            _diag(bodies), np.broadcast_to(Q0, (len(w), 4)), w, np.array([0, span])
        )
        ends[cases] = np.concatenate([q[-1], omega[-1]], axis=-1).reshape(len(cases), 12, 7)
    columns = [(ends[:, k] - ends[:, k + 6]) / (2 * h) for k in range(6)]
    return moments, w0, t, np.stack(columns, axis=-1)


@pytest.fixture(scope="module")
def central_differences():
    return _reference_jacobian(GRADIENT_CASES)


@pytest.mark.slow  # ~50 s of compilation on 2 cores; steady spins by default: test_exact.py
def test_jacfwd_grad_and_jvp_match_central_differences_of_the_reference(central_differences):
    """The issue's cases (∂q1/∂ω0 = (−0.0453, 0.1398, 0) for (−0.1915, 0.1242, 0); ∂q1/∂I of
    the top (−0.899, 0.899, 0) for (2.239, −2.239, 0); the separatrix 8% off) and more: each
    Jacobian within 1e-6 of its largest entry, for forward, reverse and directional modes."""
    moments, w0, t, fd = central_differences
    dI, dw = _jacobian(moments, w0, t)
    jacobian = np.concatenate([np.asarray(dI), np.asarray(dw)], axis=-1)
    scale = np.abs(fd).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(jacobian - fd) <= 1e-6 * scale), np.abs(jacobian - fd).max(axis=(1, 2))
    g_moments, g_w0 = _gradient(moments, w0, t)
    expected = np.einsum("k,nkj->nj", _weights, fd)
    g = np.concatenate([np.asarray(g_moments), np.asarray(g_w0)], axis=-1)
    assert np.all(np.abs(g - expected) <= 1e-6 * scale[:, 0])
    direction = np.random.default_rng(3).normal(size=(len(t), 6))
    _, tangent = _directional(moments, w0, t, direction[:, :3], direction[:, 3:])
    assert np.all(np.abs(tangent - np.einsum("nkj,nj->nk", fd, direction)) <= 6e-6 * scale[:, 0])


# --- float32 ---


@pytest.mark.slow  # ~30 s of compilation; float32 of the closed form also in test_exact.py
def test_float32_at_the_special_motions(special):
    """float32: finite values within float32's floor of the float64 reference (ε32 |ω| t e^{λt}:
    ~1e-6 rad, ~1e-5 next to the intermediate axis at t = 2), finite gradients, no NaN."""
    moments, q0, w0, q_ref, _ = special
    f32 = (a.astype(np.float32) for a in (moments, q0, w0, T_VALUES))
    q, w = free_principal(*f32)
    assert q.dtype == jnp.float32
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(w))
    assert 2 * _orientation_error(q, q_ref).max() < 5e-5

    def loss(moments, w0):
        q, w = free_motion_principal(moments, q0.astype(np.float32), w0, np.float32(5.0))
        return jnp.sum(q[..., 1]) + jnp.sum(w)

    grads = jax.jit(jax.grad(loss, argnums=(0, 1)))(
        moments.astype(np.float32), w0.astype(np.float32)
    )
    assert all(g.dtype == jnp.float32 and np.all(np.isfinite(g)) for g in grads)


# --- long times ---


def _top_reference(I1, I3, w0, t, ulps=0):
    """The symmetric top I = (I1, I1, I3) in 40 digits: ``q(t) = exp(L^G t/(2 I1)) ⊗ q0 ⊗
    exp(e3 (1/I3 − 1/I1) L3 t/2)`` (ω = L/I1 + (1/I3 − 1/I1) L3 e3: two commuting constant
    rotations, one global, one in the body), with ω0 moved by ``ulps`` units in the last place."""
    mpmath.mp.dps = 40
    w0 = [mpmath.mpf(float(np.nextafter(x, np.inf) if ulps else x)) for x in w0]
    L = [I1 * w0[0], I1 * w0[1], I3 * w0[2]]
    q0 = [mpmath.mpf(float(x)) for x in Q0]

    def mul(a, b):
        return [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]

    def exp(v, s):
        n = mpmath.sqrt(sum(x * x for x in v))
        return [mpmath.cos(n * s / 2)] + [x / n * mpmath.sin(n * s / 2) for x in v]

    rotate = mul(mul(q0, [0, *L]), [q0[0], -q0[1], -q0[2], -q0[3]])[1:]
    body = exp([0, 0, (1 / mpmath.mpf(I3) - 1 / mpmath.mpf(I1)) * L[2]], mpmath.mpf(t))
    q = mul(mul(exp(rotate, mpmath.mpf(t) / I1), q0), body)
    return np.array([float(x) for x in q])


LONG_TIMES = (1e2, 1e4, 1e6)


def test_long_times_against_the_input_rounding_floor():
    """A top with |ω| ≈ 10 at t = 1e2, 1e4, 1e6: the angle error is at most 10× what a one-ulp
    change of ω0 moves the 40-digit reference (the floor grows like t·ε_mach·|ω|)."""
    I1, I3, w0 = 2.0, 3.0, np.array([6.0, -3.0, 7.0])
    q = np.asarray(
        free_principal(
            np.array([I1, I1, I3]), np.asarray(Q0), w0, np.array(LONG_TIMES, dtype=float)
        )[0]
    )
    for k, t in enumerate(LONG_TIMES):
        exact, moved = _top_reference(I1, I3, w0, t), _top_reference(I1, I3, w0, t, ulps=1)
        floor = 2 * _orientation_error(moved, exact)
        assert 2 * _orientation_error(q[k], exact) <= max(1e-12, 10 * floor), (t, floor)


# --- the separatrix through integrate's exact path ---

# The separatrix body (2E I2 = |L|²: I1 I21 ω1² = I3 I32 ω3²), on it as float64 rounds
# (1 − k² = 2.8e-16, not 0) and 1e-12 to either side in ω3.
SEPARATRIX_W0 = np.array([[1.2, 0.4, 1.2 / np.sqrt(3) + eps] for eps in (0.0, 1e-12, -1e-12)])
SEPARATRIX_WEIGHTS = np.random.default_rng(22).normal(size=7)


@jax.jit
def _separatrix_gradient(moments, w0):
    """∇ of weights · (q, ω)(3), summed over the bodies, by jax.grad through spinax.integrate
    with no solver (the closed form): per body, since the bodies are independent."""

    def loss(moments, w0):
        body = spinax.RigidBody(spinax.PrincipalMoments(moments, physical=False))
        state0 = spinax.State(jnp.broadcast_to(jnp.asarray(Q0), (len(w0), 4)), w0)
        ys = spinax.integrate(body, state0, 0.0, 3.0).ys
        return jnp.sum(jnp.concatenate([ys.q[-1], ys.omega[-1]], axis=-1) @ SEPARATRIX_WEIGHTS)

    return jax.grad(loss, argnums=(0, 1))(moments, w0)


@pytest.mark.slow  # 80-120 s of compilation; the gradient battery checks the same points by default
def test_gradient_on_and_next_to_the_separatrix_through_integrate():
    """The issue: ∂q1/∂I2 of the closed form was wrong on the separatrix (the Landen
    iteration's derivative in m loses ε/(1 − m) relative: all digits at 1 − m = 2.8e-16, 3e-5
    at 1e-12 off); now each gradient is within 1e-7 of DOP853's central differences."""
    moments = np.broadcast_to([1.0, 2.0, 3.0], (3, 3))
    fd = _reference_jacobian([(m, w, 3.0) for m, w in zip(moments, SEPARATRIX_W0, strict=True)])
    expected = np.einsum("k,nkj->nj", SEPARATRIX_WEIGHTS, fd[-1])
    g_moments, g_w0 = _separatrix_gradient(jnp.asarray(moments), jnp.asarray(SEPARATRIX_W0))
    got = np.concatenate([np.asarray(g_moments), np.asarray(g_w0)], axis=-1)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-7 * np.abs(expected).max())


def test_steady_derivatives_at_rest_whatever_the_batch():
    """At ω = 0 the variational flow is exactly ``I + A t`` (A² = 0): q(t) moves by
    ``q0 ⊗ (0, t δω/2)`` and ω(t) by δω. Each body's derivatives are the same bits alone and in
    a batch, at rest beside a body at rest or beside a steady spin (whose batch takes the
    scaling and squaring)."""
    rest = (np.array([1.0, 1.7, 2.4]), Q0, np.zeros(3), 2.5)
    spin = (np.array([1.0, 1.7, 2.4]), Q0, np.array([0.0, 1.3, 0.0]), 2.5)
    d_omega = np.array([0.3, -0.2, 0.5])
    tangents = (np.array([0.1, 0.2, -0.1]), np.zeros(4), d_omega, 0.0)

    def jvp(*bodies):
        primals = [jnp.asarray(np.stack(rows)) for rows in zip(*bodies, strict=True)]
        tangent = [jnp.asarray(np.stack([t] * len(bodies))) for t in tangents]
        _, (d_q, d_w) = jax.jvp(_free.steady_motion, primals, tangent)
        return np.asarray(d_q), np.asarray(d_w)

    d_q, d_w = jvp(rest)
    expected_q = spinax.quaternion.multiply(Q0, np.concatenate([[0.0], 2.5 * d_omega / 2]))
    np.testing.assert_allclose(d_q[0], expected_q, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(d_w[0], d_omega)
    alone = {"rest": (d_q[0], d_w[0]), "spin": tuple(d[0] for d in jvp(spin))}
    for names in (("rest", "rest"), ("rest", "spin"), ("spin", "rest")):
        batch = jvp(*({"rest": rest, "spin": spin}[n] for n in names))
        for i, name in enumerate(names):
            for got, want in zip((batch[0][i], batch[1][i]), alone[name], strict=True):
                np.testing.assert_array_equal(got, want)

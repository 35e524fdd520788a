"""The algebra behind ``spinax.Rotation``: quaternion mean, align_vectors, MRPs, Davenport angles.

Oracle: scipy's ``Rotation`` (live), on 1,000 seeded cases per function in one vectorised call,
to 1e-12 (relative, and absolute for entries near 0; every compared value is O(1)). Sets are
drawn well-posed (a unique mean, non-collinear vectors, no gimbal lock), where both codes are
accurate to round-off. Gradients: ``jacrev == jacfwd ==`` central differences at generic points,
at the identity and at 180°, on sign-invariant outputs (the rotation matrix) where the
quaternion's sign is a choice.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation as R

from spinax import euler as E
from spinax import quaternion as Q

N = 1000
TOL = dict(rtol=1e-12, atol=1e-12)
RNG = np.random.default_rng(1507)


def scipy_quat(r: R) -> np.ndarray:
    """scipy's quaternions, scalar first and canonical (w >= 0)."""
    return r.as_quat(canonical=True, scalar_first=True)


def check_gradient(f, x, h=1e-6, rtol=1e-6):
    """jacrev, jacfwd and central differences of ``f`` (flat → flat) agree at ``x``; all finite."""
    x = jnp.asarray(x, dtype=jnp.float64)
    reverse, forward = jax.jit(jax.jacrev(f))(x), jax.jit(jax.jacfwd(f))(x)
    assert np.all(np.isfinite(reverse)) and np.all(np.isfinite(forward))
    np.testing.assert_allclose(reverse, forward, rtol=1e-10, atol=1e-12)
    steps = h * jnp.eye(x.size)
    values = jax.jit(jax.vmap(f))(jnp.concatenate([x[None] + steps, x[None] - steps]))
    central = ((values[: x.size] - values[x.size :]) / (2 * h)).T
    scale = max(1.0, float(np.max(np.abs(central))))
    np.testing.assert_allclose(reverse, central, rtol=rtol, atol=rtol * scale)


# --- modified Rodrigues parameters --------------------------------------------------------------


def test_mrp_matches_scipy():
    r = R.random(N, rng=RNG)
    half_turns = R.from_rotvec(np.pi * R.random(4, rng=RNG).apply([1.0, 0, 0]))
    r = R.concatenate([r, half_turns, R.identity(1)])
    q = r.as_quat(scalar_first=True)
    np.testing.assert_allclose(Q.to_mrp(q), r.as_mrp(), **TOL)
    p = r.as_mrp() * RNG.uniform(0.1, 3.0, size=(len(r), 1))  # also |p| > 1 (shadow set)
    np.testing.assert_allclose(Q.from_mrp(p), R.from_mrp(p).as_quat(scalar_first=True), **TOL)


@pytest.mark.parametrize("p", [[0.0, 0, 0], [0.6, 0, 0.8], [0.2, -0.5, 0.3]])
def test_from_mrp_gradient(p):
    """Identity (p = 0), a half turn (|p| = 1) and a generic point."""
    check_gradient(Q.from_mrp, p)


@pytest.mark.parametrize(
    "q",
    [[1.0, 0, 0, 0], [0.3, -0.5, 0.7, 0.4], [-0.3, 0.5, 0.1, 0.2]],
    ids=["identity", "generic", "negative-w"],
)
def test_to_mrp_gradient(q):
    check_gradient(Q.to_mrp, q)


def test_to_mrp_gradient_at_half_turn():
    """At q0 = 0, p = vec(q) (|p| = 1); the sign choice makes it one-sided in q0, smooth along
    the vector part, and finite in every direction."""
    q = jnp.array([0.0, 0.48, -0.6, 0.64])
    check_gradient(lambda v: Q.to_mrp(jnp.concatenate([q[:1], v])), q[1:])
    assert np.all(np.isfinite(jax.jacrev(Q.to_mrp)(q)))


# --- Davenport angles ---------------------------------------------------------------------------

AXES = {
    "xyz": np.eye(3),
    "zxz": np.eye(3)[[2, 0, 2]],
    "skew": R.from_rotvec([0.3, -0.2, 0.5]).apply([[1.0, 0, 0], [0, 1, 0], [0.4, 0, 1.0]]),
    "obtuse": np.array([[1.0, 0, 0], [0, 0, 1], [-0.6, -0.8, 0]]),  # λ < 0: n2 flipped
}


@pytest.mark.parametrize("name", AXES)
@pytest.mark.parametrize("order", ["e", "i"])
def test_davenport_matches_scipy(name, order):
    axes = AXES[name]
    r = R.random(N, rng=RNG)
    angles = r.as_davenport(axes, order)
    np.testing.assert_allclose(
        E.to_davenport(r.as_quat(scalar_first=True), axes, order), angles, **TOL
    )
    got = E.from_davenport(axes, order, angles)
    np.testing.assert_allclose(
        got, R.from_davenport(axes, order, angles).as_quat(scalar_first=True), **TOL
    )


def test_davenport_one_and_two_axes_match_scipy():
    axes = AXES["skew"]
    for count in (1, 2):
        angles = RNG.uniform(-np.pi, np.pi, size=(N, count))
        for order in "ei":
            want = R.from_davenport(axes[:count], order, angles).as_quat(scalar_first=True)
            np.testing.assert_allclose(E.from_davenport(axes[:count], order, angles), want, **TOL)


@pytest.mark.parametrize("point", ["generic", "identity", "half-turn"])
def test_davenport_gradients(point):
    """The identity and a half turn are regular points for the skew axes (no lock, no wrap)."""
    axes = jnp.asarray(AXES["skew"])
    q = {
        "generic": Q.normalize(jnp.array([0.3, -0.5, 0.7, 0.4])),
        "identity": Q.identity(),
        "half-turn": jnp.array([0.0, 0.48, -0.6, 0.64]),
    }[point]
    check_gradient(lambda q: E.to_davenport(q, axes, "i"), q)
    angles = E.to_davenport(q, axes, "e")
    check_gradient(lambda t: E.from_davenport(axes, "e", t), angles)


def test_davenport_gradient_finite_at_gimbal_lock():
    q = R.from_davenport(AXES["zxz"], "e", [0.4, 0.0, 0.0]).as_quat(scalar_first=True)
    jac = jax.jacrev(lambda q: E.to_davenport(q, AXES["zxz"], "e"))(jnp.asarray(q))
    assert np.all(np.isfinite(jac))


def test_davenport_bad_input():
    with pytest.raises(ValueError, match="perpendicular"):
        E.from_davenport([[1.0, 0, 0], [1, 1, 0]], "e", [0.1, 0.2])
    with pytest.raises(ValueError, match="perpendicular"):
        E.to_davenport(Q.identity(), [[1.0, 0, 0], [1, 1, 0], [0, 0, 1]], "e")
    with pytest.raises(ValueError, match="order"):
        E.from_davenport(np.eye(3), "x", [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="angles"):
        E.from_davenport(np.eye(3), "e", [0.1, 0.2])
    bad = jax.jit(lambda axes: E.from_davenport(axes, "e", jnp.zeros(2)))(jnp.ones((2, 3)))
    assert np.all(np.isnan(bad))


# --- quaternion mean ----------------------------------------------------------------------------


def clusters(shape, spread=0.8):
    """Rotations scattered by up to ``spread`` rad about random centres: a unique mean."""
    centres = R.random(shape[0], rng=RNG)
    noise = R.from_rotvec(spread * RNG.uniform(-1, 1, size=(*shape, 3)) / np.sqrt(3))
    return R.from_quat(
        (R.from_quat(np.broadcast_to(centres.as_quat()[:, None], (*shape, 4))) * noise).as_quat()
    )


def test_mean_matches_scipy():
    r = clusters((N, 6))
    # Quaternion signs are arbitrary: the mean must not care.
    signs = RNG.choice([-1.0, 1.0], size=(N, 6, 1))
    q = signs * r.as_quat(scalar_first=True)
    weights = RNG.uniform(0.1, 2.0, size=(N, 6))
    np.testing.assert_allclose(
        Q.mean(q, weights, axis=1), scipy_quat(r.mean(weights, axis=1)), **TOL
    )
    np.testing.assert_allclose(Q.mean(q, axis=-1), scipy_quat(r.mean(axis=-1)), **TOL)
    few = r[:3]
    np.testing.assert_allclose(Q.mean(q[:3]), scipy_quat(few.mean()), **TOL)
    np.testing.assert_allclose(Q.mean(q[:, 0], axis=()), q[:, 0] * np.sign(q[:, 0, :1]), **TOL)


@pytest.mark.parametrize("centre", ["identity", "half-turn", "generic"])
def test_mean_gradient(centre):
    """Of the mean's matrix (sign-invariant), with respect to the quaternions and weights; at
    a set of identical rotations (three eigenvalues of M coincide) and clusters."""
    c = {
        "identity": [1.0, 0, 0, 0],
        "half-turn": [0.0, 0.6, 0, 0.8],
        "generic": [0.5, 0.5, 0.5, 0.5],
    }
    q0 = jnp.array(c[centre])
    for spread in (0.0, 0.3):
        q = Q.multiply(q0, Q.from_rotvec(spread * jnp.asarray(RNG.normal(size=(4, 3)))))
        w = jnp.asarray(RNG.uniform(0.5, 1.5, size=4))

        def f(x):
            return Q.to_matrix(Q.mean(x[:16].reshape(4, 4), x[16:])).ravel()

        check_gradient(f, jnp.concatenate([q.ravel(), w]))


def test_mean_bad_input():
    q = np.asarray(R.random(3, rng=RNG).as_quat(scalar_first=True))
    with pytest.raises(ValueError, match="negative"):
        Q.mean(q, [1.0, -1, 1])
    with pytest.raises(ValueError, match="broadcast"):
        Q.mean(q, [1.0, 1])
    with pytest.raises(ValueError, match="out of range"):
        Q.mean(q, axis=1)
    with pytest.raises(ValueError, match="at least one"):
        Q.mean(q[:0])
    assert np.all(np.isnan(jax.jit(Q.mean)(q, jnp.array([1.0, -1, 1]))))


# --- align_vectors ------------------------------------------------------------------------------


def wahba_cases(n_vectors):
    truth = R.random(N, rng=RNG)
    b = RNG.normal(size=(N, n_vectors, 3))
    a = (
        truth.apply(np.swapaxes(b, 0, 1)).swapaxes(0, 1)
        if False
        else np.stack([truth[i].apply(b[i]) for i in range(N)])
    )
    a = a + 0.1 * RNG.normal(size=a.shape)
    weights = RNG.uniform(0.2, 2.0, size=(N, n_vectors))
    return a, b, weights


def scipy_align(a, b, weights, sensitivity):
    out = [
        R.align_vectors(*args, return_sensitivity=sensitivity)
        for args in zip(a, b, weights, strict=True)
    ]
    return [
        np.stack([scipy_quat(o[0]) for o in out]),
        *(np.stack(x) for x in list(zip(*out, strict=True))[1:]),
    ]


align = jax.jit(jax.vmap(Q.align_vectors))


def test_align_vectors_matches_scipy():
    a, b, weights = wahba_cases(5)
    q, rssd, sensitivity = align(a, b, weights)
    want_q, want_rssd, want_sensitivity = scipy_align(a, b, weights, True)
    np.testing.assert_allclose(q, want_q, **TOL)
    np.testing.assert_allclose(rssd, want_rssd, **TOL)
    np.testing.assert_allclose(
        sensitivity, want_sensitivity, rtol=1e-12, atol=1e-12 * np.max(np.abs(want_sensitivity))
    )


def test_align_vectors_primary_matches_scipy():
    """One infinite weight (the primary pair is aligned exactly); also a single pair."""
    a, b, weights = wahba_cases(4)
    weights[np.arange(N), RNG.integers(4, size=N)] = np.inf
    q, rssd, sensitivity = align(a, b, weights)
    want_q, want_rssd = scipy_align(a, b, weights, False)
    np.testing.assert_allclose(q, want_q, **TOL)
    np.testing.assert_allclose(rssd, want_rssd, **TOL)
    assert np.all(np.isnan(sensitivity))
    ones = np.ones((N, 1))
    q, rssd, _ = align(a[:, :1], b[:, :1], ones)
    want_q, want_rssd = scipy_align(a[:, :1], b[:, :1], ones, False)
    np.testing.assert_allclose(q, want_q, **TOL)
    np.testing.assert_allclose(rssd, want_rssd, **TOL)


def test_align_vectors_antiparallel_primary():
    a = np.array([0.3, -1.2, 0.5])
    want = R.align_vectors(a, -a)[0]  # a half turn: q0 is round-off, its sign arbitrary
    np.testing.assert_allclose(Q.to_matrix(Q.align_vectors(a, -a)[0]), want.as_matrix(), **TOL)
    got = Q.rotate(Q.align_vectors(a, -2 * a)[0], -a)
    np.testing.assert_allclose(got, a, rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("turn", ["identity", "half-turn", "generic"])
def test_align_vectors_gradient(turn):
    """Of the rotation matrix with respect to a and b, at an exact fit R(q) = I, a half turn
    and a noisy generic case; and of rssd and the sensitivity in the noisy case."""
    b = jnp.asarray(RNG.normal(size=(3, 3)))
    rotation = {"identity": Q.identity(), "half-turn": jnp.array([0.0, 0.6, 0, 0.8])}
    q_true = rotation.get(turn, Q.normalize(jnp.array([0.3, -0.5, 0.7, 0.4])))
    a = Q.rotate(q_true, b)
    if turn == "generic":
        a = a + 0.1 * jnp.asarray(RNG.normal(size=(3, 3)))
    w = jnp.array([1.0, 2.0, 0.5])

    def f(x):
        q, rssd, sensitivity = Q.align_vectors(x[:9].reshape(3, 3), x[9:].reshape(3, 3), w)
        out = [Q.to_matrix(q).ravel()]
        return jnp.concatenate(
            out + ([rssd[None], sensitivity.ravel()] if turn == "generic" else [])
        )

    check_gradient(f, jnp.concatenate([a.ravel(), b.ravel()]))
    if turn != "generic":
        np.testing.assert_allclose(
            Q.to_matrix(Q.align_vectors(a, b, w)[0]), Q.to_matrix(q_true), atol=1e-14
        )


def test_align_vectors_gradient_with_primary():
    a, b = jnp.asarray(RNG.normal(size=(3, 3))), jnp.asarray(RNG.normal(size=(3, 3)))
    w = jnp.array([jnp.inf, 1.0, 2.0])

    def f(x):
        return Q.to_matrix(Q.align_vectors(x[:9].reshape(3, 3), x[9:].reshape(3, 3), w)[0]).ravel()

    check_gradient(f, jnp.concatenate([a.ravel(), b.ravel()]))


def test_align_vectors_bad_input():
    a = RNG.normal(size=(3, 3))
    with pytest.raises(ValueError, match="negative"):
        Q.align_vectors(a, a, [1.0, -1, 1])
    with pytest.raises(ValueError, match="infinite"):
        Q.align_vectors(a, a, [np.inf, np.inf, 1])
    with pytest.raises(ValueError, match="shape"):
        Q.align_vectors(a, a[:2])
    with pytest.raises(ValueError, match="shape"):
        Q.align_vectors(a, a, [1.0, 1])
    with pytest.raises(ValueError, match="nonzero"):
        Q.align_vectors(np.zeros(3), a[0])
    q, rssd, _ = align(a[None], a[None], jnp.array([[1.0, -1, 1]]))
    assert np.all(np.isnan(q)) and np.isnan(rssd).all()

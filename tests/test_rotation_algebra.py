"""The algebra behind ``spinax.Rotation``: quaternion mean, align_vectors, MRPs, Davenport angles.

Oracle: scipy's ``Rotation`` (live), on 1,000 seeded cases per function in one vectorised call,
to 1e-12 (relative, and absolute for entries near 0; every compared value is O(1)). Sets are
drawn well-posed (a unique mean, non-collinear vectors, no gimbal lock), where both codes are
accurate to round-off. Gradients: ``jacrev`` finite and equal to central differences at generic
points, at the identity and at 180°, on sign-invariant outputs (the rotation matrix) where the
quaternion's sign is a choice; each check compiles once for all its points.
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


def gradients(f, points, *constants, h=1e-6):
    """``jacrev`` and central differences of ``f(x, *constants)`` (flat → flat) at each point.

    One compilation for all points (the points and constants are batched arguments).
    """

    def one(x, *c):
        steps = h * jnp.eye(x.size)
        values = jax.vmap(lambda y: f(y, *c))(jnp.concatenate([x[None] + steps, x[None] - steps]))
        return jax.jacrev(f)(x, *c), ((values[: x.size] - values[x.size :]) / (2 * h)).T

    points = jnp.asarray(np.asarray(points, dtype=np.float64))
    return jax.jit(jax.vmap(one))(points, *(jnp.asarray(c) for c in constants))


def assert_gradients(reverse, central, rtol=1e-6):
    """Finite, and equal to central differences (truncation ~h², round-off ~ε/h: far below)."""
    assert np.all(np.isfinite(reverse))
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


def test_mrp_gradients():
    """from_mrp at the identity (p = 0), a half turn (|p| = 1) and a generic p; to_mrp at the
    identity, generic points with q0 of either sign, and a half turn (q0 = 0: the sign choice
    makes it one-sided in q0, so there along the vector part; finite in every direction)."""
    assert_gradients(
        *gradients(lambda p: Q.from_mrp(p), [[0.0, 0, 0], [0.6, 0, 0.8], [0.2, -0.5, 0.3]])
    )
    points = [[1.0, 0, 0, 0], [0.3, -0.5, 0.7, 0.4], [-0.3, 0.5, 0.1, 0.2]]
    assert_gradients(*gradients(lambda q: Q.to_mrp(q), points))
    half_turn = jnp.array([0.0, 0.48, -0.6, 0.64])
    assert_gradients(
        *gradients(lambda v: Q.to_mrp(jnp.concatenate([half_turn[:1], v])), [half_turn[1:]])
    )
    assert np.all(np.isfinite(jax.jacrev(Q.to_mrp)(half_turn)))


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
    for count, order in ((1, "e"), (2, "i")):
        angles = RNG.uniform(-np.pi, np.pi, size=(N, count))
        want = R.from_davenport(axes[:count], order, angles).as_quat(scalar_first=True)
        np.testing.assert_allclose(E.from_davenport(axes[:count], order, angles), want, **TOL)


def test_davenport_gradients():
    """At a generic rotation, the identity and a half turn (regular points for the skew axes: no
    lock, no wrap), to_davenport and from_davenport; finite at gimbal lock."""
    axes = jnp.asarray(AXES["skew"])
    points = [Q.normalize(jnp.array([0.3, -0.5, 0.7, 0.4])), Q.identity(), [0.0, 0.48, -0.6, 0.64]]
    lock = R.from_davenport(axes, "i", [0.4, -np.pi / 2, 0.0]).as_quat(scalar_first=True)
    reverse, central = gradients(lambda q: E.to_davenport(q, axes, "i"), [*points, lock])
    assert_gradients(reverse[:3], central[:3])
    assert np.all(np.isfinite(reverse[3]))
    angles = E.to_davenport(jnp.asarray(np.array(points)), axes, "e")
    assert_gradients(*gradients(lambda t: E.from_davenport(axes, "e", t), angles))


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


# --- the dominant eigenvector behind mean and align_vectors ---------------------------------------


def test_dominant_eigenvector_gradient_with_repeated_lower_eigenvalues():
    """``eigh``'s own reverse derivative is NaN when the three lower eigenvalues coincide exactly
    (here ``M = 4 e0 e0ᵀ``: four identity quaternions); the custom rule is finite and equals
    central differences (on ``v vᵀ``, which does not depend on the sign)."""
    from spinax._eigen import dominant_eigenvector

    v = np.array([1.0, 0, 0, 0])
    spread = RNG.normal(size=(4, 4))
    points = [4 * np.outer(v, v).ravel(), (4 * np.outer(v, v) + 0.1 * (spread + spread.T)).ravel()]

    def f(x):
        u = dominant_eigenvector(x.reshape(4, 4))
        return jnp.outer(u, u).ravel()

    naive = jax.jacrev(
        lambda x: jnp.outer(*[jnp.linalg.eigh(x.reshape(4, 4))[1][:, -1]] * 2).ravel()
    )
    assert not np.all(np.isfinite(naive(jnp.asarray(points[0]))))
    assert_gradients(*gradients(f, points))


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


def test_mean_gradients():
    """Of the mean's matrix (sign-invariant) with respect to the quaternions and the weights: at
    sets of identical rotations (identity, half turn, generic: three eigenvalues of M coincide)
    and at clusters about them."""
    centres = jnp.array([[1.0, 0, 0, 0], [0.0, 0.6, 0, 0.8], [0.5, 0.5, 0.5, 0.5]])
    points = []
    for centre in centres:
        for spread in (0.0, 0.3):
            q = Q.multiply(centre, Q.from_rotvec(spread * jnp.asarray(RNG.normal(size=(4, 3)))))
            points.append(jnp.concatenate([q.ravel(), jnp.asarray(RNG.uniform(0.5, 1.5, size=4))]))

    def f(x):
        return Q.to_matrix(Q.mean(x[:16].reshape(4, 4), x[16:])).ravel()

    assert_gradients(*gradients(f, points))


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
    a, b, weights = wahba_cases(4)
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
    want_q, want_rssd = scipy_align(a, b, weights, False)
    weights[0, 1:] = [-1.0, 1.0, 1.0]  # under jit, a bad case is NaN and leaves the others alone
    q, rssd, sensitivity = align(a, b, weights)
    assert np.all(np.isnan(q[0])) and np.isnan(rssd[0])
    np.testing.assert_allclose(q[1:], want_q[1:], **TOL)
    np.testing.assert_allclose(rssd[1:], want_rssd[1:], **TOL)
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


def test_align_vectors_weights_ten_decades_apart_as_an_infinite_one():
    """Weights (1e10, 1) near a half turn: the q-method's K holds the weak pair only to
    eps × 1e10 (the eigenvector alone was 8e-6 off); the turn about the primary recovers it,
    as close to the (inf, 1) solution as scipy's own test asks (1e-12)."""
    small = R.from_rotvec(R.random(20, rng=0).as_rotvec() * 1e-4)
    a = np.stack([np.stack([turn.apply([1.0, 0, 0]), [0.0, 1, 0]]) for turn in small])
    b = np.broadcast_to([[-1.0, 0, 0], [0, 1, 0]], a.shape)
    infinite = align(a, b, np.broadcast_to([np.inf, 1.0], (20, 2)))[0]
    decades = align(a, b, np.broadcast_to([1e10, 1.0], (20, 2)))[0]
    np.testing.assert_allclose(Q.to_matrix(decades), Q.to_matrix(infinite), rtol=0, atol=1e-12)


@pytest.mark.slow  # ~17 s of CPU compiling the Jacobian; the fast check: the eigenvector rule
def test_align_vectors_gradients():
    """With respect to a and b, of the rotation matrix, the sensitivity and (for a noisy fit)
    rssd: at exact fits R = I and a half turn, a noisy generic fit, and with a primary vector.
    (rssd is a cone at an exact fit, like |x|: 0 there.)"""
    b = jnp.asarray(RNG.normal(size=(3, 3)))
    turns = [
        Q.identity(),
        jnp.array([0.0, 0.6, 0, 0.8]),
        Q.normalize(jnp.array([0.3, -0.5, 0.7, 0.4])),
    ]
    a = [Q.rotate(q, b) for q in turns]
    a[2] = a[2] + 0.1 * jnp.asarray(RNG.normal(size=(3, 3)))
    a.append(jnp.asarray(RNG.normal(size=(3, 3))))
    points = [jnp.concatenate([x.ravel(), b.ravel()]) for x in a]
    weights = np.array([[1.0, 2.0, 0.5]] * 3 + [[np.inf, 1.0, 2.0]])

    def f(x, w):
        q, rssd, sensitivity = Q.align_vectors(x[:9].reshape(3, 3), x[9:].reshape(3, 3), w)
        sensitivity = jnp.where(jnp.isinf(w[0]), 0, sensitivity)  # NaN (undefined) with a primary
        return jnp.concatenate([Q.to_matrix(q).ravel(), sensitivity.ravel(), rssd[None]])

    reverse, central = gradients(f, points, weights)
    assert_gradients(reverse[:2, :-1], central[:2, :-1])
    assert_gradients(reverse[2:], central[2:])
    for q, x in zip(turns[:2], a[:2], strict=True):
        np.testing.assert_allclose(
            Q.to_matrix(Q.align_vectors(x, b, weights[0])[0]), Q.to_matrix(q), atol=1e-14
        )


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


def test_vectorised_atan2_within_two_ulp_of_numpy():
    """``_components.atan2`` (behind the Euler and Davenport angles): within 2 ulp of numpy's
    ``arctan2`` over every octant and 10 decades, the same signed zeros, ±π, infinities and
    NaN, and ``jnp.arctan2``'s derivative."""
    from spinax import _components

    y = RNG.normal(size=20_000) * 10.0 ** RNG.uniform(-5, 5, 20_000)
    x = RNG.normal(size=20_000) * 10.0 ** RNG.uniform(-5, 5, 20_000)
    special = np.array([0.0, -0.0, 1.0, -1.0, 1e300, np.inf, -np.inf, np.nan])
    sy, sx = (a.ravel() for a in np.meshgrid(special, special))
    y, x = np.concatenate([y, sy, [1.0, -2.0]]), np.concatenate([x, sx, [1.0, 2.0]])
    got = np.asarray(jax.jit(_components.atan2)(y, x))
    want = np.arctan2(y, x)
    finite = np.isfinite(want)
    ulp = np.abs(got - want)[finite] / np.spacing(np.abs(want[finite]))
    assert ulp.max() <= 2
    number = ~np.isnan(want)
    np.testing.assert_array_equal(np.signbit(got[number]), np.signbit(want[number]))
    np.testing.assert_array_equal(got[~finite], want[~finite])  # NaN where numpy's is
    grad = jax.jit(jax.vmap(jax.grad(_components.atan2, argnums=(0, 1))))
    want_grad = jax.vmap(jax.grad(jnp.arctan2, argnums=(0, 1)))(y[:100], x[:100])
    for g, w in zip(grad(y[:100], x[:100]), want_grad, strict=True):
        np.testing.assert_allclose(g, w, rtol=1e-14)

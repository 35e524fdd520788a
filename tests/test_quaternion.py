"""spinax.quaternion: known values, scipy's Rotation as a live oracle, edge cases, bad input.

The oracle runs 1,000 seeded random inputs per property in one jitted call at rtol 1e-12
(float64); an absolute floor of 1e-14 covers components that are zero in exact arithmetic.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation, Slerp

from spinax import quaternion as Q
from spinax._algebra.base.quaternion import _slerp  # the jitted cores, for their caches
from spinax._algebra.conversions.quaternion_matrix import _to_matrix

N = 1000
RTOL, ATOL = 1e-12, 1e-14


def close(actual, desired, rtol=RTOL, atol=ATOL):
    np.testing.assert_allclose(np.asarray(actual), np.asarray(desired), rtol=rtol, atol=atol)


def same_rotation(q, q_ref, rtol=RTOL, atol=ATOL):
    """q equals ±q_ref elementwise (each batch element picks its own sign)."""
    q, q_ref = np.asarray(q), np.asarray(q_ref)
    sign = np.where(np.sum(q * q_ref, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    close(q * sign, q_ref, rtol, atol)


def scipy_rotation(q):
    return Rotation.from_quat(np.asarray(Q.to_xyzw(q)))


def unit_quaternions(rng, n=N):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# --- known values -------------------------------------------------------------------------


def test_hamilton_units():
    one, i, j, k = np.eye(4)
    close(Q.multiply(i, j), k, atol=0)
    close(Q.multiply(j, k), i, atol=0)
    close(Q.multiply(k, i), j, atol=0)
    close(Q.multiply(j, i), -k, atol=0)
    close(Q.multiply(i, i), -one, atol=0)


def test_identity_shape_and_dtype():
    e = Q.identity((2, 3), dtype=jnp.float32)
    assert e.shape == (2, 3, 4) and e.dtype == jnp.float32
    np.testing.assert_array_equal(e[1, 2], [1, 0, 0, 0])
    assert Q.identity().shape == (4,) and Q.identity().dtype == jnp.float64


def test_xyzw_round_trip_matches_scipy_order():
    q = np.array([0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(Q.to_xyzw(q), [0.2, 0.3, 0.4, 0.1])
    np.testing.assert_array_equal(Q.from_xyzw(Q.to_xyzw(q)), q)
    xyzw = Rotation.from_rotvec([0.3, -0.2, 0.1]).as_quat()
    close(Q.from_xyzw(xyzw), Rotation.from_rotvec([0.3, -0.2, 0.1]).as_quat(scalar_first=True))


def test_canonicalize_sign_and_ties():
    rng = np.random.default_rng(1)
    q = unit_quaternions(rng, 8)
    np.testing.assert_array_equal(Q.canonicalize(q), Q.canonicalize(-q))
    assert np.all(np.asarray(Q.canonicalize(q))[:, 0] > 0)
    ties = np.array([[0, 0, -1, 0], [0, -0.6, 0.8, 0], [0, 0, 0, -1], [-0.0, 0.6, -0.8, 0]])
    np.testing.assert_array_equal(
        Q.canonicalize(ties), [[0, 0, 1, 0], [0, 0.6, -0.8, 0], [0, 0, 0, 1], [0, 0.6, -0.8, 0]]
    )
    close(Q.canonicalize(ties), scipy_rotation(ties).as_quat(canonical=True, scalar_first=True))


def test_random_is_uniform_on_so3():
    q = Q.random(jax.random.key(7), (N,))
    assert q.shape == (N, 4)
    close(Q.norm(q), 1, rtol=1e-15)
    # Haar measure: the rotation angle θ has CDF (θ − sin θ)/π; the mean matrix is zero.
    theta = np.asarray(Q.angle_between(Q.identity((N,)), q))
    assert stats.kstest(theta, lambda t: (t - np.sin(t)) / np.pi).pvalue > 1e-3
    assert np.abs(np.asarray(Q.to_matrix(q)).mean(axis=0)).max() < 4 / np.sqrt(N)
    assert not np.allclose(Q.random(jax.random.key(8), (N,)), q)
    q32 = jax.eval_shape(lambda k: Q.random(k, (2, 3), dtype=jnp.float32), jax.random.key(7))
    assert q32.shape == (2, 3, 4) and q32.dtype == jnp.float32


# --- scipy as a live oracle (1,000 seeded samples per property) ------------------------------


def test_oracle_to_matrix(rng):
    q = rng.normal(size=(N, 4))  # not unit: both sides normalise
    close(Q.to_matrix(q), scipy_rotation(q).as_matrix())


def test_oracle_from_matrix(rng):
    rot = Rotation.from_quat(unit_quaternions(rng))
    close(Q.from_matrix(rot.as_matrix()), rot.as_quat(canonical=True, scalar_first=True))


def test_oracle_rotvec_both_ways(rng):
    # Angles up to 3π: from_rotvec is 4π-periodic in |r|, scipy's as_quat sign may differ.
    r = unit_vectors(rng, N) * rng.uniform(0, 3 * np.pi, size=(N, 1))
    same_rotation(Q.from_rotvec(r), Rotation.from_rotvec(r).as_quat(scalar_first=True))
    q = unit_quaternions(rng)
    close(Q.to_rotvec(q), scipy_rotation(q).as_rotvec())
    close(Q.to_rotvec(Q.from_rotvec(r[:, :] / 3)), r / 3)  # |r| < π: the inverse


def test_oracle_axis_angle(rng):
    axis = rng.normal(size=(N, 3))  # not unit: from_axis_angle normalises
    angle = rng.uniform(-2 * np.pi, 2 * np.pi, size=N)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    same_rotation(
        Q.from_axis_angle(axis, angle),
        Rotation.from_rotvec(unit * angle[:, None]).as_quat(scalar_first=True),
    )
    q = unit_quaternions(rng)
    n, theta = Q.to_axis_angle(q)
    rotvec = scipy_rotation(q).as_rotvec()
    close(theta, np.linalg.norm(rotvec, axis=-1))
    close(n * theta[:, None], rotvec)


def test_oracle_composition_and_inverse(rng):
    a, b = unit_quaternions(rng), unit_quaternions(rng)
    close(Q.multiply(a, b), (scipy_rotation(a) * scipy_rotation(b)).as_quat(scalar_first=True))
    scaled = a * rng.uniform(0.1, 10, size=(N, 1))
    close(
        Q.inverse(scaled),
        scipy_rotation(a).inv().as_quat(scalar_first=True)
        / np.linalg.norm(scaled, axis=-1, keepdims=True),
    )


def test_oracle_rotate_vs_apply(rng):
    q, v = unit_quaternions(rng), rng.normal(size=(N, 3))
    close(Q.rotate(q, v), scipy_rotation(q).apply(v))
    close(Q.rotate(Q.conjugate(q), v), scipy_rotation(q).apply(v, inverse=True))


def test_oracle_slerp_vs_scipy_slerp(rng):
    # N + 1 key rotations at times 0..N: segment i interpolates keys i and i + 1.
    keys = unit_quaternions(rng, N + 1)
    # Dyadic t, so that scipy's times i + t and i + t − i are exact (a float t would lose
    # ~1e-13 in i + t near i = 1000, which scipy's path then multiplies by the angle).
    t = rng.integers(0, 2**40, size=N) / 2.0**40
    reference = Slerp(np.arange(N + 1.0), scipy_rotation(keys))(np.arange(N) + t)
    same_rotation(Q.slerp(keys[:-1], keys[1:], t), reference.as_quat(scalar_first=True))
    # The path does not depend on the sign of either end.
    same_rotation(Q.slerp(-keys[:-1], keys[1:], t), reference.as_quat(scalar_first=True))


def test_oracle_angle_between(rng):
    a, b = unit_quaternions(rng), unit_quaternions(rng)
    expected = (scipy_rotation(a).inv() * scipy_rotation(b)).magnitude()
    close(Q.angle_between(a, b), expected)
    close(Q.angle_between(a, -b), expected)


# --- edge cases -------------------------------------------------------------------------------


def test_exact_180_degrees_about_the_axes():
    q = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    R = Q.to_matrix(q)
    np.testing.assert_array_equal(
        R, [np.diag([1, -1, -1]), np.diag([-1, 1, -1]), np.diag([-1, -1, 1])]
    )
    np.testing.assert_array_equal(Q.from_matrix(R), q)
    close(Q.to_rotvec(q), np.pi * q[:, 1:])
    close(Q.from_rotvec(np.pi * q[:, 1:]), q, atol=1e-16)
    close(Q.angle_between(Q.identity((3,)), q), np.pi)


def test_180_degrees_about_random_axes(rng):
    n = unit_vectors(rng, N)
    q = Q.from_axis_angle(n, np.full(N, np.pi))
    R = Q.to_matrix(q)
    close(R, 2 * n[:, :, None] * n[:, None, :] - np.eye(3))  # closed form 2nnᵀ − I
    same_rotation(Q.from_matrix(R), q)
    same_rotation(Q.from_matrix(R), Rotation.from_matrix(np.asarray(R)).as_quat(scalar_first=True))
    close(np.linalg.norm(Q.to_rotvec(q), axis=-1), np.pi)
    close(Q.angle_between(Q.identity((N,)), q), np.pi)


def test_noisy_180_degree_matrices(rng):
    n = unit_vectors(rng, N)
    exact = 2 * n[:, :, None] * n[:, None, :] - np.eye(3)
    noisy = exact + rng.normal(scale=4e-16, size=exact.shape)  # a few ulp off orthonormal
    q = Q.from_matrix(noisy)
    close(Q.norm(q), 1, rtol=1e-15)
    same_rotation(q, np.concatenate([np.zeros((N, 1)), n], axis=-1), atol=1e-14)
    close(Q.to_matrix(q), exact, atol=1e-14)


def test_trace_slightly_above_three(rng):
    ulps = rng.integers(2, 5, size=(N, 3)) * np.finfo(np.float64).eps
    R = np.eye(3) + ulps[:, None, :] * np.eye(3)  # diagonal 1 + a few ulp: trace > 3
    R[:, 0, 1] += 1e-16
    assert np.all(np.trace(R, axis1=1, axis2=2) > 3)
    q = Q.from_matrix(R)
    assert np.all(np.isfinite(q))
    close(q, np.broadcast_to([1.0, 0, 0, 0], q.shape), atol=1e-15)
    assert np.all(np.isfinite(Q.to_rotvec(q))) and np.abs(Q.to_rotvec(q)).max() < 1e-15


@pytest.mark.parametrize("angle", [1e-8, 1e-12, 0.0])
def test_small_angles(rng, angle):
    n = unit_vectors(rng, N)
    r = n * angle
    q = Q.from_rotvec(r)
    close(q, Rotation.from_rotvec(r).as_quat(scalar_first=True), atol=0)
    close(Q.to_matrix(q), Rotation.from_rotvec(r).as_matrix(), atol=0)
    close(Q.to_rotvec(q), r, atol=0)
    close(Q.to_rotvec(Q.from_matrix(Rotation.from_rotvec(r).as_matrix())), r, atol=0)
    close(Q.angle_between(Q.identity((N,)), q), np.full(N, angle), atol=0)
    axis, theta = Q.to_axis_angle(q)
    close(theta, np.full(N, angle), atol=0)
    close(axis, n if angle > 0 else np.broadcast_to([1.0, 0, 0], (N, 3)))
    # slerp halfway along a tiny rotation is the half rotation.
    same_rotation(Q.slerp(Q.identity((N,)), q, np.full(N, 0.5)), Q.from_rotvec(r / 2), atol=0)


@pytest.mark.parametrize(
    ("dtype", "scales", "rtol"),
    [(jnp.float64, (1e200, 1e-200), 1e-14), (jnp.float32, (1e20, 1e-20), 1e-6)],
)
def test_huge_and_tiny_quaternions(rng, dtype, scales, rtol):
    # Tolerances: a few ulp, from rounding s·q and the cancellation in 1 − 2(q2² + q3²).
    q = jnp.asarray(unit_quaternions(rng), dtype=dtype)
    p = jnp.asarray(unit_quaternions(rng), dtype=dtype)
    t = jnp.full(N, 0.3, dtype=dtype)
    for s in scales:
        big = q * jnp.asarray(s, dtype=dtype)
        assert not np.all(
            np.isfinite(jnp.sum(big * big, axis=-1)) & (jnp.sum(big * big, axis=-1) > 0)
        )
        close(Q.norm(big) / jnp.asarray(s, dtype), Q.norm(q), rtol, 0)
        close(Q.normalize(big), q, rtol, rtol)
        close(Q.inverse(big) * jnp.asarray(s, dtype), Q.conjugate(q), rtol, rtol)
        close(Q.to_matrix(big), Q.to_matrix(q), rtol, rtol)
        close(Q.to_rotvec(big), Q.to_rotvec(q), rtol, 4 * rtol)
        close(Q.to_axis_angle(big)[1], Q.to_axis_angle(q)[1], rtol, 4 * rtol)
        close(Q.angle_between(big, p), Q.angle_between(q, p), rtol, 4 * rtol)
        close(Q.slerp(big, p, t), Q.slerp(q, p, t), rtol, 4 * rtol)
        assert Q.normalize(big).dtype == dtype


def test_float32_tier(rng):
    q64, v64 = unit_quaternions(rng), rng.normal(size=(N, 3))
    p64 = unit_quaternions(rng)
    q, v, p = (jnp.asarray(x, dtype=jnp.float32) for x in (q64, v64, p64))
    t = jnp.full(N, 0.7, dtype=jnp.float32)
    pairs = [
        (Q.to_matrix(q), Q.to_matrix(q64)),
        (Q.from_matrix(Q.to_matrix(q)), Q.from_matrix(Q.to_matrix(q64))),
        (Q.to_rotvec(q), Q.to_rotvec(q64)),
        (Q.from_rotvec(v), Q.from_rotvec(v64)),
        (Q.rotate(q, v), Q.rotate(q64, v64)),
        (Q.multiply(q, p), Q.multiply(q64, p64)),
        (Q.slerp(q, p, t), Q.slerp(q64, p64, np.full(N, 0.7))),
        (Q.angle_between(q, p), Q.angle_between(q64, p64)),
    ]
    for low, high in pairs:
        assert low.dtype == jnp.float32
        close(low, high, rtol=1e-5, atol=2e-6)


# --- bad input --------------------------------------------------------------------------------

Q4, V3, M33 = np.array([1.0, 0, 0, 0]), np.zeros(3), np.eye(3)
BAD_SHAPES = [
    ("a", lambda x: Q.multiply(x, Q4)),
    ("b", lambda x: Q.multiply(Q4, x)),
    ("q", Q.conjugate),
    ("q", Q.inverse),
    ("q", Q.norm),
    ("q", Q.normalize),
    ("q", lambda x: Q.rotate(x, V3)),
    ("v", lambda x: Q.rotate(Q4, np.zeros(4))),
    ("axis", lambda x: Q.from_axis_angle(np.zeros(4), 0.1)),
    ("q", Q.to_axis_angle),
    ("r", lambda x: Q.from_rotvec(np.zeros(4))),
    ("q", Q.to_rotvec),
    ("q", Q.to_matrix),
    ("R", lambda x: Q.from_matrix(np.zeros((3, 4)))),
    ("q", Q.from_xyzw),
    ("q", Q.to_xyzw),
    ("q0", lambda x: Q.slerp(x, Q4, 0.5)),
    ("q1", lambda x: Q.slerp(Q4, x, 0.5)),
    ("q0", lambda x: Q.angle_between(x, Q4)),
    ("q1", lambda x: Q.angle_between(Q4, x)),
    ("q", Q.canonicalize),
    ("q", lambda x: Q.kinematics(x, V3)),
    ("omega", lambda x: Q.kinematics(Q4, np.zeros(4))),
]


@pytest.mark.parametrize(("name", "fn"), BAD_SHAPES)
def test_wrong_shape_names_the_argument(name, fn):
    bad = np.zeros((2, 3))  # last axis 3 where 4 is due (functions of vectors ignore it)
    for call in (fn, jax.jit(fn)):
        with pytest.raises(ValueError, match=rf"^{name} must have shape"):
            call(bad)


GOOD = unit_quaternions(np.random.default_rng(3), 3)
ZERO_INPUT = [
    ("normalize", Q.normalize),
    ("inverse", Q.inverse),
    ("to_matrix", Q.to_matrix),
    ("to_rotvec", Q.to_rotvec),
    ("to_axis_angle", Q.to_axis_angle),
    ("slerp q0", lambda q: Q.slerp(q, GOOD, jnp.full(3, 0.4))),
    ("slerp q1", lambda q: Q.slerp(GOOD, q, jnp.full(3, 0.4))),
    ("angle_between", lambda q: Q.angle_between(GOOD, q)),
]


@pytest.mark.parametrize(("label", "fn"), ZERO_INPUT, ids=[z[0] for z in ZERO_INPUT])
def test_zero_quaternion_is_an_error_when_concrete(label, fn):
    q = GOOD.copy()
    q[1] = 0
    with pytest.raises(ValueError, match=r"zero quaternion at batch index \(1,\)"):
        fn(q)


@pytest.mark.parametrize(("label", "fn"), ZERO_INPUT, ids=[z[0] for z in ZERO_INPUT])
def test_zero_quaternion_is_nan_only_in_its_element_under_jit(label, fn):
    q = GOOD.copy()
    q[1] = 0
    jitted = jax.jit(fn)
    for bad_out, good_out in zip(
        jax.tree.leaves(jitted(q)), jax.tree.leaves(jitted(GOOD)), strict=True
    ):
        bad_out, good_out = np.asarray(bad_out), np.asarray(good_out)
        assert np.all(np.isnan(bad_out[1]))
        np.testing.assert_array_equal(bad_out[[0, 2]], good_out[[0, 2]])


def test_zero_quaternion_is_nan_only_in_its_element_under_vmap():
    q = GOOD.copy()
    q[1] = 0
    out = np.asarray(jax.vmap(Q.to_matrix)(q))
    assert np.all(np.isnan(out[1])) and np.all(np.isfinite(out[[0, 2]]))


def test_zero_axis_is_an_error():
    axis = np.array([[1.0, 0, 0], [0, 0, 0]])
    with pytest.raises(ValueError, match=r"axis is a zero vector at batch index \(1,\)"):
        Q.from_axis_angle(axis, np.array([0.1, 0.2]))
    out = jax.jit(Q.from_axis_angle)(axis, np.array([0.1, 0.2]))
    assert np.all(np.isnan(out[1])) and np.all(np.isfinite(out[0]))


def test_bad_element_does_not_change_other_gradients():
    q = GOOD.copy()
    q[1] = 0
    loss = jax.jit(jax.grad(lambda x: jnp.nansum(Q.to_matrix(x) ** 3)))
    bad_grad, good_grad = np.asarray(loss(q)), np.asarray(loss(GOOD))
    np.testing.assert_array_equal(bad_grad[[0, 2]], good_grad[[0, 2]])
    assert np.all(np.isfinite(bad_grad))


def test_broadcasting_over_leading_axes(rng):
    a = unit_quaternions(rng, 6).reshape(3, 1, 2, 4)
    b = unit_quaternions(rng, 2)
    v = rng.normal(size=(1, 3))
    shape = lambda fn, *args: jax.eval_shape(fn, *args).shape  # traces, compiles nothing
    assert shape(Q.multiply, a, b) == (3, 1, 2, 4)
    assert shape(Q.rotate, a, v) == (3, 1, 2, 3)
    assert shape(Q.slerp, a, b, 0.5) == (3, 1, 2, 4)
    assert shape(Q.angle_between, b, a) == (3, 1, 2)
    assert shape(Q.from_axis_angle, v, np.zeros((4, 1))) == (4, 1, 4)
    assert shape(Q.kinematics, b, v) == (2, 4)
    close(Q.rotate(a, v)[2, 0, 1], Q.rotate(a[2, 0, 1], v[0]), atol=0)


def test_new_values_do_not_recompile(rng):
    q, p = unit_quaternions(rng, 5), unit_quaternions(rng, 5)
    Q.to_matrix(q), Q.slerp(q, p, 0.3), Q.multiply(q, p)
    sizes = [_to_matrix._cache_size(), _slerp._cache_size(), Q.multiply._cache_size()]
    Q.to_matrix(p), Q.slerp(p, q, 0.7), Q.multiply(p, q)
    assert [_to_matrix._cache_size(), _slerp._cache_size(), Q.multiply._cache_size()] == sizes

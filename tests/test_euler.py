"""spinax.euler: known values, scipy as the live oracle, gimbal lock, rates, gradients, errors.

Most tests loop over the 24 conventions in eager mode: every primitive compiles once per shape and
is reused by every sequence, which is far cheaper than one ``jit`` compilation per sequence.
"""

import warnings

import hypothesis.strategies as st
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from scipy.spatial.transform import Rotation

from spinax import euler

N = 1000  # random inputs per property and convention; one batch shape, so compilations are shared
P = 4  # points per gradient check
CONVENTIONS = [*euler.SEQUENCES, *(s.lower() for s in euler.SEQUENCES)]
# Gradients run the same code for every convention up to static axis indices and a sign: one
# of each kind (intrinsic/extrinsic × Tait-Bryan/proper, both signs) keeps compilation cheap.
REPRESENTATIVE = ["XYZ", "xyz", "ZYZ", "zxz"]
LECTURE = ["1-2-1", "1-3-1", "2-1-2", "2-3-2", "3-1-3", "3-2-3"]
LECTURE += ["1-2-3", "2-3-1", "3-1-2", "3-2-1", "2-1-3", "1-3-2"]


def proper(seq):
    return seq[0].lower() == seq[2].lower()


def poles(seq):
    """The middle angles of gimbal lock."""
    return (0.0, np.pi) if proper(seq) else (np.pi / 2, -np.pi / 2)


def angle_difference(a, b):
    """``a − b`` reduced to (−π, π]: angles that differ by 2π are the same."""
    return np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))


def scipy_quaternion(rotation):
    """Scalar-first quaternion of a scipy Rotation."""
    return rotation.as_quat(canonical=False)[..., [3, 0, 1, 2]]


def scipy_euler(rotation, seq):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy warns at gimbal lock
        return rotation.as_euler(seq)


def random_angles(rng, n=N):
    return rng.uniform(-np.pi, np.pi, (n, 3))


def lock_angles(rng, seq, offset=0.0, n=N):
    """Angles whose middle one is ``offset`` from a pole (half at each pole, both signs)."""
    angles = random_angles(rng, n)
    pole = np.where(np.arange(n) % 2 == 0, *poles(seq))
    angles[:, 1] = pole + offset * np.where(np.arange(n) % 4 < 2, 1.0, -1.0)
    return angles


def vee(w):
    """ω of a skew matrix [ω]× (antisymmetrised)."""
    return 0.5 * np.stack(
        [w[..., 2, 1] - w[..., 1, 2], w[..., 0, 2] - w[..., 2, 0], w[..., 1, 0] - w[..., 0, 1]], -1
    )


# --------------------------------------------------------------------------------------------
# Sequences and known values


def test_sequences_are_the_lectures_twelve():
    assert len(set(euler.SEQUENCES)) == 12
    for ours, lecture in zip(euler.SEQUENCES, LECTURE, strict=True):
        assert ours == "".join("XYZ"[int(a) - 1] for a in lecture.split("-"))
    assert sum(proper(s) for s in euler.SEQUENCES) == 6


@pytest.mark.parametrize("lecture", LECTURE)
def test_lecture_strings_are_intrinsic(lecture, rng):
    angles = random_angles(rng)
    scipy_seq = "".join("XYZ"[int(a) - 1] for a in lecture.split("-"))
    expected = Rotation.from_euler(scipy_seq, angles).as_matrix()
    for seq in (lecture, lecture.replace("-", "")):
        np.testing.assert_allclose(euler.to_matrix(angles, seq), expected, atol=1e-15)


def test_elementary_rotations_known_values():
    t = 0.7
    c, s = np.cos(t), np.sin(t)
    rx = [[1, 0, 0], [0, c, -s], [0, s, c]]
    ry = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    rz = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    np.testing.assert_allclose(euler.to_matrix(jnp.array([t, 0, 0]), "XYZ"), rx, atol=1e-16)
    np.testing.assert_allclose(euler.to_matrix(jnp.array([0, t, 0]), "XYZ"), ry, atol=1e-16)
    np.testing.assert_allclose(euler.to_matrix(jnp.array([0, 0, t]), "XYZ"), rz, atol=1e-16)
    # Intrinsic multiplies on the right, extrinsic on the left.
    angles = jnp.array([0.3, -0.4, 1.1])
    r = [np.asarray(euler.to_matrix(jnp.zeros(3).at[i].set(angles[i]), "XYZ")) for i in range(3)]
    np.testing.assert_allclose(euler.to_matrix(angles, "XYZ"), r[0] @ r[1] @ r[2], atol=1e-15)
    np.testing.assert_allclose(euler.to_matrix(angles, "xyz"), r[2] @ r[1] @ r[0], atol=1e-15)
    np.testing.assert_allclose(
        euler.to_quaternion(jnp.array([t, 0, 0]), "XYZ"),
        [np.cos(t / 2), np.sin(t / 2), 0, 0],
        atol=1e-16,
    )


def test_zyx_rates_known_formula(rng):
    """Yaw-pitch-roll: φ̇ = p + (q sφ + r cφ) tθ, θ̇ = q cφ − r sφ, ψ̇ = (q sφ + r cφ)/cθ."""
    angles = rng.uniform(-1.4, 1.4, (N, 3))
    omega = rng.normal(size=(N, 3))  # (p, q, r)
    _, theta, phi = angles.T  # (ψ, θ, φ)
    p, q, r = omega.T
    expected = np.stack(
        [
            (q * np.sin(phi) + r * np.cos(phi)) / np.cos(theta),
            q * np.cos(phi) - r * np.sin(phi),
            p + (q * np.sin(phi) + r * np.cos(phi)) * np.tan(theta),
        ],
        -1,
    )
    np.testing.assert_allclose(
        euler.omega_to_rates(angles, omega, "ZYX"), expected, rtol=1e-12, atol=1e-13
    )


# --------------------------------------------------------------------------------------------
# scipy as the oracle, all 24 conventions, float64


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_to_matrix_and_to_quaternion_match_scipy(seq, rng):
    angles = random_angles(rng)
    rotation = Rotation.from_euler(seq, angles)
    np.testing.assert_allclose(
        euler.to_matrix(angles, seq), rotation.as_matrix(), rtol=1e-12, atol=1e-12
    )
    # Both compose the same elementary quaternions, so even the sign agrees.
    np.testing.assert_allclose(
        euler.to_quaternion(angles, seq), scipy_quaternion(rotation), rtol=1e-12, atol=1e-12
    )


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_from_quaternion_and_from_matrix_match_scipy(seq, rng):
    rotation = Rotation.random(N, rng=rng)
    expected = scipy_euler(rotation, seq)
    # Any nonzero scale and either sign is the same rotation.
    scale = np.exp(rng.uniform(-3, 3, (N, 1))) * rng.choice([-1.0, 1.0], (N, 1))
    from_q = np.asarray(euler.from_quaternion(scale * scipy_quaternion(rotation), seq))
    from_r = np.asarray(euler.from_matrix(rotation.as_matrix(), seq))
    for angles in (from_q, from_r):
        # Random rotations are far from gimbal lock (min distance here ~1e-2), so the angles are
        # unique up to 2π; the matrices agree as well.
        assert np.asarray(euler.gimbal_lock_distance(expected, seq)).min() > 1e-4
        np.testing.assert_allclose(angle_difference(angles, expected), 0, atol=1e-12)
        np.testing.assert_allclose(euler.to_matrix(angles, seq), rotation.as_matrix(), atol=1e-12)
        # scipy's ranges: first and third in (−π, π], middle in [−π/2, π/2] or [0, π].
        assert np.all((angles[:, [0, 2]] > -np.pi) & (angles[:, [0, 2]] <= np.pi))
        low, high = (0, np.pi) if proper(seq) else (-np.pi / 2, np.pi / 2)
        assert np.all((angles[:, 1] >= low) & (angles[:, 1] <= high))


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_canonical_angles_round_trip_exactly(seq, rng):
    """Inside scipy's ranges the angles are unique: angles → matrix → the same angles."""
    angles = random_angles(rng)
    angles[:, 1] = rng.uniform(0.05, np.pi - 0.05, N) - (0 if proper(seq) else np.pi / 2)
    np.testing.assert_allclose(
        euler.from_matrix(euler.to_matrix(angles, seq), seq), angles, atol=1e-12
    )
    np.testing.assert_allclose(
        euler.from_quaternion(euler.to_quaternion(angles, seq), seq), angles, atol=1e-12
    )


# --------------------------------------------------------------------------------------------
# Gimbal lock


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_gimbal_lock_inputs_round_trip(seq, rng):
    """At the pole and within 1e-12 of it the matrices round-trip to 1e-12, without warnings."""
    for offset in (0.0, 1e-13, 1e-12):
        angles = lock_angles(rng, seq, offset)
        rotation = Rotation.from_euler(seq, angles)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            from_q = np.asarray(euler.from_quaternion(scipy_quaternion(rotation), seq))
            from_r = np.asarray(euler.from_matrix(rotation.as_matrix(), seq))
        for back in (from_q, from_r):
            np.testing.assert_allclose(
                euler.to_matrix(back, seq), rotation.as_matrix(), rtol=0, atol=1e-12
            )
            if offset == 0:
                # Exactly at the pole: scipy's choice, third angle 0, the first carrying the rest.
                assert np.all(back[:, 2] == 0)
                np.testing.assert_allclose(
                    angle_difference(back, scipy_euler(rotation, seq)), 0, atol=1e-12
                )


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_gimbal_lock_distance_is_det_of_rate_matrix(seq, rng):
    angles = random_angles(rng)
    angles[:4, 1] = [*poles(seq), *poles(seq)]
    # E assembled column by column from rates_to_omega on unit rates.
    unit = np.broadcast_to(np.eye(3)[:, None, :], (3, N, 3))
    e = np.stack([np.asarray(euler.rates_to_omega(angles, unit[j], seq)) for j in range(3)], -1)
    distance = np.asarray(euler.gimbal_lock_distance(angles, seq))
    np.testing.assert_allclose(distance, np.abs(np.linalg.det(e)), atol=1e-15)
    middle = angles[:, 1]
    np.testing.assert_allclose(
        distance, np.abs(np.sin(middle) if proper(seq) else np.cos(middle)), atol=1e-16
    )
    assert np.all(distance[:4] < 1e-15)
    locked = np.asarray(euler.gimbal_lock(angles, seq, tol=0.1))
    assert locked.dtype == bool
    np.testing.assert_array_equal(locked, distance <= 0.1)


def test_gimbal_lock_is_a_boolean_false_away_from_the_pole():
    """The lecture's ξ = 0°, 60°, 80° are not locked; ±90° is, in float64 and float32."""
    xi = np.array([0.0, 60.0, 80.0, 90.0, -90.0]) * np.pi / 180
    angles = np.stack([np.full(5, 0.3), xi, np.full(5, 0.2)], -1)
    for dtype in (np.float64, np.float32):
        locked = np.asarray(euler.gimbal_lock(angles.astype(dtype), "1-2-3"))
        assert locked.dtype == bool
        np.testing.assert_array_equal(locked, [False, False, False, True, True])
    assert euler.GIMBAL_LOCK_TOL == 1e-7


@pytest.mark.parametrize("seq", ["XYZ", "zxz"])
def test_gimbal_lock_default_tolerance_is_scipys(seq, rng):
    """Locked exactly where scipy's as_euler warns "Gimbal lock detected" (1e-7 rad)."""
    for offset, expected in ((0.5e-7, True), (2e-7, False)):
        angles = lock_angles(rng, seq, offset, n=4)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            Rotation.from_euler(seq, angles).as_euler(seq)
        warned = any("Gimbal lock" in str(w.message) for w in caught)
        assert warned == expected
        np.testing.assert_array_equal(euler.gimbal_lock(angles, seq), expected)


# --------------------------------------------------------------------------------------------
# Rates


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_rates_to_omega_matches_finite_differences_of_scipy(seq, rng):
    """ω^B from [ω]× = Rᵀ Ṙ, Ṙ by fourth-order central differences of scipy's matrices."""
    angles, rates = random_angles(rng), rng.normal(size=(N, 3))
    h = 3e-4  # truncation (h |rates|)⁴ and round-off eps / h both below 1e-11
    r = {k: Rotation.from_euler(seq, angles + k * h * rates).as_matrix() for k in (-2, -1, 1, 2)}
    r_dot = (8 * (r[1] - r[-1]) - (r[2] - r[-2])) / (12 * h)
    expected = vee(np.swapaxes(Rotation.from_euler(seq, angles).as_matrix(), -1, -2) @ r_dot)
    np.testing.assert_allclose(
        euler.rates_to_omega(angles, rates, seq), expected, rtol=0, atol=1e-11
    )


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_omega_to_rates_inverts_rates_to_omega_away_from_the_pole(seq, rng):
    angles, rates = random_angles(rng), rng.normal(size=(N, 3))
    far = np.asarray(euler.gimbal_lock_distance(angles, seq)) > 0.05
    omega = euler.rates_to_omega(angles, rates, seq)
    back = np.asarray(euler.omega_to_rates(angles, omega, seq))
    np.testing.assert_allclose(back[far], rates[far], rtol=1e-12, atol=1e-12)
    omega = rng.normal(size=(N, 3))
    again = euler.rates_to_omega(angles, euler.omega_to_rates(angles, omega, seq), seq)
    np.testing.assert_allclose(np.asarray(again)[far], omega[far], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seq", CONVENTIONS)
def test_omega_to_rates_at_gimbal_lock_is_singular_without_exception(seq, rng):
    angles = lock_angles(rng, seq)
    unit = np.broadcast_to(np.eye(3)[:, None, :], (3, N, 3))
    e1, e2 = (np.asarray(euler.rates_to_omega(angles, unit[j], seq)) for j in range(2))
    # ω with a unit component along e1 × e2 (which the outer rates divide by det E) and a
    # random one along e2 (the middle rate).
    middle = rng.normal(size=N)
    omega = np.cross(e1, e2) + middle[:, None] * e2
    rates = np.asarray(euler.omega_to_rates(angles, omega, seq))
    # Exactly singular (sin 0 = 0: ±inf or NaN) or round-off singular (cos(π/2) = 6e-17: huge)
    # first and third rates; the middle rate is finite and exact. (Under jit: the jit test.)
    outer = rates[:, [0, 2]]
    assert np.all(~np.isfinite(outer) | (np.abs(outer) > 1e14))
    np.testing.assert_allclose(rates[:, 1], middle, rtol=0, atol=1e-15)


def test_rates_broadcast_over_leading_axes(rng):
    # The batch shape (3, 1, 2) of the property tests, reached by broadcasting.
    angles, rates = rng.normal(size=(3, 1, 1, 3)), rng.normal(size=(2, 3))
    omega = euler.rates_to_omega(angles, rates, "ZXZ")
    assert omega.shape == (3, 1, 2, 3)
    shape = (3, 1, 2, 3)
    expected = euler.rates_to_omega(
        np.broadcast_to(angles, shape), np.broadcast_to(rates, shape), "ZXZ"
    )
    np.testing.assert_array_equal(omega, expected)
    assert euler.omega_to_rates(angles, rates, "ZXZ").shape == shape


# --------------------------------------------------------------------------------------------
# Gradients: jacfwd (built on jvp) and jacrev (built on vjp) are finite, agree with each other
# and with central differences to 1e-6 relative. Everything is evaluated on batches of N, the
# shape the value tests already compiled in eager mode (the primal half of every derivative and
# all the differences then reuse those compilations).


def central_jacobian(f, args, argnum, h=1e-6):
    """∂f/∂args[argnum] at the first P of N points by central differences: (P, *out, n).

    The 2 n P shifted points go in one batch of N rows (padded with the first point), the
    shape the value tests compiled.
    """
    n = args[argnum].shape[-1]

    def rows(a, shift):
        at_points = np.broadcast_to(a[None, :P, None, :], (2, P, n, a.shape[-1])) + shift
        return np.concatenate(
            [at_points.reshape(-1, a.shape[-1]), np.repeat(a[:1], N - 2 * P * n, 0)]
        )

    shift = h * np.stack([np.eye(n), -np.eye(n)])[:, None]  # (2, 1, n, n)
    out = np.asarray(f(*(rows(a, shift if k == argnum else 0) for k, a in enumerate(args))))
    out = out[: 2 * P * n].reshape(2, P, n, *out.shape[1:])
    return np.moveaxis((out[0] - out[1]) / (2 * h), 1, -1)


def jacobians(f, *args, argnum=0):
    """Forward and reverse Jacobians at each point, checked finite and equal."""
    jac_fwd = np.asarray(jax.vmap(jax.jacfwd(f, argnums=argnum))(*args))
    jac_rev = np.asarray(jax.vmap(jax.jacrev(f, argnums=argnum))(*args))
    assert np.all(np.isfinite(jac_fwd)) and np.all(np.isfinite(jac_rev))
    np.testing.assert_allclose(jac_fwd, jac_rev, rtol=1e-12, atol=1e-12)
    return jac_fwd


def check_gradients(f, *args):
    for argnum in range(len(args)):
        np.testing.assert_allclose(
            jacobians(f, *args, argnum=argnum)[:P],
            central_jacobian(f, args, argnum),
            rtol=1e-6,
            atol=1e-8,
        )


def skew(u):
    """[u]× for a batch of vectors, typed out."""
    zero = np.zeros(u.shape[:-1])
    rows = [
        [zero, -u[..., 2], u[..., 1]],
        [u[..., 2], zero, -u[..., 0]],
        [-u[..., 1], u[..., 0], zero],
    ]
    return np.stack([np.stack(row, -1) for row in rows], -2)


# One Tait–Bryan and one proper sequence by default (the gradient battery checks every
# conversion too, tests/test_gradients.py); the extrinsic pair adds ~70 s of compilation.
GRADIENT_SEQUENCES = [
    "XYZ",
    "ZYZ",
    *(pytest.param(s, marks=pytest.mark.slow) for s in ("xyz", "zxz")),
]


@pytest.mark.parametrize("seq", GRADIENT_SEQUENCES)
def test_gradients_away_from_gimbal_lock(seq, rng):
    angles = random_angles(rng)
    angles[:, 1] = rng.uniform(0.2, np.pi - 0.2, N) - (0 if proper(seq) else np.pi / 2)
    check_gradients(lambda a: euler.to_matrix(a, seq), angles)
    check_gradients(lambda a: euler.to_quaternion(a, seq), angles)
    rotation = Rotation.from_euler(seq, angles)
    # from_quaternion is smooth on all of R⁴ \ 0 (it ignores the norm).
    check_gradients(lambda q: euler.from_quaternion(q, seq), scipy_quaternion(rotation))
    vector = rng.normal(size=(N, 3))
    check_gradients(lambda a, r: euler.rates_to_omega(a, r, seq), angles, vector)
    check_gradients(lambda a, w: euler.omega_to_rates(a, w, seq), angles, vector)
    check_gradients(lambda a: euler.gimbal_lock_distance(a, seq), angles)
    # from_matrix is differentiable along SO(3): d/dt at R exp(t [u]×) against differences.
    u, h = rng.normal(size=(N, 3)), 1e-6
    tangent = rotation.as_matrix() @ skew(u)
    jac = jacobians(lambda m: euler.from_matrix(m, seq), rotation.as_matrix())
    plus = euler.from_matrix((rotation * Rotation.from_rotvec(h * u)).as_matrix(), seq)
    minus = euler.from_matrix((rotation * Rotation.from_rotvec(-h * u)).as_matrix(), seq)
    np.testing.assert_allclose(
        np.einsum("pakl,pkl->pa", jac, tangent),
        angle_difference(plus, minus) / (2 * h),
        rtol=1e-6,
        atol=1e-8,
    )


@pytest.mark.parametrize("seq", REPRESENTATIVE)
def test_gradients_at_gimbal_lock(seq, rng):
    """At the lock the Jacobians are finite and jacfwd == jacrev; along the lock (only the free
    sum or difference of the outer angles changes) the derivative matches central differences."""
    angles = lock_angles(rng, seq)
    direction = np.array([0.8, 0.0, -0.3])
    h = 1e-6
    for to, back in (
        (euler.to_quaternion, euler.from_quaternion),
        (euler.to_matrix, euler.from_matrix),
    ):
        jac_back = jacobians(lambda x, back=back: back(x, seq), np.asarray(to(angles, seq)))
        jac_to = jacobians(lambda a, to=to: to(a, seq), angles)
        # The chain rule along angles + t · direction.
        tangent = (jac_to @ direction).reshape(N, -1)
        derivative = np.einsum("nak,nk->na", jac_back.reshape(N, 3, -1), tangent)
        plus, minus = (back(to(angles + sign * h * direction, seq), seq) for sign in (1, -1))
        np.testing.assert_allclose(
            derivative, angle_difference(plus, minus) / (2 * h), rtol=1e-6, atol=1e-8
        )
        assert np.all(np.abs(derivative[:, 0]) > 0.1)  # the first angle does move


# --------------------------------------------------------------------------------------------
# jit and vmap, float32, scale


def test_jit_and_vmap_match_eager_without_retracing_and_isolate_bad_elements(rng):
    """One compilation of everything, equal to eager mode. A zero quaternion and a reflection give
    NaN in their own batch element only, the other elements bit for bit unchanged; angles at
    gimbal lock give huge first and third rates from omega_to_rates, no exception."""
    seq, traces = "yxz", []

    @jax.jit
    def everything(angles, rates, q, matrices):
        traces.append(None)
        return [
            euler.to_matrix(angles, seq),
            euler.to_quaternion(angles, seq),
            euler.from_matrix(matrices, seq),
            euler.from_quaternion(q, seq),
            jax.vmap(lambda q: euler.from_quaternion(q, seq))(q),
            euler.rates_to_omega(angles, rates, seq),
            euler.omega_to_rates(angles, rates, seq),
            euler.gimbal_lock_distance(angles, seq),
        ]

    for _ in range(2):
        angles, rates = random_angles(rng), rng.normal(size=(N, 3))
        rotation = Rotation.random(N, rng=rng)
        q, matrices = scipy_quaternion(rotation), rotation.as_matrix()
        jitted = everything(angles, rates, q, matrices)
        eager = everything.__wrapped__(angles, rates, q, matrices)
        for a, b in zip(jitted, eager, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-14)
        np.testing.assert_array_equal(jitted[4], jitted[3])  # vmap == batch
    assert len(traces) == 3  # one trace for jit; the eager calls add one each
    q[1], matrices[2], angles[3, 1] = 0, -np.eye(3), np.pi / 2
    out = everything(angles, rates, q, matrices)
    assert len(traces) == 3
    assert np.all(np.isnan(out[3][1])) and not np.any(np.isnan(np.delete(out[3], 1, 0)))
    assert np.all(np.isnan(out[2][2])) and not np.any(np.isnan(np.delete(out[2], 2, 0)))
    # The other bodies' results are bit for bit those of the clean batch.
    for k, bad in ((3, 1), (2, 2), (6, 3)):
        np.testing.assert_array_equal(np.delete(out[k], bad, 0), np.delete(jitted[k], bad, 0))
    assert np.all(np.abs(out[6][3, [0, 2]]) > 1e10) and np.isfinite(out[6][3, 1])


@pytest.mark.parametrize("seq", ["XYZ", "zxz"])
def test_float32(seq, rng):
    angles = random_angles(rng).astype(np.float32)
    rates = rng.normal(size=(N, 3)).astype(np.float32)
    reference = Rotation.from_euler(seq, angles.astype(np.float64))
    matrix = euler.to_matrix(angles, seq)
    q = euler.to_quaternion(angles, seq)
    outputs = [
        matrix,
        q,
        euler.from_matrix(matrix, seq),
        euler.from_quaternion(q, seq),
        euler.rates_to_omega(angles, rates, seq),
        euler.omega_to_rates(angles, rates, seq),
        euler.gimbal_lock_distance(angles, seq),
    ]
    assert all(x.dtype == jnp.float32 for x in outputs)
    np.testing.assert_allclose(matrix, reference.as_matrix(), atol=1e-6)
    np.testing.assert_allclose(euler.to_matrix(outputs[2], seq), reference.as_matrix(), atol=3e-6)
    np.testing.assert_allclose(euler.to_matrix(outputs[3], seq), reference.as_matrix(), atol=3e-6)
    expected = euler.rates_to_omega(angles.astype(np.float64), rates.astype(np.float64), seq)
    np.testing.assert_allclose(outputs[4], expected, atol=2e-6)
    # At the pole, float32 round-off stays inside the lock band: scipy's choice, third angle 0.
    locked = lock_angles(rng, seq).astype(np.float32)
    back = np.asarray(euler.from_quaternion(euler.to_quaternion(locked, seq), seq))
    assert np.all(back[:, 2] == 0)
    np.testing.assert_allclose(euler.to_matrix(back, seq), euler.to_matrix(locked, seq), atol=3e-6)


@pytest.mark.parametrize(
    ("dtype", "binary", "decimal"), [(np.float64, 664, 200), (np.float32, 66, 20)]
)
def test_quaternion_scale_does_not_matter(dtype, binary, decimal, rng):
    """2^±664 ≈ 1e±200 (float64), 2^±66 ≈ 1e±20 (float32): scaling by a power of two is exact, so
    the angles are bit for bit the same; decimal scales round q by an ulp first."""
    q = scipy_quaternion(Rotation.random(N, rng=rng)).astype(dtype)
    expected = np.asarray(euler.from_quaternion(q, "XYZ"))
    ulp = np.finfo(dtype).eps
    for sign in (1, -1):
        exact = euler.from_quaternion(q * dtype(2.0 ** (sign * binary)), "XYZ")
        np.testing.assert_array_equal(exact, expected)
        rounded = euler.from_quaternion(q * dtype(10.0 ** (sign * decimal)), "XYZ")
        np.testing.assert_allclose(rounded, expected, rtol=0, atol=64 * ulp)


# --------------------------------------------------------------------------------------------
# Bad input


BAD_SEQUENCES = ["XYW", "XXY", "XYY", "XyZ", "xy", "XYZX", "", "1-2-4", "1-1-2", "1-23-", "abc"]


@pytest.mark.parametrize("seq", BAD_SEQUENCES)
def test_unknown_sequence_is_a_value_error_naming_it(seq):
    calls = [
        lambda: euler.to_matrix(jnp.zeros(3), seq),
        lambda: euler.to_quaternion(jnp.zeros(3), seq),
        lambda: euler.from_matrix(jnp.eye(3), seq),
        lambda: euler.from_quaternion(jnp.array([1.0, 0, 0, 0]), seq),
        lambda: euler.rates_to_omega(jnp.zeros(3), jnp.zeros(3), seq),
        lambda: euler.omega_to_rates(jnp.zeros(3), jnp.zeros(3), seq),
        lambda: euler.gimbal_lock_distance(jnp.zeros(3), seq),
        lambda: euler.gimbal_lock(jnp.zeros(3), seq),
        lambda: jax.jit(euler.to_matrix, static_argnames="seq")(
            jnp.zeros(3), seq=seq
        ),  # at trace time
    ]
    for call in calls:
        with pytest.raises(ValueError, match=repr(seq).replace("[", r"\[")):
            call()


def test_sequence_that_is_not_a_string():
    with pytest.raises(ValueError, match="must be a string"):
        euler.to_matrix(jnp.zeros(3), ("X", "Y", "Z"))


def test_wrong_shapes_are_value_errors():
    with pytest.raises(ValueError, match=r"angles must have shape \(\.\.\., 3\)"):
        euler.to_matrix(jnp.zeros(4), "XYZ")
    with pytest.raises(ValueError, match=r"angles must have shape"):
        euler.to_quaternion(jnp.zeros((3, 2)), "XYZ")
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\)"):
        euler.from_quaternion(jnp.zeros(3), "XYZ")
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\)"):
        euler.from_matrix(jnp.zeros((3, 4)), "XYZ")
    with pytest.raises(ValueError, match=r"rates must have shape"):
        euler.rates_to_omega(jnp.zeros(3), jnp.zeros(2), "XYZ")
    with pytest.raises(ValueError, match=r"omega must have shape"):
        euler.omega_to_rates(jnp.zeros(3), jnp.zeros(2), "XYZ")
    with pytest.raises(ValueError, match=r"angles must have shape"):
        euler.gimbal_lock_distance(jnp.float64(0.0), "XYZ")


def test_bad_values_raise_when_concrete(rng):
    rotation = Rotation.random(N, rng=rng)
    q, matrices = scipy_quaternion(rotation), rotation.as_matrix()
    q[1], matrices[7] = 0, -matrices[7]
    with pytest.raises(ValueError, match=r"zero quaternion at batch index \(1,\)"):
        euler.from_quaternion(q, "ZYZ")
    with pytest.raises(ValueError, match=r"determinant <= 0 .* at batch index \(7,\)"):
        euler.from_matrix(matrices, "XYZ")


# --------------------------------------------------------------------------------------------
# Properties over batch shapes


@settings(max_examples=30, deadline=None)
@given(
    seq=st.sampled_from(["1-2-3", "zxz"]),  # the 24 conventions: the oracle tests
    shape=st.sampled_from([(), (1,), (3, 1, 2)]),
    seed=st.integers(0, 2**32 - 1),
)
def test_round_trips_over_batch_shapes(seq, shape, seed):
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-np.pi, np.pi, (*shape, 3))
    matrix = euler.to_matrix(angles, seq)
    q = euler.to_quaternion(angles, seq)
    assert matrix.shape == (*shape, 3, 3) and q.shape == (*shape, 4)
    np.testing.assert_allclose(
        euler.to_matrix(euler.from_matrix(matrix, seq), seq), matrix, atol=1e-12
    )
    back = np.asarray(euler.to_quaternion(euler.from_quaternion(q, seq), seq))
    sign = np.sign(np.sum(back * np.asarray(q), axis=-1, keepdims=True))
    np.testing.assert_allclose(sign * back, q, atol=1e-12)
    rates = rng.normal(size=(*shape, 3))
    omega = euler.rates_to_omega(angles, rates, seq)
    far = np.asarray(euler.gimbal_lock_distance(angles, seq)) > 1e-3
    again = np.asarray(euler.omega_to_rates(angles, omega, seq))
    assert omega.shape == again.shape == (*shape, 3)
    np.testing.assert_allclose(again[far], rates[far], rtol=1e-9, atol=1e-9)

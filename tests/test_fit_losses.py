"""spinax.fit losses (known values, sign invariance, safe gradients) and Observations validation."""

import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spinax import quaternion
from spinax.fit import (
    Loss,
    Observations,
    chordal_distance_squared,
    geodesic_angle_squared,
    omega_residual,
    orientation_residual,
)

S = np.sqrt(0.5)
QUARTER_X = np.array([S, S, 0.0, 0.0])  # 90° about body x
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def test_known_values_for_a_quarter_turn():
    assert float(chordal_distance_squared(QUARTER_X, IDENTITY)) == pytest.approx(0.5, rel=1e-15)
    assert float(geodesic_angle_squared(QUARTER_X, IDENTITY)) == pytest.approx(
        (np.pi / 2) ** 2, rel=1e-14
    )
    # Residuals are body-frame rotation vectors of q̂* ⊗ q: along +x, 2 sin 45° or π/2.
    np.testing.assert_allclose(orientation_residual(QUARTER_X, IDENTITY), [2 * S, 0, 0], atol=1e-15)
    np.testing.assert_allclose(
        orientation_residual(QUARTER_X, IDENTITY, "geodesic"), [np.pi / 2, 0, 0], atol=1e-15
    )


def test_losses_ignore_quaternion_signs(rng):
    q = np.asarray(quaternion.random(jax.random.key(1), (6,)))
    q_hat = np.asarray(quaternion.random(jax.random.key(2), (6,)))
    for kind in ("chordal", "geodesic"):
        r = orientation_residual(q, q_hat, kind)
        np.testing.assert_allclose(orientation_residual(-q, q_hat, kind), r, atol=1e-15)
        np.testing.assert_allclose(orientation_residual(q, -q_hat, kind), r, atol=1e-15)
    np.testing.assert_allclose(geodesic_angle_squared(-q, q_hat), geodesic_angle_squared(q, q_hat))
    np.testing.assert_allclose(
        chordal_distance_squared(-q, q_hat), chordal_distance_squared(q, q_hat), atol=1e-15
    )


def test_residual_norms_and_angle_oracle():
    q = np.asarray(quaternion.random(jax.random.key(3), (50,)))
    q_hat = np.asarray(quaternion.random(jax.random.key(4), (50,)))
    # Oracle: θ = 2 arccos |⟨q, q̂⟩|.
    theta = 2 * np.arccos(np.clip(np.abs(np.sum(q * q_hat, axis=-1)), 0, 1))
    np.testing.assert_allclose(geodesic_angle_squared(q, q_hat), theta**2, rtol=1e-10)
    chordal = np.sum(np.asarray(orientation_residual(q, q_hat)) ** 2, axis=-1)
    np.testing.assert_allclose(
        chordal, 4 * np.asarray(chordal_distance_squared(q, q_hat)), rtol=1e-12
    )


def test_geodesic_gradient_is_finite_at_zero_and_matches_differences():
    q = np.array([0.5, 0.5, -0.5, 0.5])
    grad = jax.grad(geodesic_angle_squared)(jnp.asarray(q), jnp.asarray(q))
    np.testing.assert_array_equal(grad, np.zeros(4))
    # Just inside the series branch (θ ≈ 2e-5) and just outside it (θ ≈ 2e-3).
    for angle in (2e-5, 2e-3):
        near = np.asarray(quaternion.multiply(q, quaternion.from_rotvec(jnp.array([angle, 0, 0]))))
        g = np.asarray(jax.grad(geodesic_angle_squared)(jnp.asarray(near), jnp.asarray(q)))
        h = 1e-7
        fd = [
            (geodesic_angle_squared(near + h * e, q) - geodesic_angle_squared(near - h * e, q))
            / (2 * h)
            for e in np.eye(4)
        ]
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-9)


def test_residual_is_the_body_frame_rotation_vector():
    delta = np.array([0.01, -0.02, 0.015])
    q_hat = np.asarray(quaternion.random(jax.random.key(5)))
    q = np.asarray(quaternion.multiply(q_hat, quaternion.from_rotvec(delta)))
    np.testing.assert_allclose(orientation_residual(q, q_hat, "geodesic"), delta, atol=1e-15)
    np.testing.assert_allclose(orientation_residual(q, q_hat, "chordal"), delta, rtol=1e-4)


def test_loss_weights_mask_and_omega():
    t = np.arange(4.0)
    q_hat = np.tile(IDENTITY, (4, 1))
    q = np.stack([IDENTITY, QUARTER_X, IDENTITY, QUARTER_X])
    omega = np.zeros((4, 3))
    omega[1] = [0.0, 3.0, 0.0]
    data = Observations(
        t,
        q,
        omega,
        weights=np.array([1.0, 2.0, 1.0, 1.0]),
        mask=np.array([True, True, True, False]),
    )
    # Unmasked weight 4; residual² at index 1: θ² + λ|Δω|² with λ = 0.5.
    loss = Loss("geodesic", omega_weight=0.5)
    expected = 2 * ((np.pi / 2) ** 2 + 0.5 * 9) / 4
    assert float(loss(q_hat, np.zeros((4, 3)), data)) == pytest.approx(expected, rel=1e-14)
    np.testing.assert_allclose(omega_residual([1.0, 2, 3], [0.5, 2, 1]), [0.5, 0, 2])


def test_loss_takes_numpy_and_jax_scalars_without_a_static_array_warning():
    """``(noise / omega_noise) ** 2`` from NumPy is a np.float64: it is stored as a float, so the
    Loss hashes like ``Loss(omega_weight=0.5)`` (no retrace) and equinox does not warn."""
    reference = Loss("geodesic", omega_weight=0.5)
    for weight in (np.float64(0.5), np.float32(0.5), np.array(0.5), jnp.asarray(0.5)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            loss = Loss("geodesic", omega_weight=weight)
        assert type(loss.omega_weight) is float
        assert loss == reference and hash(loss) == hash(reference)


def test_loss_rejects_unknown_kind():
    with pytest.raises(ValueError, match="orientation"):
        Loss("euclidean")
    with pytest.raises(ValueError, match="omega_weight"):
        Loss(omega_weight=-1.0)
    with pytest.raises(ValueError, match="chordal"):
        orientation_residual(IDENTITY, IDENTITY, "cosine")


def _good(n=5):
    t = np.linspace(0, 1, n)
    q = np.tile(QUARTER_X, (n, 1))
    return t, q


@pytest.mark.parametrize(
    ("mutate", "problem"),
    [
        (lambda t, q: (t, q.__setitem__((2, 1), np.nan) or q), "q has NaN"),
        (lambda t, q: (t, q.__setitem__(3, 1.1 * q[3]) or q), "not a unit quaternion at index 3"),
        (lambda t, q: (t[[0, 2, 1, 3, 4]], q), "not sorted"),
        (lambda t, q: (np.array([0, 0.25, 0.25, 0.5, 1]), q), "duplicate time at index 1"),
        (lambda t, q: (t[:4], q), r"t must have shape \(5,\)"),
        (lambda t, q: (t, q[:, :3]), r"q must have shape \(T, 4\)"),
        (lambda t, q: (np.where(np.arange(5) == 2, np.inf, t), q), "non-finite time"),
    ],
    ids=["nan", "non-unit", "unsorted", "duplicate", "t-shape", "q-shape", "inf-time"],
)
def test_bad_observations_raise(mutate, problem):
    t, q = _good()
    t, q = mutate(t.copy(), q.copy())
    with pytest.raises(ValueError, match=problem):
        Observations(t, q)


def test_bad_omega_weights_and_mask():
    t, q = _good()
    with pytest.raises(ValueError, match=r"omega must have shape \(5, 3\)"):
        Observations(t, q, np.zeros((5, 4)))
    omega = np.zeros((5, 3))
    omega[4, 0] = np.nan
    with pytest.raises(ValueError, match="omega has NaN or infinite values at index 4"):
        Observations(t, q, omega)
    with pytest.raises(ValueError, match="negative"):
        Observations(t, q, weights=-np.ones(5))
    with pytest.raises(ValueError, match="no unmasked"):
        Observations(t, q, mask=np.zeros(5, bool))
    with pytest.raises(ValueError, match="boolean"):
        Observations(t, q, mask=np.ones(5))
    with pytest.raises(ValueError, match="at least 2"):
        Observations(t[:1], q[:1])


def test_masked_nan_observations_are_dropped_not_propagated():
    t, q = _good()
    q_nan = q.copy()
    q_nan[2] = np.nan
    mask = np.arange(5) != 2
    data = Observations(t, q_nan, mask=mask)
    np.testing.assert_array_equal(data.q[2], IDENTITY)
    assert data.weights[2] == 0
    q_hat = np.tile(IDENTITY, (5, 1))
    value = float(Loss()(q_hat, None, data))
    reference = Observations(t[mask], q[mask])
    assert value == pytest.approx(float(Loss()(q_hat[mask], None, reference)), rel=1e-15)
    assert np.isfinite(value)


def test_near_unit_quaternions_are_normalised_and_batches_broadcast_times():
    t, q = _good()
    data = Observations(t, q * (1 + 1e-5))
    np.testing.assert_allclose(np.linalg.norm(data.q, axis=-1), 1, rtol=1e-15)
    batch = Observations(t, np.stack([q, q, q], axis=1))  # time first, (T, N, 4)
    assert batch.t.shape == (5, 3) and batch.batch_shape == (3,)
    t2 = np.stack([t, t, t], axis=1)
    t2[3, 1] = t2[2, 1]
    with pytest.raises(ValueError, match="duplicate time at index 2 of body 1"):
        Observations(t2, np.stack([q, q, q], axis=1))

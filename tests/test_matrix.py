"""spinax.matrix: body axes, orthonormality, the nearest rotation, kinematics, conversions."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spinax import matrix as M
from spinax import quaternion as Q
from spinax._math import hat

N = 1000


def close(actual, desired, rtol=1e-12, atol=1e-14):
    np.testing.assert_allclose(np.asarray(actual), np.asarray(desired), rtol=rtol, atol=atol)


def polar_factor(A):
    """The orthogonal polar factor U Vᵀ from numpy's SVD: the reference for orthonormalize."""
    u, _, vt = np.linalg.svd(A)
    return u @ vt


def rotations(rng, n=N):
    q = rng.normal(size=(n, 4))
    return Rotation.from_quat(q).as_matrix()


def test_from_body_axes_columns_are_the_axes(rng):
    e = rng.normal(size=(3, N, 3))
    R = M.from_body_axes(e[0], e[1], e[2])
    for j in range(3):
        np.testing.assert_array_equal(R[:, :, j], e[j])
    # Broadcasting: one set of axes against a batch.
    assert M.from_body_axes(e[0], e[1, 0], e[2, 0]).shape == (N, 3, 3)


def test_orthonormality_error_known_values(rng):
    close(M.orthonormality_error(np.diag([1.0, 1, 2])), 3)  # RᵀR − I = diag(0, 0, 3)
    close(M.orthonormality_error(2 * np.eye(3)), 3 * np.sqrt(3))
    assert np.abs(M.orthonormality_error(rotations(rng))).max() < 4e-15  # round-off of scipy


def test_orthonormalize_is_the_polar_factor(rng):
    A = rng.normal(size=(N, 3, 3))
    A[np.linalg.det(A) < 0] *= -1
    close(M.orthonormalize(A), polar_factor(A), rtol=1e-11, atol=1e-12)
    R = M.orthonormalize(A)
    assert np.abs(M.orthonormality_error(R)).max() < 2e-15
    close(np.linalg.det(R), 1)


@pytest.mark.parametrize("condition", [1e2, 1e5, 1e8])
def test_orthonormalize_ill_conditioned(rng, condition):
    u, _, vt = np.linalg.svd(rng.normal(size=(N, 3, 3)))
    A = u * np.array([1, np.sqrt(condition), condition]) @ vt
    A[np.linalg.det(A) < 0] *= -1
    # The polar factor's condition number is ~κ: the reference itself is good to ~κ ε.
    close(M.orthonormalize(A), polar_factor(A), rtol=0, atol=condition * 1e-15)
    assert np.abs(M.orthonormality_error(M.orthonormalize(A))).max() < 2e-15


def test_orthonormalize_keeps_rotations_and_cleans_noise(rng):
    R = rotations(rng)
    close(M.orthonormalize(R), R, atol=1e-15)
    noisy = R + rng.normal(scale=1e-6, size=R.shape)
    close(M.orthonormalize(noisy), polar_factor(noisy))
    close(M.orthonormalize(1e200 * noisy), polar_factor(noisy))
    close(M.orthonormalize(1e-200 * noisy), polar_factor(noisy))


def test_kinematics_is_the_derivative_of_the_matrix(rng):
    q, omega = (
        Rotation.from_matrix(rotations(rng)).as_quat(scalar_first=True),
        rng.normal(size=(N, 3)),
    )
    R = Q.to_matrix(q)
    # d/dt to_matrix(q(t)) along q̇ = ½ q ⊗ [0, ω^B] equals R [ω^B]× and [ω^G]× R.
    _, R_dot = jax.jvp(Q.to_matrix, (q,), (Q.kinematics(q, omega),))
    close(M.kinematics(R, omega), R_dot)
    close(M.kinematics(R, omega), hat(Q.rotate(q, omega)) @ R)
    assert M.kinematics(R, omega[0]).shape == (N, 3, 3)


def test_quaternion_conversions_match_scipy(rng):
    R = rotations(rng)
    close(M.to_quaternion(R), Rotation.from_matrix(R).as_quat(canonical=True, scalar_first=True))
    close(M.from_quaternion(M.to_quaternion(R)), R)


def test_wrong_shapes_name_the_argument():
    for fn, name in [
        (lambda: M.orthonormalize(np.eye(4)), "R"),
        (lambda: M.orthonormality_error(np.zeros(3)), "R"),
        (lambda: M.to_quaternion(np.zeros((2, 3))), "R"),
        (lambda: M.from_quaternion(np.zeros(3)), "q"),
        (lambda: M.kinematics(np.eye(3), np.zeros(4)), "omega"),
        (lambda: M.kinematics(np.zeros((3, 2)), np.zeros(3)), "R"),
        (lambda: M.from_body_axes(np.zeros(3), np.zeros(2), np.zeros(3)), "e_y"),
    ]:
        with pytest.raises(ValueError, match=rf"^{name} must have shape"):
            fn()


@pytest.mark.parametrize(
    "fn", [M.orthonormalize, M.to_quaternion], ids=["orthonormalize", "to_quaternion"]
)
def test_nonpositive_determinant(rng, fn):
    good = rotations(rng, 4)
    bad = good.copy()
    bad[1] = np.diag([1.0, 1, -1])  # a reflection
    bad[2] = 0
    with pytest.raises(
        ValueError, match=r"determinant <= 0 \(not a rotation\) at batch index \(1,\), \(2,\)$"
    ):
        fn(bad)
    jitted = jax.jit(fn)
    bad_out, good_out = np.asarray(jitted(bad)), np.asarray(jitted(good))
    assert np.all(np.isnan(bad_out[1:3]))
    np.testing.assert_array_equal(bad_out[[0, 3]], good_out[[0, 3]])


def test_float32(rng):
    A = rng.normal(size=(N, 3, 3))
    A[np.linalg.det(A) < 0] *= -1
    A = A + 3 * np.eye(3)  # moderately conditioned, so float32 can reach 1e-5
    A[np.linalg.det(A) < 0] *= -1
    R = M.orthonormalize(jnp.asarray(A, dtype=jnp.float32))
    assert R.dtype == jnp.float32
    close(R, polar_factor(A), rtol=0, atol=2e-5)
    assert M.orthonormality_error(R).dtype == jnp.float32

"""The lecture's worked examples 1, 5, 6 and 7 (docs/lecture.md), with the numbers it states.

Examples 2-4 (Euler angles) are in the Euler-angle tests, example 8 with Euler's equations.
"""

import math

import jax.numpy as jnp
import numpy as np

from spinax import matrix, quaternion

S = 1 / math.sqrt(2)


def test_example_1_direction_cosines():
    # Body axes in the global frame: e_x^B = e_y^G, e_y^B = e_z^G, e_z^B = e_x^G.
    R = matrix.from_body_axes(
        jnp.array([0.0, 1, 0]), jnp.array([0.0, 0, 1]), jnp.array([1.0, 0, 0])
    )
    np.testing.assert_array_equal(R.T, [[0, 1, 0], [0, 0, 1], [1, 0, 0]])  # the lecture's R^BG
    np.testing.assert_array_equal(R @ jnp.array([0.0, 1, 0]), [0, 0, 1])
    # The same rotation as a quaternion gives the same global components.
    q = matrix.to_quaternion(R)
    np.testing.assert_allclose(quaternion.rotate(q, jnp.array([0.0, 1, 0])), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(quaternion.norm(q), 1, rtol=1e-15)


def test_example_5_rotate_90_degrees_about_y():
    q = quaternion.from_axis_angle(jnp.array([0.0, 1, 0]), jnp.pi / 2)
    np.testing.assert_allclose(q, [S, 0, S, 0], rtol=1e-15, atol=1e-16)
    np.testing.assert_allclose(quaternion.from_rotvec(jnp.array([0, jnp.pi / 2, 0])), q, atol=1e-16)
    v = quaternion.rotate(q, jnp.array([1.0, 0, 0]))
    np.testing.assert_allclose(v, [0, 0, -1], atol=1e-15)
    R = quaternion.to_matrix(q)
    np.testing.assert_allclose(R, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(R @ jnp.array([1.0, 0, 0]), [0, 0, -1], atol=1e-15)


def test_example_6_change_of_frame_180_degrees_about_x():
    q_gb = quaternion.from_axis_angle(jnp.array([1.0, 0, 0]), jnp.pi)
    np.testing.assert_allclose(q_gb, [0, 1, 0, 0], atol=1e-16)
    v_g = jnp.array([0.0, 1, 0])
    # v^B = q* v^G q, written as the rotation by the conjugate, and as R^T v^G.
    np.testing.assert_allclose(
        quaternion.rotate(quaternion.conjugate(q_gb), v_g), [0, -1, 0], atol=1e-15
    )
    np.testing.assert_allclose(quaternion.to_matrix(q_gb).T @ v_g, [0, -1, 0], atol=1e-15)
    # The lecture's intermediate product: [0, v^G] ⊗ q^GB = (0, 0, 0, −1).
    product = quaternion.multiply(jnp.array([0.0, 0, 1, 0]), jnp.array([0.0, 1, 0, 0]))
    np.testing.assert_array_equal(product, [0, 0, 0, -1])


def test_example_7_quaternion_rate():
    q = jnp.array([0, S, 0, S])
    omega = jnp.array([0.0, 0, 1])
    # The body z axis points along global x, the body x axis along global z.
    np.testing.assert_allclose(quaternion.rotate(q, jnp.array([0.0, 0, 1])), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(quaternion.rotate(q, jnp.array([1.0, 0, 0])), [0, 0, 1], atol=1e-15)
    q_dot = quaternion.kinematics(q, omega)
    np.testing.assert_allclose(q_dot, [-S / 2, 0, -S / 2, 0], rtol=1e-15, atol=1e-16)


def test_example_7_erratum_lecture_multiplies_in_the_wrong_order():
    q = jnp.array([0, S, 0, S])
    omega = jnp.array([0.0, 0, 1])
    half_omega = jnp.concatenate([jnp.zeros(1), omega / 2])
    lecture_answer = np.array([-S / 2, 0, S / 2, 0])
    # The lecture's number is [0, ½ω^B] ⊗ q, the product in the wrong order ...
    np.testing.assert_allclose(quaternion.multiply(half_omega, q), lecture_answer, atol=1e-16)
    # ... which is not the rate: spinax follows the formula q̇ = ½ q ⊗ [0, ω^B].
    assert np.abs(quaternion.kinematics(q, omega) - lecture_answer).max() > 0.7
    # Physics decides: the body spins about global x (ω^G = R ω^B), so q̇ = ½ [0, ω^G] ⊗ q,
    # and a short rotation about global x moves q along q̇ (first order in dt).
    omega_g = quaternion.rotate(q, omega)
    np.testing.assert_allclose(omega_g, [1, 0, 0], atol=1e-15)
    q_dot_global = 0.5 * quaternion.multiply(jnp.concatenate([jnp.zeros(1), omega_g]), q)
    np.testing.assert_allclose(quaternion.kinematics(q, omega), q_dot_global, atol=1e-15)
    dt = 1e-6
    stepped = quaternion.multiply(quaternion.from_rotvec(omega_g * dt), q)
    np.testing.assert_allclose((stepped - q) / dt, quaternion.kinematics(q, omega), atol=1e-6)
    assert np.abs((stepped - q) / dt - lecture_answer).max() > 0.7

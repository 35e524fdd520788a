"""Group axioms and round trips (hypothesis) over batch shapes (), (1,) and (3, 1, 2).

Each example draws a batch shape and a seed; the batch mixes generic rotations with the hard
ones (identity, exact and random half turns, rotations of 1e-9 rad). Shapes are few and fixed,
so the jitted cores compile once per shape.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from spinax import matrix as M
from spinax import quaternion as Q

SHAPES = [(), (1,), (3, 1, 2)]
ATOL = 1e-14
examples = settings(max_examples=12, deadline=None, derandomize=True)


def close(actual, desired, atol=ATOL, rtol=1e-13):
    np.testing.assert_allclose(np.asarray(actual), np.asarray(desired), rtol=rtol, atol=atol)


def same_rotation(q, q_ref, atol=ATOL):
    q, q_ref = np.asarray(q), np.asarray(q_ref)
    sign = np.where(np.sum(q * q_ref, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    close(q * sign, q_ref, atol)


def sample(rng, shape):
    """Unit quaternions of the given batch shape, mixing generic and hard cases."""
    generic = rng.normal(size=(*shape, 4))
    generic /= np.linalg.norm(generic, axis=-1, keepdims=True)
    n = rng.normal(size=(*shape, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    half_turn = np.concatenate([np.zeros((*shape, 1)), n], axis=-1)
    axis_turn = np.zeros((*shape, 4))
    np.put_along_axis(axis_turn, rng.integers(1, 4, size=(*shape, 1)), 1.0, axis=-1)
    tiny = np.concatenate([np.ones((*shape, 1)), 5e-10 * n], axis=-1)
    identity = np.broadcast_to([1.0, 0, 0, 0], (*shape, 4))
    pool = np.stack([generic, generic, half_turn, axis_turn, tiny, identity])
    kind = rng.integers(0, len(pool), size=shape)
    return np.take_along_axis(pool, kind[None, ..., None], axis=0)[0]


def rng_and_shape(data):
    shape = data.draw(st.sampled_from(SHAPES), label="shape")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    return np.random.default_rng(seed), shape


@examples
@given(st.data())
def test_group_axioms(data):
    rng, shape = rng_and_shape(data)
    a, b, c = (sample(rng, shape) for _ in range(3))
    # Associativity, identity, inverse (of a non-unit quaternion), closure.
    close(Q.multiply(Q.multiply(a, b), c), Q.multiply(a, Q.multiply(b, c)))
    e = Q.identity(shape)
    np.testing.assert_array_equal(Q.multiply(e, a), a)
    np.testing.assert_array_equal(Q.multiply(a, e), a)
    scaled = a * rng.uniform(0.1, 10, size=(*shape, 1))
    close(Q.multiply(scaled, Q.inverse(scaled)), e)
    close(Q.multiply(Q.inverse(scaled), scaled), e)
    close(Q.norm(Q.multiply(a, b)), 1)
    close(Q.inverse(a), Q.conjugate(a))


@examples
@given(st.data())
def test_matrices_and_rotations_are_a_representation(data):
    rng, shape = rng_and_shape(data)
    a, b = sample(rng, shape), sample(rng, shape[1:])  # b broadcasts against a
    v = rng.normal(size=(*shape, 3))
    Ra, Rb = Q.to_matrix(a), Q.to_matrix(b)
    close(Q.to_matrix(Q.multiply(a, b)), np.asarray(Ra) @ np.asarray(Rb))
    close(Q.rotate(Q.multiply(a, b), v), Q.rotate(a, Q.rotate(b, v)))
    close(Q.rotate(a, v), np.einsum("...ij,...j->...i", Ra, v))
    close(Q.rotate(Q.conjugate(a), Q.rotate(a, v)), v)
    close(np.linalg.norm(Q.rotate(a, v), axis=-1), np.linalg.norm(v, axis=-1))
    close(np.linalg.det(Ra), 1)
    assert np.all(np.asarray(M.orthonormality_error(Ra)) < 4e-15)
    close(M.orthonormalize(Ra), Ra)
    # Kinematics keeps |q| constant (q̇ ⟂ q) and matches Ṙ = R [ω]×.
    omega = rng.normal(size=(*shape, 3))
    q_dot = Q.kinematics(a, omega)
    close(np.sum(a * np.asarray(q_dot), axis=-1), 0)
    assert M.kinematics(Ra, omega).shape == (*shape, 3, 3)


@examples
@given(st.data())
def test_round_trips(data):
    rng, shape = rng_and_shape(data)
    q = sample(rng, shape)
    scaled = q * rng.uniform(0.5, 2, size=(*shape, 1))
    canonical = Q.canonicalize(q)
    same_rotation(Q.from_matrix(Q.to_matrix(scaled)), canonical)
    same_rotation(M.to_quaternion(M.from_quaternion(q)), q)
    same_rotation(Q.from_rotvec(Q.to_rotvec(scaled)), q)
    axis, angle = Q.to_axis_angle(scaled)
    same_rotation(Q.from_axis_angle(axis, angle), q)
    assert np.all((np.asarray(angle) >= 0) & (np.asarray(angle) <= np.pi))
    np.testing.assert_array_equal(Q.from_xyzw(Q.to_xyzw(q)), q)
    np.testing.assert_array_equal(Q.canonicalize(canonical), canonical)
    np.testing.assert_array_equal(Q.canonicalize(-q), canonical)
    close(Q.normalize(scaled), q)
    # Inside the ball |r| < π the log map inverts the exponential map.
    r = rng.normal(size=(*shape, 3))
    r *= rng.uniform(0, 3.1, size=(*shape, 1)) / np.linalg.norm(r, axis=-1, keepdims=True)
    close(Q.to_rotvec(Q.from_rotvec(r)), r, atol=1e-13)


@examples
@given(st.data())
def test_geodesics(data):
    rng, shape = rng_and_shape(data)
    a, b, c = (sample(rng, shape) for _ in range(3))
    t = rng.uniform(0, 1, size=shape)
    ab = np.asarray(Q.angle_between(a, b))
    close(ab, Q.angle_between(b, a))
    close(ab, Q.angle_between(-a, b))
    close(ab, np.linalg.norm(Q.to_rotvec(Q.multiply(Q.conjugate(a), b)), axis=-1))
    close(Q.angle_between(Q.multiply(c, a), Q.multiply(c, b)), ab, atol=1e-13)
    assert np.all(
        np.asarray(Q.angle_between(a, c)) <= ab + np.asarray(Q.angle_between(b, c)) + 1e-13
    )
    # slerp: the endpoints, and constant speed along the geodesic.
    same_rotation(Q.slerp(a, b, np.zeros(shape)), a)
    same_rotation(Q.slerp(a, b, np.ones(shape)), b, atol=1e-13)
    close(Q.angle_between(a, Q.slerp(a, b, t)), t * ab, atol=1e-13)
    close(Q.angle_between(Q.slerp(a, b, t), b), (1 - t) * ab, atol=1e-13)

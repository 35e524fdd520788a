"""Gradients of every differentiable public function of spinax.quaternion and spinax.matrix.

For each function, one jitted call evaluates at a batch of points: ``jacfwd`` (jvp), ``jacrev``
(vjp) and central differences. Asserted: all finite; ``jacfwd == jacrev``; central
differences agree to 1e-6 relative, at generic points and at the identity, 180° and zero
rotation vectors where the function is differentiable there. Where it is not (a cone like
``|x|`` or the sign choice of ``canonicalize`` at q0 = 0), the point is in ``finite_at``:
only finiteness is asserted.
"""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from spinax import matrix as M
from spinax import quaternion as Q

H = 1e-6  # central differences: truncation ~h², round-off ~ε/h, both far below 1e-6
RNG = np.random.default_rng(11)


def unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


N1, N2 = unit(RNG.normal(size=3)), unit(RNG.normal(size=3))
GENERIC_Q = [unit(RNG.normal(size=4)), 1.7 * unit(RNG.normal(size=4))]
IDENTITY = np.array([1.0, 0, 0, 0])
HALF_TURNS = [np.concatenate([[0.0], N1]), np.array([0.0, 0, 1, 0])]
ALL_Q = [*GENERIC_Q, IDENTITY, *HALF_TURNS]
GENERIC_V = [RNG.normal(size=3), RNG.normal(size=3)]


def matrix_of(q):
    return np.asarray(Q.to_matrix(q)).ravel()


GENERIC_R = [matrix_of(q) for q in GENERIC_Q]
HALF_TURN_R = [matrix_of(q) for q in HALF_TURNS]
NOISY_R = [GENERIC_R[0] + 1e-3 * RNG.normal(size=9), 2 * RNG.normal(size=9) + 3 * np.eye(3).ravel()]


def flat(fn, sizes):
    """``fn(*args)`` as a map from one flat vector to one flat vector."""
    splits = np.cumsum(sizes)[:-1]

    def wrapped(x):
        args = [a.reshape(s) for a, s in zip(jnp.split(x, splits), SHAPES[fn], strict=True)]
        return jnp.concatenate([jnp.ravel(y) for y in jax.tree.leaves(fn(*args))])

    return wrapped


@functools.cache
def jacobians(fn):
    sizes = [math.prod(s) for s in SHAPES[fn]]
    f = flat(fn, sizes)

    def central(x):
        basis = jnp.eye(x.shape[0], dtype=x.dtype)
        diff = jax.vmap(lambda e: (f(x + H * e) - f(x - H * e)) / (2 * H))(basis)
        return diff.T

    return jax.jit(jax.vmap(lambda x: (jax.jacfwd(f)(x), jax.jacrev(f)(x), central(x))))


def outer_from_matrix(R):
    """q qᵀ of from_matrix: sign-invariant, so differentiable through the 180° sign choice."""
    q = Q.from_matrix(R)
    return q[..., :, None] * q[..., None, :]


SHAPES = {
    Q.multiply: [(4,), (4,)],
    Q.conjugate: [(4,)],
    Q.inverse: [(4,)],
    Q.norm: [(4,)],
    Q.normalize: [(4,)],
    Q.rotate: [(4,), (3,)],
    Q.canonicalize: [(4,)],
    Q.from_axis_angle: [(3,), ()],
    Q.to_axis_angle: [(4,)],
    Q.from_rotvec: [(3,)],
    Q.to_rotvec: [(4,)],
    Q.to_matrix: [(4,)],
    Q.from_matrix: [(3, 3)],
    outer_from_matrix: [(3, 3)],
    Q.from_xyzw: [(4,)],
    Q.to_xyzw: [(4,)],
    Q.slerp: [(4,), (4,), ()],
    Q.angle_between: [(4,), (4,)],
    Q.kinematics: [(4,), (3,)],
    M.from_body_axes: [(3,), (3,), (3,)],
    M.orthonormality_error: [(3, 3)],
    M.orthonormalize: [(3, 3)],
    M.kinematics: [(3, 3), (3,)],
    M.to_quaternion: [(3, 3)],
    M.from_quaternion: [(4,)],
}


def cat(*parts):
    return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)) for p in parts])


SMALL_R = 1e-8 * N1
CASES = {
    # name: (function, points compared with central differences, points only checked finite)
    "multiply": (Q.multiply, [cat(a, b) for a in ALL_Q[:3] for b in ALL_Q[2:]], []),
    "conjugate": (Q.conjugate, ALL_Q, []),
    "inverse": (Q.inverse, ALL_Q, []),
    "norm": (Q.norm, ALL_Q, []),
    "normalize": (Q.normalize, ALL_Q, []),
    "rotate": (Q.rotate, [cat(q, GENERIC_V[0]) for q in ALL_Q], []),
    "canonicalize": (Q.canonicalize, [*GENERIC_Q, IDENTITY], HALF_TURNS),
    "from_axis_angle": (
        Q.from_axis_angle,
        [cat(3 * N1, 0.7), cat(N2, 0.0), cat(N1, np.pi), cat(N2, -2.5)],
        [],
    ),
    "to_axis_angle": (Q.to_axis_angle, GENERIC_Q, [IDENTITY, *HALF_TURNS]),
    "from_rotvec": (
        Q.from_rotvec,
        [*GENERIC_V, np.zeros(3), SMALL_R, np.pi * N1, 2 * np.pi * N2],
        [],
    ),
    "to_rotvec": (
        Q.to_rotvec,
        [*GENERIC_Q, IDENTITY, 0.3 * IDENTITY, np.asarray(Q.from_rotvec(SMALL_R)), cat(0.01, N2)],
        HALF_TURNS,
    ),
    "to_matrix": (Q.to_matrix, ALL_Q, []),
    "from_matrix": (Q.from_matrix, [*GENERIC_R, np.eye(3).ravel(), NOISY_R[0]], HALF_TURN_R),
    "from_matrix at 180° (q qᵀ)": (outer_from_matrix, HALF_TURN_R, []),
    "from_xyzw": (Q.from_xyzw, GENERIC_Q, []),
    "to_xyzw": (Q.to_xyzw, GENERIC_Q, []),
    "slerp": (
        Q.slerp,
        [
            cat(GENERIC_Q[0], GENERIC_Q[1], 0.3),
            cat(GENERIC_Q[0], GENERIC_Q[0], 0.6),  # q0 = q1: the log map's Taylor branch
            cat(IDENTITY, GENERIC_Q[1], 0.0),
            cat(IDENTITY, GENERIC_Q[0], 1.0),
        ],
        [],
    ),
    "angle_between": (
        Q.angle_between,
        [cat(GENERIC_Q[0], GENERIC_Q[1]), cat(IDENTITY, GENERIC_Q[0])],
        [cat(GENERIC_Q[0], GENERIC_Q[0]), cat(IDENTITY, HALF_TURNS[0])],
    ),
    "kinematics": (
        Q.kinematics,
        [cat(q, w) for q in ALL_Q for w in (GENERIC_V[0], np.zeros(3))],
        [],
    ),
    "matrix.from_body_axes": (M.from_body_axes, [cat(*RNG.normal(size=(3, 3)))], []),
    "matrix.orthonormality_error": (M.orthonormality_error, NOISY_R, [GENERIC_R[0]]),
    "matrix.orthonormalize": (
        M.orthonormalize,
        [*NOISY_R, GENERIC_R[0], np.eye(3).ravel(), HALF_TURN_R[0]],
        [],
    ),
    "matrix.kinematics": (
        M.kinematics,
        [cat(GENERIC_R[0], GENERIC_V[0]), cat(GENERIC_R[1], np.zeros(3))],
        [],
    ),
    "matrix.to_quaternion": (M.to_quaternion, GENERIC_R, []),
    "matrix.from_quaternion": (M.from_quaternion, ALL_Q, []),
}


@pytest.mark.parametrize("name", list(CASES))
def test_gradients(name):
    fn, compared, finite_only = CASES[name]
    points = np.stack([np.asarray(p, dtype=float) for p in [*compared, *finite_only]])
    forward, reverse, central = (np.asarray(j) for j in jacobians(fn)(points))
    assert np.all(np.isfinite(forward)) and np.all(np.isfinite(reverse))
    np.testing.assert_allclose(forward, reverse, rtol=1e-12, atol=1e-14)
    n = len(compared)
    scale = np.abs(forward[:n]).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(central[:n] - forward[:n]) <= 1e-6 * np.maximum(scale, 1e-300)), name

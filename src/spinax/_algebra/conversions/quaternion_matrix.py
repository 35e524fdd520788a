"""A quaternion's rotation matrix and back (Shepperd's method): ``R = R^GB``, ``v^G = R v^B``.

Behind ``spinax.quaternion.to_matrix``/``from_matrix`` and ``spinax.matrix.from_quaternion``/
``to_quaternion``; conventions and error policy in :mod:`spinax.quaternion`.
"""

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..._math import det3, unit_and_norm
from ..._shapes import check_last_axis, check_square, reject
from ..base.quaternion import canonicalize, normalize_core


def to_matrix(q: Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch 3 3"]:
    """Rotation matrix ``R = R^GB`` (``v^G = R v^B``); columns are the body axes in G.

    ``q`` is normalised first, so ``R`` is orthonormal for any nonzero scale of ``q``; a zero
    ``q`` is an error.
    """
    return reject(*_to_matrix(check_last_axis(q, 4, "q")), "q is a zero quaternion")


@jax.jit
def _to_matrix(q: Array) -> tuple[Array, Array]:
    q, zero = normalize_core(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2), zero


def from_matrix(R: Float[ArrayLike, "*batch 3 3"]) -> Float[Array, "*batch 4"]:
    """Canonical unit quaternion of a rotation matrix ``R = R^GB``.

    Shepperd's method as Markley states it (S. W. Shepperd, J. Guidance Control 1 (1978) 223;
    F. L. Markley, J. Guidance Control Dyn. 31 (2008) 440): each column of

        [[1+tr,     R32−R23,     R13−R31,     R21−R12   ],
         [R32−R23,  1+2R11−tr,   R12+R21,     R13+R31   ],
         [R13−R31,  R12+R21,     1+2R22−tr,   R23+R32   ],
         [R21−R12,  R13+R31,     R23+R32,     1+2R33−tr ]]

    is ``4 q_i q``; the column with the largest diagonal (``|q_i| ≥ ½``) is normalised. The
    choice is a one-hot selection, so ``vmap`` and gradients see no branches, and the unchosen
    columns are polynomials (always finite). Noisy matrices (a few ulp off orthonormal, trace
    slightly above 3, near 180°) give a unit quaternion to round-off. The sign follows
    ``canonicalize``. A matrix with determinant <= 0 is an error.
    """
    q, bad = _from_matrix(check_square(R, 3, "R"))
    return reject(q, bad, "R has determinant <= 0 (not a rotation)")


@jax.jit
def _from_matrix(R: Array) -> tuple[Array, Array]:
    r = [[R[..., i, j] for j in range(3)] for i in range(3)]
    trace = r[0][0] + r[1][1] + r[2][2]
    k = [
        [1 + trace, r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]],
        [r[2][1] - r[1][2], 1 + 2 * r[0][0] - trace, r[0][1] + r[1][0], r[0][2] + r[2][0]],
        [r[0][2] - r[2][0], r[0][1] + r[1][0], 1 + 2 * r[1][1] - trace, r[1][2] + r[2][1]],
        [r[1][0] - r[0][1], r[0][2] + r[2][0], r[1][2] + r[2][1], 1 + 2 * r[2][2] - trace],
    ]
    k = jnp.stack([jnp.stack(row, axis=-1) for row in k], axis=-2)
    diagonal = jnp.diagonal(k, axis1=-2, axis2=-1)
    choice = jax.nn.one_hot(jnp.argmax(diagonal, axis=-1), 4, dtype=R.dtype)
    return canonicalize(unit_and_norm(jnp.sum(choice[..., None] * k, axis=-2))[0]), det3(R) <= 0

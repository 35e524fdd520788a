"""Unit quaternions: scalar first, Hamilton product, body → global.

Conventions: ``q = (q0, q1, q2, q3) = (cos θ/2, n sin θ/2)``, Hamilton product
(``ij = k``), and ``q = q^GB`` takes body components to global ones, ``[0, v^G] = q [0, v^B] q*``.
``q`` and ``−q`` are the same rotation; ``canonicalize`` picks one. Every function works on the
last axis and broadcasts over leading axes; float32 and float64 both work.

Products (``multiply``, ``conjugate``, ``rotate``, ``kinematics``) are the plain algebra and
assume unit quaternions where a rotation is meant. Conversions (``normalize``, ``inverse``,
``to_matrix``, ``to_axis_angle``, ``to_rotvec``, ``slerp``, ``angle_between``) accept any
nonzero scale: they first divide (exactly) by a power of two near ``max |q_i|``, so quaternions
of size 1e±200 (float64) or 1e±20 (float32) neither overflow nor underflow.

Errors: a wrong shape raises ``ValueError`` at trace time naming the argument. A zero quaternion
given to a conversion (a zero axis to ``from_axis_angle``, a matrix with determinant <= 0 to
``from_matrix``) raises ``ValueError`` naming the problem and the batch indices when the values
are concrete; under ``jit``/``vmap``/``grad`` the offending batch elements become NaN and the
others are unchanged, bit for bit. Each such function is a jitted core returning the value and
a mask of bad elements, and a thin wrapper that checks the mask when it is concrete; the other
functions are jitted whole, so eager calls compile once per shape and dtype.
"""

from .._algebra.base.quaternion import angle_between as angle_between
from .._algebra.base.quaternion import canonicalize as canonicalize
from .._algebra.base.quaternion import conjugate as conjugate
from .._algebra.base.quaternion import from_axis_angle as from_axis_angle
from .._algebra.base.quaternion import from_rotvec as from_rotvec
from .._algebra.base.quaternion import from_xyzw as from_xyzw
from .._algebra.base.quaternion import identity as identity
from .._algebra.base.quaternion import inverse as inverse
from .._algebra.base.quaternion import kinematics as kinematics
from .._algebra.base.quaternion import multiply as multiply
from .._algebra.base.quaternion import norm as norm
from .._algebra.base.quaternion import normalize as normalize
from .._algebra.base.quaternion import random as random
from .._algebra.base.quaternion import rotate as rotate
from .._algebra.base.quaternion import slerp as slerp
from .._algebra.base.quaternion import to_axis_angle as to_axis_angle
from .._algebra.base.quaternion import to_rotvec as to_rotvec
from .._algebra.base.quaternion import to_xyzw as to_xyzw
from .._algebra.conversions.mrp import from_mrp as from_mrp
from .._algebra.conversions.mrp import to_mrp as to_mrp
from .._algebra.conversions.quaternion_matrix import from_matrix as from_matrix
from .._algebra.conversions.quaternion_matrix import to_matrix as to_matrix
from .._algebra.derived.align_vectors import align_vectors as align_vectors
from .._algebra.derived.mean import mean as mean

__all__ = [
    "align_vectors",
    "angle_between",
    "canonicalize",
    "conjugate",
    "from_axis_angle",
    "from_matrix",
    "from_mrp",
    "from_rotvec",
    "from_xyzw",
    "identity",
    "inverse",
    "kinematics",
    "mean",
    "multiply",
    "norm",
    "normalize",
    "random",
    "rotate",
    "slerp",
    "to_axis_angle",
    "to_matrix",
    "to_mrp",
    "to_rotvec",
    "to_xyzw",
]

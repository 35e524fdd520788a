"""Rotation matrices and direction cosines: ``R = R^GB``, body → global, ``v^G = R v^B``.

The columns of ``R`` are the body axes written in the global frame; the lecture's
direction-cosine matrix ``R^BG`` (rows are the body axes) is ``R.T``. Every function works on the
last two axes and broadcasts over leading axes; float32 and float64 both work.

Errors: a wrong shape raises ``ValueError`` at trace time naming the argument. A matrix with
determinant <= 0 given to ``to_quaternion`` or ``orthonormalize`` raises ``ValueError`` naming
the problem and the batch indices when the values are concrete; under ``jit``/``vmap``/``grad``
the offending batch elements become NaN and the others are unchanged.
"""

from ._algebra.conversions.matrix import from_body_axes as from_body_axes
from ._algebra.conversions.matrix import from_quaternion as from_quaternion
from ._algebra.conversions.matrix import kinematics as kinematics
from ._algebra.conversions.matrix import orthonormality_error as orthonormality_error
from ._algebra.conversions.matrix import orthonormalize as orthonormalize
from ._algebra.conversions.matrix import to_quaternion as to_quaternion

__all__ = [
    "from_body_axes",
    "from_quaternion",
    "kinematics",
    "orthonormality_error",
    "orthonormalize",
    "to_quaternion",
]

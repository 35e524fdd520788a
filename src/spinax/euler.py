"""Euler angles: all 12 axis sequences, intrinsic (``"XYZ"``) and extrinsic (``"xyz"``).

The lecture's ``"1-2-3"`` (or ``"123"``) is scipy's intrinsic ``"XYZ"``: ``R^GB = R_x(η) R_y(ξ)
R_z(λ)``, and the lecture's frame transformation ``R^30 = R^32 R^21 R^10`` is ``R^GB`` transposed.
Angles are in radians, ``(..., 3)`` in the order the sequence is written; every function
broadcasts over leading axes, works in float32 and float64 and under ``jit``, ``vmap`` and
``grad``. ``seq`` is a Python string resolved at trace time (pass it as a static argument to
``jax.jit``); an unknown string is a ``ValueError`` naming it.
"""

from ._algebra.conversions.euler.conversions import from_matrix as from_matrix
from ._algebra.conversions.euler.conversions import from_quaternion as from_quaternion
from ._algebra.conversions.euler.conversions import to_matrix as to_matrix
from ._algebra.conversions.euler.conversions import to_quaternion as to_quaternion
from ._algebra.conversions.euler.davenport import from_davenport as from_davenport
from ._algebra.conversions.euler.davenport import to_davenport as to_davenport
from ._algebra.conversions.euler.rates import GIMBAL_LOCK_TOL as GIMBAL_LOCK_TOL
from ._algebra.conversions.euler.rates import gimbal_lock as gimbal_lock
from ._algebra.conversions.euler.rates import gimbal_lock_distance as gimbal_lock_distance
from ._algebra.conversions.euler.rates import omega_to_rates as omega_to_rates
from ._algebra.conversions.euler.rates import rates_to_omega as rates_to_omega
from ._algebra.conversions.euler.sequences import SEQUENCES as SEQUENCES

__all__ = [
    "GIMBAL_LOCK_TOL",
    "SEQUENCES",
    "from_davenport",
    "from_matrix",
    "from_quaternion",
    "gimbal_lock",
    "gimbal_lock_distance",
    "omega_to_rates",
    "rates_to_omega",
    "to_davenport",
    "to_matrix",
    "to_quaternion",
]

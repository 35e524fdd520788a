"""The gradient battery's algebra cases: ``Rotation``'s methods and the quaternion, matrix and
Euler-angle conversions, at ordinary rotations, the identity and half turns.

References are independent of spinax: scipy's ``Rotation`` (NumPy) for the methods, and the
identity map for round trips (``to_rotvec(from_rotvec(r)) = r`` inside the ball |r| < π).
"""

import numpy as np
from scipy.spatial.transform import Rotation as ScipyRotation

from .. import euler, matrix, quaternion
from .._algebra.rotation import Rotation
from ._gradient_check import TRANSFORMS, Case, Point

_V = np.array([0.3, -1.1, 0.7])
_R2 = (0.4, 0.3, -0.8)
ROTVEC_POINTS = (
    Point("ordinary", (0.4, -0.9, 1.2), ()),
    Point("identity", (0.0, 0.0, 0.0), ()),
    Point("half turn about x", (np.pi, 0.0, 0.0), ()),
    Point("half turn, tilted axis", tuple(np.pi * np.array([0.48, 0.6, 0.64])), ()),
)
INSIDE_POINTS = (
    Point("ordinary", (0.4, -0.9, 1.2), ()),
    Point("identity", (0.0, 0.0, 0.0), ()),
    Point("1e-9 inside a half turn", ((np.pi - 1e-9), 0.0, 0.0), ()),
)
EULER_POINTS = (
    Point("ordinary", (0.4, -0.9, 1.2), ()),
    Point("zero angles", (0.0, 0.0, 0.0), ()),
    Point("half turns", (np.pi - 1e-9, 0.3, -0.2), ()),
)


def _no_time(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return values, np.zeros_like(values)


def _scipy(fn):
    """A reference from scipy's Rotation on NumPy rows."""
    return lambda X, aux, t1: _no_time(np.stack([fn(x) for x in X]))


def _algebra_case(path, fn, reference, points, transforms=TRANSFORMS) -> Case:
    return Case(
        path,
        "rotation vector" if "rotvec" in path else "angles",
        lambda X, aux, t1: fn(X),
        reference,
        points,
        transforms,
    )


def _identity(X, aux, t1):
    return _no_time(np.asarray(X))


CASES = [
    _algebra_case(
        "Rotation.from_rotvec(r).apply(v)",
        lambda r: Rotation.from_rotvec(r).apply(_V),
        _scipy(lambda r: ScipyRotation.from_rotvec(r).apply(_V)),
        ROTVEC_POINTS,
    ),
    _algebra_case(
        "Rotation.from_rotvec(r).as_matrix()",
        lambda r: Rotation.from_rotvec(r).as_matrix().reshape(*r.shape[:-1], 9),
        _scipy(lambda r: ScipyRotation.from_rotvec(r).as_matrix().ravel()),
        ROTVEC_POINTS,
        ("jit(grad)", "vmap(grad)"),
    ),
    _algebra_case(
        "(Rotation.from_rotvec(r) * r2).inv().as_euler('XYZ')",
        lambda r: (
            (Rotation.from_rotvec(r) * Rotation.from_rotvec(np.array(_R2))).inv().as_euler("XYZ")
        ),
        _scipy(
            lambda r: (
                (ScipyRotation.from_rotvec(r) * ScipyRotation.from_rotvec(_R2))
                .inv()
                .as_euler("XYZ")
            )
        ),
        ROTVEC_POINTS[:2],
        ("jit(grad)", "jacfwd"),
    ),
    _algebra_case(
        "Rotation.from_euler('zyz', a).as_rotvec()",
        lambda a: Rotation.from_euler("zyz", a).as_rotvec(),
        _scipy(lambda a: ScipyRotation.from_euler("zyz", a).as_rotvec()),
        EULER_POINTS[:1],
        ("jit(grad)",),
    ),
    _algebra_case(
        "quaternion.to_rotvec(quaternion.from_rotvec(r))",
        lambda r: quaternion.to_rotvec(quaternion.from_rotvec(r)),
        _identity,
        INSIDE_POINTS,
    ),
    _algebra_case(
        "matrix.to_quaternion(matrix.from_quaternion(q(r))) · sign",
        lambda r: quaternion.to_rotvec(
            matrix.to_quaternion(matrix.from_quaternion(quaternion.from_rotvec(r)))
        ),
        _identity,
        INSIDE_POINTS,
        ("jit(grad)", "jacfwd"),
    ),
    _algebra_case(
        "euler.from_quaternion(euler.to_quaternion(a, 'XYZ'), 'XYZ')",
        lambda a: euler.from_quaternion(euler.to_quaternion(a, "XYZ"), "XYZ"),
        _identity,
        EULER_POINTS[:2],
    ),
    _algebra_case(
        "euler.from_matrix(euler.to_matrix(a, 'zxz'), 'zxz')",
        lambda a: euler.from_matrix(euler.to_matrix(a, "zxz"), "zxz"),
        _identity,
        (Point("ordinary", (0.4, 0.9, 1.2), ()),),
        ("jit(grad)", "jacfwd"),
    ),
]

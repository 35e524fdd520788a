"""Euler's rotational equations in the body frame."""

from jaxtyping import Array, ArrayLike, Float

from .._math import cross
from .._shapes import check_last_axis
from ._inertia import AbstractInertia


def euler_equations(
    inertia: AbstractInertia,
    omega: Float[ArrayLike, "*batch 3"],
    torque: Float[ArrayLike, "*batch 3"],
) -> Float[Array, "*batch 3"]:
    """Angular acceleration ``ω̇^B = I⁻¹ (T^B − ω^B × I ω^B)``, everything in the body frame.

    For principal moments this is the component form of Euler (1765), e.g.
    ``ω̇_x = [T_x + ω_y ω_z (I_yy − I_zz)] / I_xx`` and cyclic (docs/lecture.md, example 8).

    Args:
        inertia: the body-frame inertia model.
        omega: body-frame angular velocity, ``(*batch, 3)``.
        torque: body-frame torque, ``(*batch, 3)``.
    """
    omega = check_last_axis(omega, 3, "omega")
    torque = check_last_axis(torque, 3, "torque")
    return inertia.solve(torque - cross(omega, inertia.apply(omega)))

"""The rigid-body vector field: Euler's equations plus quaternion kinematics."""

from typing import Any

from jaxtyping import ArrayLike, Real

from .. import quaternion
from ..models import RigidBody, State


def vector_field(t: Real[ArrayLike, ""], state: State, body: RigidBody, args: Any = None) -> State:
    """Time derivative of the state, ``State(q̇, ω̇)``.

    ``q̇ = ½ q ⊗ [0, ω^B]`` and ``ω̇^B = I⁻¹ (T^B − ω^B × I ω^B)`` with ``T^B`` from
    ``body.torque_on(t, state, args)``. Shapes follow ``state``.
    """
    return State(quaternion.kinematics(state.q, state.omega), body.omega_dot(t, state, args))

"""State representations for ``spinax.integrate``: quaternion, rotation matrix, Euler angles.

Each representation encodes a ``spinax.State`` as the ODE state it integrates, gives the diffrax
term of the rigid-body equations in that form, and decodes back to a ``State`` for saving. The
torque is always evaluated on the decoded ``State``, so every torque law works in every form.
"""

import abc
from typing import Any

import diffrax as dfx
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import euler, matrix, quaternion
from ..dynamics import RigidBodyTerm
from ..models import ComponentState, RigidBody, State


class MatrixState(eqx.Module):
    """Rotation matrix ``R = R^GB`` ``(*batch, 3, 3)`` and body-frame ``ω`` ``(*batch, 3)``."""

    R: Float[Array, "*batch 3 3"]
    omega: Float[Array, "*batch 3"]

    def projected(self) -> "MatrixState":
        """The nearest rotation (orthogonal polar factor, ``spinax.matrix.orthonormalize``)."""
        return MatrixState(matrix.orthonormalize(self.R), self.omega)


class EulerState(eqx.Module):
    """Euler angles ``(*batch, 3)`` of one sequence and body-frame ``ω`` ``(*batch, 3)``."""

    angles: Float[Array, "*batch 3"]
    omega: Float[Array, "*batch 3"]


class AbstractRepresentation(eqx.Module):
    """How ``integrate`` writes the orientation while it steps."""

    @abc.abstractmethod
    def encode(self, state: State) -> Any:
        """The ODE state for a ``State``."""

    @abc.abstractmethod
    def decode(self, y: Any) -> State:
        """The ``State`` of an ODE state."""

    @abc.abstractmethod
    def term(self, body: RigidBody) -> dfx.ODETerm:
        """The rigid-body equations in this representation."""


class QuaternionRepresentation(AbstractRepresentation):
    """``State(q, ω)`` as a ``ComponentState`` (structure of arrays), stepped with
    ``RigidBodyTerm``: the layout every spinax solver steps."""

    def encode(self, state):
        return ComponentState.from_state(state)

    def decode(self, y):
        return y.to_state()

    def term(self, body):
        return RigidBodyTerm(body)


class _RepresentationTerm(dfx.ODETerm):
    """An ODE term for a non-quaternion representation: its ``vf`` is ``representation.rates``."""

    body: RigidBody
    representation: AbstractRepresentation

    def __init__(self, body: RigidBody, representation: AbstractRepresentation):
        self.body = body
        self.representation = representation
        self.vector_field = representation.rates

    def vf(self, t, y, args):
        return self.representation.rates(t, y, self.body, args)


class MatrixRepresentation(AbstractRepresentation):
    """``MatrixState(R, ω)`` with ``Ṙ = R [ω^B]×`` and Euler's equations.

    The nine entries of ``R`` drift off the rotation group at the rate of the solver's local
    error; wrap the solver in ``spinax.Renormalise`` to re-orthonormalise after every step.
    """

    def encode(self, state):
        return MatrixState(quaternion.to_matrix(state.q), state.omega)

    def decode(self, y):
        return State(matrix.to_quaternion(y.R), y.omega)

    def rates(self, t, y, body, args):
        omega_dot = body.omega_dot(t, self.decode(y), args)
        return MatrixState(matrix.kinematics(y.R, y.omega), omega_dot)

    def term(self, body):
        return _RepresentationTerm(body, self)


class EulerRepresentation(AbstractRepresentation):
    """``EulerState(angles, ω)`` with ``θ̇ = E(θ)⁻¹ ω^B`` (``spinax.euler.omega_to_rates``).

    Singular by design at gimbal lock (middle angle ±90° for Tait-Bryan sequences, 0 or 180° for
    proper Euler sequences): the rates blow up there and the run loses accuracy or fails.

    Attributes:
        seq: one of the 24 conventions, e.g. ``"XYZ"`` (intrinsic) or ``"zyx"`` (extrinsic).
    """

    seq: str = eqx.field(static=True)

    def __check_init__(self):
        euler.to_quaternion(jnp.zeros(3), self.seq)  # an unknown sequence is a ValueError

    def encode(self, state):
        return EulerState(euler.from_quaternion(state.q, self.seq), state.omega)

    def decode(self, y):
        return State(euler.to_quaternion(y.angles, self.seq), y.omega)

    def rates(self, t, y, body, args):
        omega_dot = body.omega_dot(t, self.decode(y), args)
        return EulerState(euler.omega_to_rates(y.angles, y.omega, self.seq), omega_dot)

    def term(self, body):
        return _RepresentationTerm(body, self)


def parse_representation(name: str) -> AbstractRepresentation:
    """``"quaternion"``, ``"matrix"`` or ``"euler:SEQ"`` (any of the 24 sequences)."""
    if not isinstance(name, str):
        raise ValueError(f"representation must be a string; got {name!r}")
    if name == "quaternion":
        return QuaternionRepresentation()
    if name == "matrix":
        return MatrixRepresentation()
    if name.startswith("euler:"):
        return EulerRepresentation(name.removeprefix("euler:"))
    raise ValueError(
        f"unknown representation {name!r}: use 'quaternion', 'matrix' or 'euler:SEQ' "
        "(e.g. 'euler:XYZ')"
    )

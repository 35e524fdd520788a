"""The gradient battery's scenes as flat parameter vectors, for spinax and for the reference.

A scene kind names an inertia model and a torque law; a point is one body's parameter vector
``x = (inertia, torque, ω0, δ)``, with ``q0 = q_base ⊗ Exp(δ)`` (a tangent perturbation of a
fixed base orientation, so that q0's derivative is taken along the sphere of unit
quaternions). The same ``x`` builds spinax's ``RigidBody`` and ``State`` (``spinax_scene``) and
the reference's plain arrays (``physical``); rows of a batch are bodies.
"""

from typing import NamedTuple

import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import quaternion
from ..models import (
    BodyTorque,
    Gravity,
    InertiaTensor,
    NoTorque,
    PrincipalMoments,
    ProportionalDamping,
    RigidBody,
    Sphere,
    State,
    SymmetricTop,
)
from ._reference_flow import Physical, hamilton

INERTIA_SIZE = {"moments": 3, "sphere": 1, "top": 2, "tensor": 6}
TORQUE_SIZE = {"free": 0, "body": 3, "damped": 1, "gravity": 4}


class Kind(NamedTuple):
    """An inertia model (``"moments"``, ``"sphere"``, ``"top"``, ``"tensor"``) and a torque law
    (``"free"``, ``"body"``, ``"damped"``, ``"gravity"``)."""

    inertia: str
    torque: str

    @property
    def size(self) -> int:
        """The length of a point: inertia, torque, ω0 (3) and δ (3)."""
        return INERTIA_SIZE[self.inertia] + TORQUE_SIZE[self.torque] + 6

    def split(self, x: Float[Array, "*batch P"]) -> tuple[Array, Array, Array, Array]:
        """``(inertia, torque, ω0, δ)`` parts of ``x``."""
        a = INERTIA_SIZE[self.inertia]
        b = a + TORQUE_SIZE[self.torque]
        return x[..., :a], x[..., a:b], x[..., b : b + 3], x[..., b + 3 : b + 6]


def symmetric(entries: Float[Array, "*batch 6"]) -> Float[Array, "*batch 3 3"]:
    """``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` as a symmetric tensor."""
    xx, yy, zz, xy, xz, yz = jnp.moveaxis(entries, -1, 0)
    rows = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)


def _tensor(kind: Kind, inertia: Array) -> Array:
    if kind.inertia == "tensor":
        return symmetric(inertia)
    if kind.inertia == "sphere":
        diagonal = jnp.concatenate([inertia[..., :1]] * 3, axis=-1)
    elif kind.inertia == "top":
        diagonal = jnp.stack([inertia[..., 0], inertia[..., 0], inertia[..., 1]], axis=-1)
    else:
        diagonal = inertia
    return jnp.einsum("...i,ij->...ij", diagonal, jnp.eye(3, dtype=inertia.dtype))


def _rotvec_quaternion(delta: Array) -> Array:
    """``Exp(δ)`` written out for the reference, which is never differentiated: a plain
    ``where`` guards δ = 0."""
    angle = jnp.sqrt(jnp.sum(delta * delta, axis=-1, keepdims=True))
    half = angle / 2
    scale = jnp.where(angle > 0, jnp.sin(half) / jnp.where(angle > 0, angle, 1), 0.5)
    return jnp.concatenate([jnp.cos(half), scale * delta], axis=-1)


def physical(kind: Kind, x: Array, q_base: Array) -> Physical:
    """The reference's parameters of the bodies ``x (*batch, P)`` with base orientations
    ``q_base (*batch, 4)``."""
    inertia, torque, omega0, delta = kind.split(x)
    zero3 = jnp.zeros_like(omega0)
    zero = zero3[..., 0]
    body_torque, gamma, mass, offset = zero3, zero, zero, zero3
    if kind.torque == "body":
        body_torque = torque
    elif kind.torque == "damped":
        gamma = torque[..., 0]
    elif kind.torque == "gravity":
        mass, offset = torque[..., 0], torque[..., 1:]
    q0 = hamilton(q_base, _rotvec_quaternion(delta))
    return Physical(_tensor(kind, inertia), body_torque, gamma, mass, offset, q0, omega0)


def spinax_scene(kind: Kind, x: Array, q_base: Array) -> tuple[RigidBody, State]:
    """spinax's ``RigidBody`` and ``State`` for the bodies ``x (*batch, P)``."""
    inertia, torque, omega0, delta = kind.split(x)
    if kind.inertia == "sphere":
        model = Sphere(inertia[..., 0])
    elif kind.inertia == "top":
        model = SymmetricTop(inertia[..., 0], inertia[..., 1])
    elif kind.inertia == "moments":
        model = PrincipalMoments(inertia)
    else:
        model = InertiaTensor(symmetric(inertia))
    if kind.torque == "body":
        law = BodyTorque(torque)
    elif kind.torque == "damped":
        law = ProportionalDamping(torque[..., 0])
    elif kind.torque == "gravity":
        law = Gravity(torque[..., 0], torque[..., 1:])
    else:
        law = NoTorque()
    q0 = quaternion.multiply(q_base, quaternion.from_rotvec(delta))
    return RigidBody(model, law), State(q0, omega0)

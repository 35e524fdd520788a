"""A stiff/non-stiff split of the rigid-body equations for diffrax's IMEX solvers (KenCarp)."""

import diffrax as dfx
import jax.numpy as jnp

from ..models import AbstractTorque, Damping, NoTorque, ProportionalDamping, RigidBody, State
from ..models._torque import TorqueSum
from ._term import RigidBodyTerm


class DampingTerm(dfx.ODETerm):
    """The linear damping part alone: ``q̇ = 0``, ``ω̇ = I⁻¹ T_damping(ω)``.

    Attributes:
        body: the inertia and the damping laws only.
    """

    body: RigidBody

    def __init__(self, body: RigidBody):
        self.body = body
        self.vector_field = _damping_field

    def vf(self, t, y, args):
        return _damping_field(t, y, self.body, args)


def _damping_field(t, y: State, body: RigidBody, args) -> State:
    omega_dot = body.inertia.solve(body.torque_on(t, y, args))
    return State(jnp.zeros_like(y.q), omega_dot)


def _sum(torques: list[AbstractTorque]) -> AbstractTorque:
    if not torques:
        return NoTorque()
    return torques[0] if len(torques) == 1 else TorqueSum(tuple(torques))


def imex_terms(body: RigidBody) -> dfx.MultiTerm:
    """``MultiTerm(explicit, implicit)`` for ``KenCarp3/4/5``: linear damping is the stiff part.

    The explicit term is ``RigidBodyTerm`` of the body without its ``Damping`` and
    ``ProportionalDamping`` laws (gyroscopic, kinematic and all other torques); the implicit
    term is ``DampingTerm`` of those laws, linear in ``ω``, so large damping rates ``c/I`` do
    not limit the step (Kennedy & Carpenter, Appl. Numer. Math. 44 (2003) 139).
    """
    torques = body.torque.torques if isinstance(body.torque, TorqueSum) else (body.torque,)
    stiff = [t for t in torques if isinstance(t, Damping | ProportionalDamping)]
    rest = [t for t in torques if not isinstance(t, Damping | ProportionalDamping)]
    explicit = RigidBodyTerm(RigidBody(body.inertia, _sum(rest)))
    return dfx.MultiTerm(explicit, DampingTerm(RigidBody(body.inertia, _sum(stiff))))

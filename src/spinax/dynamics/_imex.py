"""A stiff/non-stiff split of the rigid-body equations for diffrax's IMEX solvers (KenCarp)."""

import diffrax as dfx
import jax.numpy as jnp

from ..models import ComponentBody, ComponentState, RigidBody, split_damping
from ._term import RigidBodyTerm


class DampingTerm(dfx.ODETerm):
    """The linear damping part alone: ``q̇ = 0``, ``ω̇ = I⁻¹ T_damping(ω)``, on a
    ``spinax.ComponentState`` (what ``spinax.integrate`` steps).

    Attributes:
        body: the inertia and the damping laws only.
        components: ``body.components()`` (the inertia's loop invariants, computed once).
    """

    body: RigidBody
    components: ComponentBody

    def __init__(self, body: RigidBody):
        self.body = body
        self.components = body.components()
        self.vector_field = _damping_field

    def vf(self, t, y: ComponentState, args) -> ComponentState:
        return _damping_field(t, y, self.components, args)


def _damping_field(t, y: ComponentState, body: ComponentBody, args) -> ComponentState:
    torque = body.torque(t, y.q, y.omega, args)
    zero = jnp.zeros_like(y.omega[0])
    omega_dot = (zero, zero, zero) if torque is None else body.inertia.solve(torque)
    return ComponentState(tuple(jnp.zeros_like(x) for x in y.q), omega_dot)


def imex_terms(body: RigidBody) -> dfx.MultiTerm:
    """``MultiTerm(explicit, implicit)`` for ``KenCarp3/4/5``: linear damping is the stiff part.

    The explicit term is ``RigidBodyTerm`` of the body without its ``Damping`` and
    ``ProportionalDamping`` laws (gyroscopic, kinematic and all other torques); the implicit
    term is ``DampingTerm`` of those laws (``split_damping``), linear in ``ω``,
    so large damping rates ``c/I`` do not limit the step (Kennedy & Carpenter, Appl. Numer.
    Math. 44 (2003) 139).
    """
    split = split_damping(body.torque)
    explicit = RigidBodyTerm(RigidBody(body.inertia, split.rest))
    return dfx.MultiTerm(explicit, DampingTerm(RigidBody(body.inertia, split.damping)))

"""A rigid body: an inertia model and a torque law."""

from typing import Any

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, Real

from .._components import Quat, Vec, scale, times_pure
from ._euler_equations import euler_equations
from ._inertia import AbstractInertia
from ._inertia_components import AbstractInertiaComponents, Torque
from ._state import ComponentState, State
from ._torque import AbstractTorque, NoTorque


class RigidBody(eqx.Module):
    """A rigid body (or a batch of them) rotating under a torque law.

    Attributes:
        inertia: body-frame inertia model; leading axis N for a batch of N bodies.
        torque: torque law (default ``NoTorque()``); its parameters broadcast over the batch.
    """

    inertia: AbstractInertia
    torque: AbstractTorque = eqx.field(default_factory=NoTorque)

    def __check_init__(self):
        if not isinstance(self.inertia, AbstractInertia):
            raise ValueError(
                f"RigidBody.inertia must be an inertia model; got {type(self.inertia)}"
            )
        if not isinstance(self.torque, AbstractTorque):
            raise ValueError(f"RigidBody.torque must be a torque model; got {type(self.torque)}")

    def torque_on(
        self, t: Real[ArrayLike, ""], state: State, args: Any = None
    ) -> Float[Array, "*batch 3"]:
        """Body-frame torque ``T^B(t, q, ω)``, shape of ``state.omega``."""
        torque = self.torque.on(self.inertia, t, state, args)
        return jnp.broadcast_to(torque, state.omega.shape)

    def omega_dot(
        self, t: Real[ArrayLike, ""], state: State, args: Any = None
    ) -> Float[Array, "*batch 3"]:
        """Euler's equations ``ω̇^B = I⁻¹ (T^B − ω^B × I ω^B)`` at this state."""
        return euler_equations(self.inertia, state.omega, self.torque_on(t, state, args))

    def components(self) -> "ComponentBody":
        """The body for solvers on ``ComponentState``: its inertia's loop invariants computed
        once (``AbstractInertia.components``)."""
        return ComponentBody(self, self.inertia.components())


class ComponentBody(eqx.Module):
    """A ``RigidBody`` as the solvers use it on a ``ComponentState`` (structure of arrays).

    Attributes:
        body: the rigid body.
        inertia: ``body.inertia.components()``.
    """

    body: RigidBody
    inertia: AbstractInertiaComponents

    def torque(self, t: Real[ArrayLike, ""], q: Quat, omega: Vec, args: Any = None) -> Torque:
        """Body-frame torque ``T^B(t, q, ω)`` as components, or ``None`` when identically zero."""
        return self.body.torque.on_components(self.body.inertia, self.inertia, t, q, omega, args)

    def omega_dot(self, t: Real[ArrayLike, ""], q: Quat, omega: Vec, args: Any = None) -> Vec:
        """Euler's equations ``ω̇^B = I⁻¹ (T^B − ω^B × I ω^B)`` at ``(t, q, ω)``."""
        return self.inertia.euler(omega, self.torque(t, q, omega, args))

    def rates(self, t: Real[ArrayLike, ""], y: ComponentState, args: Any = None) -> ComponentState:
        """The vector field ``(q̇, ω̇) = (½ q ⊗ [0, ω^B], ω̇^B)`` on components."""
        q_dot = scale(0.5, times_pure(y.q, y.omega))
        return ComponentState(q_dot, self.omega_dot(t, y.q, y.omega, args))

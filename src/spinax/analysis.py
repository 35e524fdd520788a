"""Invariants and error measures of a run: energy, angular momentum, norm and orientation errors.

``kinetic_energy`` is conserved by torque-free motion only; ``total_energy`` (kinetic plus the
torque law's potential, ``potential_energy``) is conserved under ``Gravity`` too, and decreases
under damping.

All functions broadcast over leading axes (time, bodies), so they apply to ``sol.ys`` directly
(``q (T, N, 4)`` against an inertia with leading axis N) and inside
``diffrax.SaveAt(fn=lambda t, y, args: kinetic_energy(y, inertia))``. ``inertia`` may be an
inertia model or a ``RigidBody`` (its inertia is used).
"""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from . import quaternion
from ._math import safe_norm
from ._shapes import broadcast_batch, check_last_axis
from .models import (
    AbstractInertia,
    AbstractTorque,
    Damping,
    NoTorque,
    ProportionalDamping,
    RigidBody,
    State,
    TorqueSum,
)

__all__ = [
    "angular_momentum",
    "angular_momentum_global",
    "angular_momentum_norm",
    "has_potential",
    "kinetic_energy",
    "orientation_error",
    "potential_energy",
    "quaternion_norm_error",
    "relative_omega_error",
    "total_energy",
]

# Laws that store no energy: torque-free, or dissipative (they only ever remove energy).
_NO_POTENTIAL = (NoTorque, Damping, ProportionalDamping)


def __dir__() -> list[str]:
    # The imported helpers (jax, jnp, shape checks) stay out of tab completion.
    return sorted(__all__)


def _inertia(inertia: AbstractInertia | RigidBody) -> AbstractInertia:
    if isinstance(inertia, RigidBody):
        return inertia.inertia
    if not isinstance(inertia, AbstractInertia):
        raise ValueError(f"expected an inertia model or a RigidBody; got {type(inertia)}")
    return inertia


def _q(x: State | ArrayLike) -> Array:
    return check_last_axis(x.q if isinstance(x, State) else x, 4, "q")


def _omega(x: State | ArrayLike) -> Array:
    return check_last_axis(x.omega if isinstance(x, State) else x, 3, "omega")


def kinetic_energy(state: State, inertia: AbstractInertia | RigidBody) -> Float[Array, "*batch"]:
    """Rotational kinetic energy ``E = ½ ω^B · I ω^B``."""
    L = _inertia(inertia).apply(state.omega)
    omega, L = broadcast_batch((state.omega, 1), (L, 1))
    return 0.5 * jnp.sum(omega * L, axis=-1)


def has_potential(torque: AbstractTorque) -> bool:
    """Whether ``potential_energy`` knows ``torque``'s potential: no torque, damping, a law
    with a ``potential(state)`` method (``Gravity``, or a user's own), or a sum of these."""
    if isinstance(torque, TorqueSum):
        return all(has_potential(law) for law in torque.torques)
    return isinstance(torque, _NO_POTENTIAL) or callable(getattr(torque, "potential", None))


def _potential(torque: AbstractTorque, state: State) -> Array:
    if isinstance(torque, TorqueSum):
        parts = (_potential(law, state) for law in torque.torques)
        return sum(parts, jnp.zeros((), state.omega.dtype))
    if isinstance(torque, _NO_POTENTIAL):
        return jnp.zeros((), state.omega.dtype)
    if callable(getattr(torque, "potential", None)):  # a conservative law (Gravity)
        return torque.potential(state)
    raise ValueError(
        f"total_energy: the torque law {type(torque).__name__} has no potential energy (its "
        "work is not a function of the orientation), so no energy is conserved; use "
        "kinetic_energy"
    )


def potential_energy(state: State, body: RigidBody) -> Float[Array, "*batch"]:
    """The potential energy ``V(q)`` of ``body``'s torque law (J).

    ``Gravity``: ``V = −m g · (R r)`` (``Gravity.potential``); a user's law with a
    ``potential(state)`` method: that; sums add their parts; no torque and the damping laws
    store none (``V = 0``).

    Raises:
        ValueError: for a law without a potential (``BodyTorque``, ``GlobalTorque``,
            ``TorqueFunction``): their work depends on the path, not on the orientation.
    """
    if not isinstance(body, RigidBody):
        raise ValueError(f"potential_energy: expected a RigidBody; got {type(body)}")
    V = _potential(body.torque, state)
    return jnp.broadcast_to(V, jnp.broadcast_shapes(jnp.shape(V), state.omega.shape[:-1]))


def total_energy(state: State, body: RigidBody) -> Float[Array, "*batch"]:
    """Mechanical energy ``E = ½ ω^B · I ω^B + V(q)``: kinetic plus ``potential_energy``.

    Conserved by the exact motion of a torque-free or heavy-top (``Gravity``) body, so its
    drift along a run is the integrator's error; under damping it decreases at the rate
    ``−ω · T_damping``.
    """
    if not isinstance(body, RigidBody):
        raise ValueError(f"total_energy: expected a RigidBody; got {type(body)}")
    return kinetic_energy(state, body) + potential_energy(state, body)


def angular_momentum(
    state: State, inertia: AbstractInertia | RigidBody
) -> Float[Array, "*batch 3"]:
    """Body-frame angular momentum ``L^B = I ω^B``."""
    return _inertia(inertia).apply(state.omega)


def angular_momentum_global(
    state: State, inertia: AbstractInertia | RigidBody
) -> Float[Array, "*batch 3"]:
    """Global-frame angular momentum ``L^G = R I ω^B`` (conserved when torque-free)."""
    q, L = broadcast_batch((state.q, 1), (angular_momentum(state, inertia), 1))
    return quaternion.rotate(q, L)


def angular_momentum_norm(
    state: State, inertia: AbstractInertia | RigidBody
) -> Float[Array, "*batch"]:
    """``|L| = |I ω^B|``, the same in every frame (a Casimir of the free rigid body)."""
    return safe_norm(angular_momentum(state, inertia))


def quaternion_norm_error(q: State | Float[ArrayLike, "*batch 4"]) -> Float[Array, "*batch"]:
    """``| |q| − 1 |``: how far the orientation has drifted off the unit sphere."""
    return jnp.abs(safe_norm(_q(q)) - 1)


def orientation_error(
    q: State | Float[ArrayLike, "*batch 4"], q_ref: State | Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch"]:
    """Geodesic angle ``θ ∈ [0, π]`` of the rotation between ``q`` and ``q_ref``.

    ``θ = 2 atan2(|vec d|, |d0|)``, ``d = q_ref* ⊗ q`` (``spinax.quaternion.angle_between``):
    the same for ``±q`` and ``±q_ref``, accurate near 0 and π, with a finite gradient
    everywhere (0 at ``θ = 0``), so it can be a loss.
    """
    return quaternion.angle_between(_q(q_ref), _q(q))


def relative_omega_error(
    omega: State | Float[ArrayLike, "*batch 3"], omega_ref: State | Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch"]:
    """``|ω − ω_ref| / |ω_ref|`` (the absolute error ``|ω − ω_ref|`` where ``ω_ref = 0``)."""
    omega, omega_ref = broadcast_batch((_omega(omega), 1), (_omega(omega_ref), 1))
    scale = safe_norm(omega_ref)
    return safe_norm(omega - omega_ref) / jnp.where(scale > 0, scale, 1)

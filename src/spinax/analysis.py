"""Invariants and error measures of a run: energy, angular momentum, norm and orientation errors.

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
from .models import AbstractInertia, RigidBody, State

__all__ = [
    "angular_momentum",
    "angular_momentum_global",
    "angular_momentum_norm",
    "kinetic_energy",
    "orientation_error",
    "quaternion_norm_error",
    "relative_omega_error",
]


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

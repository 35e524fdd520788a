"""Body-frame torques in structure-of-arrays form, for the torque models spinax defines.

Each model's law is written on components (the same formula and operation order as its
``__call__``), with its parameters split once, outside the time loop. Any other torque law
(``TorqueFunction``, user subclasses) is evaluated by stacking the components into a
``State`` and calling ``body.torque_on``: correct, but the stack and split cost memory passes.
"""

from collections.abc import Callable
from typing import Any

import jax.numpy as jnp

from ..models import (
    BodyTorque,
    Damping,
    GlobalTorque,
    Gravity,
    NoTorque,
    ProportionalDamping,
    RigidBody,
    State,
    TorqueSum,
)
from ._soa import Quat, Vec, components, conjugate, cross, rotate

# torque(t, q, ω) -> T^B components, or None for a torque-free body (no additions at all).
SoaTorque = Callable[[Any, Quat, Vec], Vec | None]


def soa_torque(
    body: RigidBody, moments: Vec, batch_shape: tuple[int, ...], dtype, args: Any
) -> SoaTorque:
    """The body's torque law as a function of components, ``(t, q, ω) -> T^B`` (or None)."""
    law = _law(body.torque, moments, batch_shape, dtype)
    if law is not None:
        return law
    return _stacked(body, batch_shape, args)


def _law(torque, moments: Vec, batch_shape, dtype) -> SoaTorque | None:
    split = lambda x: components(x, batch_shape, 3, dtype)
    if isinstance(torque, NoTorque):
        return lambda t, q, omega: None
    if isinstance(torque, BodyTorque):
        value = split(torque.value)
        return lambda t, q, omega: value
    if isinstance(torque, GlobalTorque):
        value = split(torque.value)
        return lambda t, q, omega: rotate(conjugate(q), value)
    if isinstance(torque, Damping):
        c = split(torque.coefficient)
        return lambda t, q, omega: tuple(-ci * wi for ci, wi in zip(c, omega, strict=True))
    if isinstance(torque, ProportionalDamping):
        gamma = split(torque.gamma[..., None])
        return lambda t, q, omega: tuple(
            -g * (m * w) for g, m, w in zip(gamma, moments, omega, strict=True)
        )
    if isinstance(torque, Gravity):
        weight = split(torque.mass[..., None] * torque.g)
        r = split(torque.offset)

        return lambda t, q, omega: cross(r, rotate(conjugate(q), weight))
    if isinstance(torque, TorqueSum):
        laws = [_law(part, moments, batch_shape, dtype) for part in torque.torques]
        if any(law is None for law in laws):
            return None

        def total(t, q, omega):
            parts = [law(t, q, omega) for law in laws]
            parts = [p for p in parts if p is not None]
            if not parts:
                return None
            out = parts[0]
            for p in parts[1:]:
                out = tuple(a + b for a, b in zip(out, p, strict=True))
            return out

        return total
    return None


def _stacked(body: RigidBody, batch_shape, args) -> SoaTorque:
    def torque(t, q, omega):
        q = jnp.stack(q, axis=-1).reshape(*batch_shape, 4)
        omega = jnp.stack(omega, axis=-1).reshape(*batch_shape, 3)
        value = body.torque_on(t, State(q, omega), args).reshape(-1, 3)
        return tuple(value[:, i] for i in range(3))

    return torque

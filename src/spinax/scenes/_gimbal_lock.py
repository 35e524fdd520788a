"""A spin whose Tait–Bryan middle angle passes 90°: Euler angles fail, quaternions do not."""

import math

import jax.numpy as jnp

from .. import quaternion
from ..models import RigidBody, Sphere, State
from ._scene import Scene

# Rotation about (1, 1, 1)/√3 by 120° maps body z onto global x: then R[0, 2] = sin ξ = 1,
# the "XYZ" (lecture 1-2-3) middle angle is exactly +90°. Along that exact path the Euler
# angles stay smooth (the singular rates meet 0/0), so the scene spins about (1, 1, 0.999):
# ξ peaks at 89.96° near LOCK_TIME while the outer angles swing by ~180° within ~1 ms.
LOCK_TIME = 2 * math.pi / (3 * math.sqrt(3))
"""Time (s) at which the rotation about (1, 1, 1)/√3 reaches 120°: the "XYZ" lock, 2π/(3√3)."""
_OMEGA = (1.0, 1.0, 0.999)


def gimbal_lock() -> Scene:
    """A free sphere (``I = 1``) from q0 = 1 with ``ω^B = (1, 1, 0.999)`` rad/s, t ∈ [0, 3].

    ``ω^B`` is constant (a sphere has no gyroscopic term), so ``q(t) = Exp(ω t)`` exactly;
    its intrinsic "XYZ" middle angle ξ climbs to 89.96° at ``t ≈ 1.2094 s`` (``LOCK_TIME`` =
    2π/(3√3) is the exact lock of ω ∝ (1, 1, 1)), where the Euler-angle rates
    ``θ̇ = B(θ)⁻¹ ω`` are nearly singular (lecture worked example 4): ~1/cos ξ ≈ 1400 times ω.
    Reference: the closed form, ``reference(t)`` for a scalar t or times ``(T,)``.
    """
    omega = jnp.asarray(_OMEGA)
    body = RigidBody(Sphere(jnp.asarray(1.0)))
    state0 = State(quaternion.identity(), omega)

    def reference(t):
        t = jnp.asarray(t)
        q = quaternion.from_rotvec(t[..., None] * omega.reshape((1,) * t.ndim + (3,)))
        return State(q, jnp.broadcast_to(omega, (*q.shape[:-1], 3)))

    return Scene(
        body=body,
        state0=state0,
        span=(0.0, 3.0),
        reference=reference,
        needs="sphere, torque-free: ω^B constant, no gyroscopic term, q(t) = Exp(ω t)",
        reference_error=1e-14,
    )

"""Strong damping ``T = −γ I ω``: the stiff scene."""

import math

import jax.numpy as jnp

from .. import exact
from ..models import PrincipalMoments, ProportionalDamping, RigidBody
from ._scene import Scene, moments_batch, random_state


def damped(gamma: float = 50.0, n: int = 1, seed: int = 1) -> Scene:
    """``n`` bodies, ``I = (1, 2, 3)``, damping ``T^B = −γ I ω`` with γ = 50 /s, random q0 and
    ``ω^B ∈ [−2π, 2π]³``, ``t ∈ [0, 0.2]`` (γ t = 10).

    Explicit methods are stable only for ``γ h`` below their real-axis limit (2.785 for RK4, 2
    for one-torque DEM schemes; docs/derivations.md §2). Reference: exact, the free motion at
    ``s = (1 − e^{−γt})/γ`` with ``ω`` scaled by ``e^{−γt}`` (``spinax.exact.damped_motion``).
    """
    body = RigidBody(
        PrincipalMoments(moments_batch((1.0, 2.0, 3.0), n)), ProportionalDamping(jnp.asarray(gamma))
    )
    state0 = random_state(n, seed, 2 * math.pi)
    return Scene(
        body=body,
        state0=state0,
        span=(0.0, 0.2),
        reference=lambda t: exact.damped_motion(body.inertia, jnp.asarray(gamma), state0, t),
        needs="damping −γ I ω: exact (spinax.exact.damped_motion); stiff for explicit solvers",
        reference_error=1e-10,
    )

"""Torque-free asymmetric bodies: the throughput scene and the intermediate-axis flip."""

import math

import jax.numpy as jnp

from .. import exact, quaternion
from ..models import PrincipalMoments, RigidBody, State
from ._scene import Scene, moments_batch, random_state

_MOMENTS = (1.0, 2.0, 3.0)
_TORQUE_FREE = "torque-free: spinax.exact.free_motion solves it in closed form, no ODE needed"


def free_asymmetric(n: int = 1, seed: int = 0) -> Scene:
    """``n`` free bodies with ``I = (1, 2, 3)``, random q0, ``ω^B`` uniform in ``[−2π, 2π]³``,
    ``t ∈ [0, 10]`` (the throughput scene of ``spinax.bench``).

    Reference: the exact solution (Jacobi elliptic functions, ``spinax.exact.free_motion``),
    ~1e-11 accurate; ``reference(t)`` takes a scalar t or times ``(T,)``.
    """
    body = RigidBody(PrincipalMoments(moments_batch(_MOMENTS, n)))
    state0 = random_state(n, seed, 2 * math.pi)
    return _torque_free(body, state0, 10.0, 1e-10)


def dzhanibekov() -> Scene:
    """The tennis-racket flip: ``I = (1, 2, 3)``, ``L^B(0) = (0, 2, 0.01)``, q0 = 1, t ∈ [0, 40].

    ``ω`` starts next to the intermediate axis, just off the separatrix (``Δ2 = G² − 2 T I2 ≈
    1.7e-5``), so ``ω2`` flips sign every few tens of seconds, at times exponentially
    sensitive to the energy error of the method (Ashbaugh, Chicone & Cushman, J. Dyn. Differ.
    Equ. 3, 67 (1991)). Reference: exact.
    """
    moments = jnp.asarray(_MOMENTS)
    body = RigidBody(PrincipalMoments(moments))
    state0 = State(quaternion.identity(), jnp.asarray([0.0, 2.0, 0.01]) / moments)
    return _torque_free(body, state0, 40.0, 1e-9)


def _torque_free(body: RigidBody, state0: State, t1: float, reference_error: float) -> Scene:
    """The scene of a free body on ``[0, t1]``, with the exact solution as its reference."""
    return Scene(
        body=body,
        state0=state0,
        span=(0.0, t1),
        reference=lambda t: exact.free_motion(body.inertia, state0, t),
        needs=_TORQUE_FREE,
        reference_error=reference_error,
    )

"""Exact motions of a body given by an inertia model and a State: torque-free and damped.

The state is rotated into the principal frame of ``inertia.principal()`` (moments and
``q_bp``, principal → body): ``q^GP = q^GB ⊗ q_bp``, ``ω^P = q_bp* ω^B q_bp``, moved there by
the exact flow of ``_free``, and rotated back.
"""

import jax.numpy as jnp
from jaxtyping import ArrayLike, Float

from .. import quaternion
from .._math import one_minus_exp_ratio
from .._shapes import as_inexact
from ..models import AbstractInertia, State
from ._free import _check_times, over_times, principal_flow


def _body_flow(inertia: AbstractInertia, state0: State):
    """``at(t) -> (q^GB(t), ω^B(t))`` for the torque-free body (t broadcasting with the batch)."""
    moments, q_bp = inertia.principal()
    at_principal = principal_flow(
        moments,
        quaternion.multiply(state0.q, q_bp),
        quaternion.rotate(quaternion.conjugate(q_bp), state0.omega),
    )

    def at(t):
        q, omega = at_principal(t)
        frame = jnp.broadcast_to(q_bp, q.shape)
        return quaternion.multiply(q, quaternion.conjugate(frame)), quaternion.rotate(frame, omega)

    return at


def free_motion(
    inertia: AbstractInertia, state0: State, t: Float[ArrayLike, ""] | Float[ArrayLike, " T"]
) -> State:
    """Exact torque-free motion of rigid bodies: ``State(q(t), ω(t))``.

    Asymmetric bodies on either side of the separatrix and on it (Jacobi elliptic functions and
    Legendre's Π; Celledoni, Fassò, Säfström & Zanna 2008, corrected), symmetric tops with the
    symmetry axis along any principal axis (uniform precession) and spheres or other steady
    rotations (``q(t) = exp(ω^G t/2) q0``), chosen per body with ``jnp.where``: one batch may
    mix them, and gradients with respect to the moments, ω0 and t are finite everywhere
    (formulas and branch handling: ``spinax.exact._free``).

    Args:
        inertia: any spinax inertia model (``principal()`` gives the moments and frame);
            its batch shape broadcasts with the state's.
        state0: ``State(q^GB, ω^B)`` at t = 0.
        t: a scalar time, or times of shape ``(T,)`` giving a leading time axis.

    Returns:
        The state at t: ``q`` of shape ``(*batch, 4)`` (or ``(T, *batch, 4)``), ``ω`` likewise.
    """
    t = _check_times(t)
    q, omega = over_times(_body_flow(inertia, state0), t)
    return State(q, omega)


def damped_motion(
    inertia: AbstractInertia,
    gamma: Float[ArrayLike, "*batch"],
    state0: State,
    t: Float[ArrayLike, ""] | Float[ArrayLike, " T"],
) -> State:
    """Exact motion under the damping torque ``T^B = −γ I ω`` (``ProportionalDamping(γ)``).

    Every component of ``L^B = I ω`` decays like ``e^{−γt}``, so the motion is the free motion
    at the reparametrised time ``s(t) = (1 − e^{−γt})/γ`` with ω scaled:
    ``q(t) = q_free(s(t))``, ``ω(t) = e^{−γt} ω_free(s(t))`` (docs/derivations.md §1;
    substitute into ``I ω̇ = I ω × ω − γ I ω``). ``s = t·(1 − e^{−γt})/(γt)`` through ``expm1``
    with a series near γt = 0, so γ → 0 gives the free motion, gradients included.

    Args:
        inertia: any spinax inertia model.
        gamma: damping rate γ (1/s), a scalar or ``(*batch,)``; γ < 0 (driving) also works.
        state0: ``State(q^GB, ω^B)`` at t = 0.
        t: a scalar time, or times of shape ``(T,)`` giving a leading time axis.

    Returns:
        The state at t, shaped as for ``free_motion``.
    """
    t = _check_times(t)
    gamma = as_inexact(gamma)
    at_free = _body_flow(inertia, state0)

    def at(t):
        rate = gamma * t
        q, omega = at_free(t * one_minus_exp_ratio(rate))
        decay = jnp.broadcast_to(jnp.exp(-rate), omega.shape[:-1])
        return q, decay[..., None] * omega

    q, omega = over_times(at, t)
    return State(q, omega)

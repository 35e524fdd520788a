"""Exact motions of rigid bodies: the component-form flow the splittings step, and the
torque-free and damped motions of a body given by an inertia model and a ``State``.

Everything runs in the principal frame of the inertia's components (``principal``: moments and
``q_bp``, principal → body, computed once per body): ``q^GP = q^GB ⊗ q_bp``,
``L^P = q_bp* L^B q_bp``, moved there by the exact flow of ``_free`` and rotated back.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._components import Quat, Vec, stack, unstack
from .._math import one_minus_exp_ratio
from .._shapes import as_inexact
from ..models import AbstractInertia, PrincipalAxes, State
from ._free import _check_times, over_times, principal_flow

Flow = Callable[[Array], tuple[Quat, Vec, Vec]]


def principal_free_flow(moments: Vec, q0: Quat, L0: Vec, omega0: Vec | None = None) -> Flow:
    """The exact torque-free flow on components, in a principal frame: ``at(t)`` gives
    ``(q^GP(t), L^P(t), ω^P(t))`` from ``q0 = q^GP``, ``L0 = L^P`` and the moments.

    ``omega0`` is ``ω^P = L^P / I`` where the caller has it (``free_motion``: a steady rotation
    then keeps it bit for bit); otherwise it is computed here. The flow is ``_free``'s
    (``principal_flow``, on stacked arrays); everything that depends only on the bodies is
    computed once, before ``at`` is called.
    """
    omega0 = tuple(x / m for x, m in zip(L0, moments, strict=True)) if omega0 is None else omega0
    flow = principal_flow(stack(moments), stack(q0), stack(L0), stack(omega0))

    def at(t):
        q, L, omega = flow(t)
        return unstack(q), unstack(L), unstack(omega)

    return at


def free_flow(principal: PrincipalAxes, q0: Quat, L0: Vec, omega0: Vec | None = None) -> Flow:
    """The exact torque-free flow on body-frame components: ``at(t)`` gives
    ``(q^GB(t), L^B(t), ω^B(t))`` from ``(q^GB, L^B)`` (and ``ω^B`` where the caller has it),
    through the body's principal frame ``principal`` (``AbstractInertiaComponents.principal``;
    no rotation for a principal body frame). What ``ExactFreeSplitting`` steps and
    ``free_motion`` evaluates."""
    q0_p, L0_p = principal.to_principal(q0, L0)
    omega0_p = None if omega0 is None else principal.to_principal(q0, omega0)[1]
    at_principal = principal_free_flow(principal.moments, q0_p, L0_p, omega0_p)

    def at(t):
        q, L, omega = at_principal(t)
        q_b, L_b = principal.to_body(q, L)
        return q_b, L_b, principal.to_body(q, omega)[1]

    return at


def _body_flow(inertia: AbstractInertia, state0: State):
    """``at(t) -> (q^GB(t), ω^B(t))`` as arrays for the torque-free body (t broadcasting with
    the batch)."""
    components = inertia.components()
    # one batch shape for the body's and the state's arrays (explicit: rank promotion may raise)
    batch = jnp.broadcast_shapes(state0.batch_shape, jnp.shape(components.principal.moments[0]))
    components = jax.tree.map(lambda x: jnp.broadcast_to(x, batch), components)
    q0 = unstack(jnp.broadcast_to(state0.q, (*batch, 4)))
    omega0 = unstack(jnp.broadcast_to(state0.omega, (*batch, 3)))
    flow = free_flow(components.principal, q0, components.apply(omega0), omega0)

    def at(t):
        q, _, omega = flow(t)
        return stack(q), stack(omega)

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
        inertia: any spinax inertia model (its components hold the principal moments and
            frame); its batch shape broadcasts with the state's.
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

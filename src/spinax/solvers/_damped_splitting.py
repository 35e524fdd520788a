"""Strang splitting with exact damping sub-flows around the exact free rotor."""

import jax.numpy as jnp

from .._components import Vec, product, scale
from .._math import one_minus_exp_ratio
from ..exact import principal_free_flow
from ..models import ComponentBody, Damping, PrincipalAxes, split_damping
from ._lie import unit_in_float32
from ._splitting import AbstractSplitting


class DampedSplitting(AbstractSplitting):
    """Kick, exact damping, exact free rotor, exact damping, kick (order 2, stable for any γh).

    The body's torque is split into damping, taken exactly, and the rest, applied as
    ``AbstractSplitting`` kicks (the split is ``split_damping``, shared with
    ``spinax.dynamics.imex_terms``):

    * ``ProportionalDamping(γ)`` (``T = −γ I ω``) and the free motion commute up to a time
      change: over ``h`` the pair is the free flow over ``s = (1 − e^{−γh})/γ`` followed by
      ``ω ← e^{−γh} ω`` (substitute ``ω = e^{−γt} ω̃(s(t))`` into ``I ω̇ = I ω × ω − γ I ω``;
      the symmetric form damp(h/2), free, damp(h/2) is the same map). It runs as the free flow
      over ``h`` from ``(s/h) ω``, scaled back by ``e^{−γh} h/s``, which is the same by the
      homogeneity of Euler's equations and lets every body of a batch have its own γ.
    * ``Damping(c)`` (``T = −c ω``) is a linear flow, ``L_k ← e^{−c_k δ / I_k} L_k`` in the
      principal frame, taken over ``h/2`` before and after the middle flow. For a full
      ``InertiaTensor`` the coefficient must be isotropic.

    A torque-free body with ``ProportionalDamping`` only is therefore integrated exactly at any
    ``γ h`` (the explicit methods blow up beyond ``γ h ≈ 2``–``2.8``). The rest of the torque
    is kicked as in ``ExactFreeSplitting``; with no damping the two methods coincide.
    """

    def order(self, terms):
        return 2

    def kick_torque(self, body: ComponentBody, t, q, omega, args):
        rest = split_damping(body.body.torque).rest
        return rest.on_components(body.body.inertia, body.inertia, t, q, omega, args)

    def drift(self, body: ComponentBody, h, q, momentum):
        """The three sub-flows in the principal frame (rotated into once and back once)."""
        split = split_damping(body.body.torque)
        principal = body.inertia.principal
        q, momentum = principal.to_principal(q, momentum)
        if split.linear is not None:
            momentum = _linear_damping(principal, split.linear, h / 2, momentum)
        if split.proportional is not None:
            x = h * split.proportional.gamma.astype(h.dtype)
            ratio = one_minus_exp_ratio(x)
            q, momentum, _ = principal_free_flow(principal.moments, q, scale(ratio, momentum))(h)
            momentum = scale(jnp.exp(-x) / ratio, momentum)
        else:
            q, momentum, _ = principal_free_flow(principal.moments, q, momentum)(h)
        if split.linear is not None:
            momentum = _linear_damping(principal, split.linear, h / 2, momentum)
        return principal.to_body(unit_in_float32(q), momentum)  # float32: see unit_in_float32


def _linear_damping(principal: PrincipalAxes, damping: Damping, delta, momentum: Vec) -> Vec:
    """Exact flow of ``L̇ = −c ω`` over ``δ`` (q fixed): ``L_k ← e^{−c_k δ / I_k} L_k`` on the
    principal axes (``momentum`` there)."""
    if principal.rotation is not None and not damping.isotropic:
        raise ValueError(
            "DampedSplitting: per-axis Damping coefficients need a principal body frame "
            "(a diagonal inertia model); with a full InertiaTensor give an isotropic coefficient"
        )
    rates = product(damping.coefficients(momentum[0].dtype), principal.inverse)
    return tuple(jnp.exp(-delta * r) * x for r, x in zip(rates, momentum, strict=True))

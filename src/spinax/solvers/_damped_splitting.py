"""Strang splitting with exact damping sub-flows around the exact free rotor."""

import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import quaternion
from ..exact import free_motion
from ..exact._motion import _one_minus_exp_ratio
from ..models import Damping, NoTorque, ProportionalDamping, RigidBody, State, TorqueSum
from ..models._torque import _summands
from ._base import is_principal
from ._splitting import AbstractSplitting


class DampedSplitting(AbstractSplitting):
    """Kick, exact damping, exact free rotor, exact damping, kick (order 2, stable for any γh).

    The body's torque is split into damping, taken exactly, and the rest, applied as
    ``AbstractSplitting`` kicks:

    * ``ProportionalDamping(γ)`` (``T = −γ I ω``) and the free motion commute up to a time
      change: over ``h`` the pair is the free flow over ``s = (1 − e^{−γh})/γ`` followed by
      ``ω ← e^{−γh} ω`` (integrators.md §7.5; the symmetric form damp(h/2), free,
      damp(h/2) is the same map). It runs as the free flow over ``h`` from ``(s/h) ω``, scaled
      back by ``e^{−γh} h/s``, which is the same by the homogeneity of Euler's equations and
      lets every body of a batch have its own γ.
    * ``Damping(c)`` (``T = −c ω``) is a linear flow, ``(I ω)_k ← e^{−c_k δ / I_k} (I ω)_k``
      in the principal frame, taken over ``h/2`` before and after the middle flow. For a full
      ``InertiaTensor`` the coefficient must be isotropic.

    A torque-free body with ``ProportionalDamping`` only is therefore integrated exactly at any
    ``γ h`` (the explicit methods blow up beyond ``γ h ≈ 2``–``2.8``). The rest of the torque
    is kicked as in ``ExactFreeSplitting``; with no damping the two methods coincide.
    """

    def order(self, terms):
        return 2

    def kick_body(self, body: RigidBody) -> RigidBody:
        rest = tuple(
            t for t in _summands(body.torque) if not isinstance(t, (Damping, ProportionalDamping))
        )
        torque = NoTorque() if not rest else rest[0] if len(rest) == 1 else TorqueSum(rest)
        return RigidBody(body.inertia, torque)

    def flow(self, body: RigidBody, h, q, omega):
        parts = _summands(body.torque)
        gammas = [t.gamma for t in parts if isinstance(t, ProportionalDamping)]
        coefficients = [t.coefficient for t in parts if isinstance(t, Damping)]
        if coefficients:
            omega = _linear_damping(body, sum(coefficients), h / 2, omega)
        ratio, decay = 1.0, 1.0
        if gammas:
            x = (h * sum(gammas).astype(omega.dtype))[..., None]
            ratio = _one_minus_exp_ratio(x)
            decay = jnp.exp(-x) / ratio
        free = free_motion(body.inertia, State(q, ratio * omega), h)
        q, omega = free.q, decay * free.omega
        if coefficients:
            omega = _linear_damping(body, sum(coefficients), h / 2, omega)
        return q, omega


def _linear_damping(
    body: RigidBody, c, delta, omega: Float[Array, "*batch 3"]
) -> Float[Array, "*batch 3"]:
    """Exact flow of ``I ω̇ = −c ω`` over ``δ`` (q fixed): ``ω_k ← e^{−c_k δ / I_k} ω_k`` in the
    principal frame."""
    c = jnp.asarray(c, omega.dtype)
    inertia = body.inertia
    if is_principal(inertia):
        return jnp.exp(-c * delta / inertia.diagonal()) * omega
    if c.ndim > 0 and c.shape[-1] == 3:
        raise ValueError(
            "DampedSplitting: per-axis Damping coefficients need a principal body frame "
            "(a diagonal inertia model); with a full InertiaTensor give an isotropic coefficient"
        )
    moments, q_bp = inertia.principal()
    omega_p = quaternion.rotate(quaternion.conjugate(q_bp), omega)
    return quaternion.rotate(q_bp, jnp.exp(-c * delta / moments) * omega_p)

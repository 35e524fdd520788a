"""NO_SQUISH: the symplectic splitting of Miller et al. (2002), the MD standard."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import quaternion
from ..models import AbstractInertia, RigidBody
from ._base import is_principal
from ._splitting import AbstractSplitting

# Miller et al.'s free-rotor sequence: body axis (0-based) and fraction of the step.
# LAMMPS fix rigid/nve, HOOMD TwoStepNVE and jax-md all use 3, 2, 1, 2, 3 (integrators.md §2.1).
_SEQUENCE = ((2, 0.5), (1, 0.5), (0, 1.0), (1, 0.5), (2, 0.5))


def _times_axis(x: Float[Array, "*batch 4"], k: int) -> Float[Array, "*batch 4"]:
    """``P_k x = x ⊗ [0, e_k]``: Miller et al.'s permutation matrices, for k = 0, 1, 2."""
    x0, x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    rows = ((-x1, x0, x3, -x2), (-x2, -x3, x0, x1), (-x3, x2, -x1, x0))[k]
    return jnp.stack(rows, axis=-1)


def _pure(v: Float[Array, "*batch 3"]) -> Float[Array, "*batch 4"]:
    return jnp.concatenate([jnp.zeros_like(v[..., :1]), v], axis=-1)


def free_rotor(
    moments: Float[Array, "*batch 3"],
    h: Float[Array, ""],
    q: Float[Array, "*batch 4"],
    p: Float[Array, "*batch 4"],
    substeps: int = 1,
) -> tuple[Float[Array, "*batch 4"], Float[Array, "*batch 4"]]:
    """Miller et al.'s free rotor on the quaternion and its conjugate momentum ``p``.

    Sub-step ``k`` over ``δ`` is the exact flow of ``(pᵀ P_k q)² / (8 I_k)``:
    ``ζ = δ pᵀ P_k q / (4 I_k)``, ``(q, p) ← cos ζ (q, p) + sin ζ (P_k q, P_k p)``, a rotation
    about principal axis k by ``2ζ``. Axes 3, 2, 1, 2, 3 with ``δ = h/2, h/2, h, h/2, h/2``,
    repeated ``substeps`` times with ``h/substeps`` (jax-md's ``m_rot``). Each sub-step is an
    orthogonal map, so ``|q|`` is kept to round-off and ``q · p = 0`` exactly in exact
    arithmetic (Miller, Eleftheriou, Pattnaik, Ndirango, Newns & Martyna, J. Chem. Phys. 116,
    8649 (2002)).
    """
    for _ in range(substeps):
        for k, fraction in _SEQUENCE:
            p_q, p_p = _times_axis(q, k), _times_axis(p, k)
            delta = h * (fraction / substeps)
            zeta = (delta * jnp.sum(p * p_q, axis=-1) / (4 * moments[..., k]))[..., None]
            cos, sin = jnp.cos(zeta), jnp.sin(zeta)
            q, p = cos * q + sin * p_q, cos * p + sin * p_p
    return q, p


def no_squish_flow(
    inertia: AbstractInertia,
    h: Float[Array, ""],
    q: Float[Array, "*batch 4"],
    omega: Float[Array, "*batch 3"],
    substeps: int,
) -> tuple[Float[Array, "*batch 4"], Float[Array, "*batch 3"]]:
    """The free rotor in body variables: to ``p = 2 q ⊗ [0, I ω]`` in the principal frame, the
    rotor, and back with ``I ω = ½ vec(q⁻¹ ⊗ p)`` (``q⁻¹ = q*`` on the unit sphere).

    A full ``InertiaTensor`` is diagonalised first (``q_p = q ⊗ q_bp``, ``ω_p = q_bp* ω q_bp``).
    """
    if is_principal(inertia):
        moments = inertia.diagonal()
    else:
        moments, q_bp = inertia.principal()
        q = quaternion.multiply(q, q_bp)
        omega = quaternion.rotate(quaternion.conjugate(q_bp), omega)
    # moments shared by a batch, (3,), meet ω (*batch, 3) without rank promotion
    moments = jnp.broadcast_to(moments, jnp.broadcast_shapes(moments.shape, omega.shape))
    p = 2 * quaternion.multiply(q, _pure(moments * omega))
    q, p = free_rotor(moments, h, q, p, substeps)
    # I ω = ½ vec(q⁻¹ ⊗ p): with q⁻¹ = q*/|q|² rather than q* the round-off in |q| is not
    # fed back into |I ω| at every step (that compounding drifts |L| by 5e-10 in 1e4 steps).
    q_inverse = quaternion.conjugate(q) / jnp.sum(q * q, axis=-1, keepdims=True)
    omega = quaternion.multiply(q_inverse, p)[..., 1:] / (2 * moments)
    if not is_principal(inertia):
        q = quaternion.multiply(q, quaternion.conjugate(q_bp))
        omega = quaternion.rotate(q_bp, omega)
    return q, omega


class NoSquish(AbstractSplitting):
    """NO_SQUISH (Miller et al. 2002): half kick, free rotor 3, 2, 1, 2, 3, half kick (order 2).

    Symplectic and time-reversible for torques that depend on ``(t, q)`` only; explicit, |q|
    kept to round-off without renormalising; one torque evaluation per step (the closing
    kick's, reused, see ``AbstractSplitting``). The user sees ``State(q, ω)``; the conjugate
    momentum ``p = 2 q ⊗ [0, I ω]`` is rebuilt inside each step. The same map as the
    planar-rotation splitting of Dullweber, Leimkuhler & McLachlan (J. Chem. Phys. 107, 5840
    (1997)), and step for step that of LAMMPS ``fix rigid/nve``, HOOMD-blue and jax-md.

    Attributes:
        substeps: free-rotor sub-cycles per step (jax-md's ``m_rot``; LAMMPS and HOOMD use 1).
    """

    substeps: int = eqx.field(static=True, default=1)

    def order(self, terms):
        return 2

    def flow(self, body: RigidBody, h, q, omega):
        return no_squish_flow(body.inertia, h, q, omega, self.substeps)

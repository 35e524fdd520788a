"""Dense output that stays on the unit sphere: slerp on q, linear on ω."""

import diffrax as dfx
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, ArrayLike, Float, Real

from .. import quaternion
from .._math import safe_norm
from ..models import State


def _log(r: Float[Array, "*batch 4"]) -> Float[Array, "*batch 3"]:
    """Rotation vector of ``r`` with angle in ``[0, 2π]``: the arc that ``r`` itself traces.

    No sign flip to the shorter arc: within a step ``q₀* ⊗ q₁`` is the step's own rotation,
    whose angle exceeds π only when the body turns by more than π in one step.
    """
    n = safe_norm(r[..., 1:])
    scale = jnp.where(n > 0, 2 * jnp.arctan2(n, r[..., 0]) / jnp.where(n > 0, n, 1), 2 / r[..., 0])
    return scale[..., None] * r[..., 1:]


def slerp(
    q0: Float[ArrayLike, "*batch 4"], q1: Float[ArrayLike, "*batch 4"], s: Real[ArrayLike, ""]
) -> Float[Array, "*batch 4"]:
    """Spherical linear interpolation ``q₀ ⊗ Exp(s Log(q₀* ⊗ q₁))``: unit norm for every ``s``,
    ``q₀`` at ``s = 0`` and ``q₁`` at ``s = 1`` (Shoemake, SIGGRAPH 1985)."""
    q0 = jnp.asarray(q0)
    step = _log(quaternion.multiply(quaternion.conjugate(q0), q1))
    return quaternion.multiply(q0, quaternion.from_rotvec(jnp.asarray(s, q0.dtype) * step))


class SlerpInterpolation(dfx.AbstractLocalInterpolation):
    """Local interpolation over one step for a ``State``: slerp on ``q``, linear on ``ω``.

    diffrax's linear interpolation leaves the unit sphere between steps (by ~|ω h|²/8); this
    one keeps ``|q| = 1`` at every ``SaveAt(ts=...)`` point and in ``Solution.evaluate``, and
    is exact at both ends of the step.
    """

    t0: Real[ArrayLike, ""]
    t1: Real[ArrayLike, ""]
    y0: State
    y1: State

    def evaluate(self, t0, t1=None, left=True) -> State:
        del left
        if t1 is not None:
            return jtu.tree_map(jnp.subtract, self.evaluate(t1), self.evaluate(t0))
        s = (t0 - self.t0) / (self.t1 - self.t0)
        omega0 = self.y0.omega
        omega = omega0 + jnp.asarray(s, omega0.dtype) * (self.y1.omega - omega0)
        return State(slerp(self.y0.q, self.y1.q, s), omega)

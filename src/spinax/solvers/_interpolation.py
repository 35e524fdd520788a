"""Dense output that stays on the unit sphere: slerp on q, linear on ω."""

import diffrax as dfx
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import ArrayLike, Real

from .. import _components
from ..models import ComponentState


class SlerpInterpolation(dfx.AbstractLocalInterpolation):
    """Local interpolation over one step of a ``ComponentState``: slerp on ``q``
    (``q₀ ⊗ Exp(s Log(q₀* ⊗ q₁))``, Shoemake, SIGGRAPH 1985), linear on ``ω``.

    diffrax's linear interpolation leaves the unit sphere between steps (by ~|ω h|²/8); this
    one keeps ``|q| = 1`` at every ``SaveAt(ts=...)`` point and in ``Solution.evaluate``, and
    is exact at both ends of the step (for steps that turn the body by less than π).
    """

    t0: Real[ArrayLike, ""]
    t1: Real[ArrayLike, ""]
    y0: ComponentState
    y1: ComponentState

    def evaluate(self, t0, t1=None, left=True) -> ComponentState:
        del left
        if t1 is not None:
            return jtu.tree_map(jnp.subtract, self.evaluate(t1), self.evaluate(t0))
        s = jnp.asarray((t0 - self.t0) / (self.t1 - self.t0), self.y0.omega[0].dtype)
        omega = tuple(a + s * (b - a) for a, b in zip(self.y0.omega, self.y1.omega, strict=True))
        return ComponentState(_components.slerp(self.y0.q, self.y1.q, s), omega)

"""The exact path of ``integrate``: scenes with a closed form are evaluated, not stepped."""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Real

from .. import exact
from ..models import AbstractTorque, NoTorque, ProportionalDamping, RigidBody, State
from ._solution import direct_solution


def exact_method(body: RigidBody, saveat: dfx.SaveAt) -> str | None:
    """The name of the closed form for this scene, or None when it must be stepped.

    Torque-free bodies (any inertia: sphere, symmetric top, asymmetric body via Jacobi
    elliptic functions) and damping ``T = −γ I ω`` (free motion at reparametrised time) have
    closed forms. ``SaveAt(steps=True)`` and nested ``subs`` ask for solver steps, so they step.
    """
    subs = saveat.subs
    if not isinstance(subs, dfx.SubSaveAt) or subs.steps:
        return None
    torque: AbstractTorque = body.torque
    if isinstance(torque, NoTorque):
        return "exact free motion"
    if isinstance(torque, ProportionalDamping):
        return "exact damped motion"
    return None


class ExactPath(eqx.Module):
    """The exact solution as a path: ``evaluate(t)`` is the state at time ``t``.

    Stands in for diffrax's dense interpolation (``sol.evaluate``) on the exact path.
    """

    body: RigidBody
    state0: State
    t0: Real[Array, ""]
    t1: Real[Array, ""]

    def evaluate(self, t0, t1=None, left: bool = True) -> State:
        value = _state_at(self, jnp.asarray(t0))
        if t1 is None:
            return value
        later = _state_at(self, jnp.asarray(t1))
        return jax.tree_util.tree_map(lambda a, b: a - b, later, value)

    def derivative(self, t, left: bool = True) -> State:
        return jax.jvp(self.evaluate, (t,), (jnp.ones_like(t),))[1]

    def _at(self, t: Real[Array, "*times"]) -> State:
        """The state at time(s) ``t`` (scalar or ``(T,)``, giving a leading time axis)."""
        elapsed = t - self.t0
        torque = self.body.torque
        if isinstance(torque, ProportionalDamping):
            return exact.damped_motion(self.body.inertia, torque.gamma, self.state0, elapsed)
        return exact.free_motion(self.body.inertia, self.state0, elapsed)


@eqx.filter_jit
def _state_at(path: ExactPath, t: Real[Array, "*times"]) -> State:
    """``path._at`` compiled, so that ``sol.evaluate`` outside ``jit`` is one call."""
    return path._at(t)


def exact_solution(
    body: RigidBody,
    state0: State,
    t0: Real[Array, ""],
    t1: Real[Array, ""],
    saveat: dfx.SaveAt,
    args,
    method: str,
) -> dfx.Solution:
    """A ``diffrax.Solution`` of the exact path with the times and values ``saveat`` asks for.

    Saved times follow diffrax: ``t0`` (if asked), then ``ts``, then ``t1`` (if asked).
    ``sol.stats`` has ``method`` and zero step counts; ``sol.result`` is successful.
    """
    path = ExactPath(body, state0, t0, t1)
    subs = saveat.subs
    pieces = []
    if subs.t0:
        pieces.append(t0[None])
    if subs.ts is not None:
        pieces.append(jnp.asarray(subs.ts, dtype=t0.dtype))
    if subs.t1:
        pieces.append(t1[None])
    ts = ys = None
    if pieces:
        ts = jnp.concatenate(pieces)
        states = path._at(ts)
        ys = jax.vmap(subs.fn, in_axes=(0, 0, None))(ts, states, args)
    return direct_solution(t0, t1, ts, ys, method, 0, path if saveat.dense else None)

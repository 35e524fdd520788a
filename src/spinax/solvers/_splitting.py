"""Kick–flow–kick splittings: the skeleton of NoSquish, ExactFreeSplitting and DampedSplitting."""

import abc
from typing import Any, ClassVar

import diffrax as dfx
from jax import lax
from jaxtyping import Array, Float

from ..models import RigidBody, State
from ._base import AbstractRotationSolver, BodyAccess, step_size


class AbstractSplitting(AbstractRotationSolver):
    """Strang splitting ``kick(h/2) ∘ flow(h) ∘ kick(h/2)``, optionally composed.

    A kick adds the torque impulse to the body angular momentum with q fixed,
    ``I ω ← I ω + (h/2) T^B``; the flow is the subclass's (free or dissipative) rotor over the
    whole step. For torques that depend only on ``(t, q)`` this is the velocity-Verlet /
    Störmer structure: symmetric, and symplectic when the flow is.

    Torque evaluations: the closing kick's torque, taken at ``(t₁, q₁, ω)`` with ``ω`` the
    angular velocity after the flow, is reused by the next step's opening kick (first same as
    last: one evaluation per step and per composition stage; it is recomputed after a jump).
    A torque that depends on ω (``Damping``) is therefore seen half a kick late, which makes
    the method first order for such torques; ``DampedSplitting`` takes damping exactly instead.

    ``weights`` compose the step from sub-steps of ``wₖ h`` (``(1,)``: one Strang step;
    Yoshida's triple jump for order 4).
    """

    weights: ClassVar[tuple[float, ...]] = (1.0,)

    @abc.abstractmethod
    def flow(
        self,
        body: RigidBody,
        h: Float[Array, ""],
        q: Float[Array, "*batch 4"],
        omega: Float[Array, "*batch 3"],
    ) -> tuple[Float[Array, "*batch 4"], Float[Array, "*batch 3"]]:
        """The rotor over the signed time ``h`` from ``(q, ω)``."""

    def kick_body(self, body: RigidBody) -> RigidBody:
        """The body whose torque the kicks apply (default: all of its torque)."""
        return body

    def init(self, terms, t0, t1, y0: State, args: Any) -> Float[Array, "*batch 3"]:
        access = BodyAccess(terms)
        return access.torque(t0, y0.q, y0.omega, args, self.kick_body(access.body))

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        access = BodyAccess(terms)
        body, kicked = access.body, self.kick_body(access.body)
        inertia = body.inertia
        torque = lax.cond(
            made_jump, lambda: access.torque(t0, y0.q, y0.omega, args, kicked), lambda: solver_state
        )
        h = step_size(terms, t0, t1, y0.omega)
        q, omega = y0.q, y0.omega
        elapsed = 0.0
        for k, w in enumerate(self.weights):
            elapsed += w
            t_end = t1 if k == len(self.weights) - 1 else t0 + elapsed * (t1 - t0)
            half = w * h / 2
            omega = inertia.solve(inertia.apply(omega) + half * torque)
            q, omega = self.flow(body, w * h, q, omega)
            torque = access.torque(t_end, q, omega, args, kicked)
            omega = inertia.solve(inertia.apply(omega) + half * torque)
        y1 = State(q, omega)
        return y1, None, dict(y0=y0, y1=y1), torque, dfx.RESULTS.successful

"""Kick–drift–kick splittings: the skeleton of NoSquish, ExactFreeSplitting and DampedSplitting."""

import abc
from typing import Any, ClassVar

import diffrax as dfx
from jaxtyping import Array, Float

from .._components import Quat, Torque, Vec
from ..models import ComponentBody, ComponentState
from ._base import AbstractRotationSolver, body_at, kick, restart_if_jumped, step_size


class AbstractSplitting(AbstractRotationSolver):
    """Strang splitting ``kick(h/2) ∘ drift(h) ∘ kick(h/2)``, optionally composed.

    A kick adds the torque impulse to the body angular momentum with q fixed,
    ``L^B ← L^B + δ T^B``; the drift is the subclass's (free or dissipative) rotor over the
    whole step, on ``(q, L^B)``. For torques that depend only on ``(t, q)`` this is the
    velocity-Verlet / Störmer structure: symmetric, and symplectic when the drift is.

    Torque evaluations: the closing kick's torque, taken at ``(t₁, q₁, ω)`` with ``ω`` the
    angular velocity after the drift, is reused by the next step's opening kick (first same as
    last: one evaluation per step and per composition stage; it is recomputed after a jump).
    A torque that depends on ω (``Damping``) is therefore seen half a kick late, which makes
    the method first order for such torques; ``DampedSplitting`` takes damping exactly instead.

    ``weights`` compose the step from sub-steps of ``wₖ h`` (``(1,)``: one Strang step;
    Yoshida's triple jump for order 4).
    """

    weights: ClassVar[tuple[float, ...]] = (1.0,)

    @abc.abstractmethod
    def drift(
        self, body: ComponentBody, h: Float[Array, ""], q: Quat, momentum: Vec
    ) -> tuple[Quat, Vec]:
        """The rotor over the signed time ``h`` from ``(q, L^B)``."""

    def kick_torque(self, body: ComponentBody, t, q: Quat, omega: Vec, args: Any) -> Torque:
        """The torque the kicks apply (default: all of the body's torque)."""
        return body.torque(t, q, omega, args)

    kick = staticmethod(kick)  # L^B ← L^B + δ T^B

    def init(self, terms, t0, t1, y0: ComponentState, args: Any) -> Torque:
        body, t = body_at(terms, t0)
        return self.kick_torque(body, t, y0.q, y0.omega, args)

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        body, t = body_at(terms, t0)
        torque = restart_if_jumped(
            made_jump, lambda: self.kick_torque(body, t, y0.q, y0.omega, args), solver_state
        )
        h = step_size(terms, t0, t1, y0)
        momentum = body.inertia.apply(y0.omega)
        q, momentum, torque = self.advance(terms, t0, t1, h, y0.q, momentum, torque, args)
        y1 = ComponentState(q, body.inertia.solve(momentum))
        return y1, None, dict(y0=y0, y1=y1), torque, dfx.RESULTS.successful

    def advance(
        self, terms, t0, t1, h: Float[Array, ""], q: Quat, momentum: Vec, torque: Torque, args: Any
    ) -> tuple[Quat, Vec, Torque]:
        """One step of ``h`` on the splitting's own variables ``(q, L^B)``, from the opening
        kick's ``torque``; returns ``(q₁, L₁, T)`` with ``T`` the closing kick's torque (the
        next step's opening one). ``step`` is this between ``L = I ω`` and ``ω = I⁻¹ L``;
        ``spinax.Stepper`` steps ``(q, L^B)`` with it directly."""
        body = body_at(terms, t0)[0]
        elapsed = 0.0
        for k, w in enumerate(self.weights):
            elapsed += w
            t_end = t1 if k == len(self.weights) - 1 else t0 + elapsed * (t1 - t0)
            momentum = self.kick(momentum, torque, w * h / 2)
            q, momentum = self.drift(body, w * h, q, momentum)
            omega = body.inertia.solve(momentum)
            torque = self.kick_torque(body, body_at(terms, t_end)[1], q, omega, args)
            momentum = self.kick(momentum, torque, w * h / 2)
        return q, momentum, torque

"""Omelyan (1998): leapfrog on body-frame ω with an implicit gyroscopic term and a Cayley update."""

import equinox as eqx

from .._components import axpy, dot, times_pure
from ..models import ComponentState
from ._leapfrog import AbstractLeapfrog
from ._lie import unit_in_float32


class Omelyan(AbstractLeapfrog):
    """Omelyan's rigid-body leapfrog (I. P. Omelyan, Phys. Rev. E 58, 1169 (1998); Yade's
    ``rotAlgorithm='Omelyan1998'``):

    ``ω_{n+½} = ω_{n−½} + h I⁻¹ [T_n − ½ (ω_{n−½} × I ω_{n−½} + ω_{n+½} × I ω_{n+½})]``,

    solved by ``iterations`` fixed-point sweeps started at ``ω_{n−½}`` (Yade's default 3: each
    sweep gains one power of h, so three keep the local error O(h⁴)); for principal moments
    the bracket is Omelyan's ``Γ_x = (I_y − I_z)(ω_y ω_z + ω'_y ω'_z)`` and cyclic. Then the
    Cayley update, exactly norm preserving and trigonometry-free,

    ``q_{n+1} = [(1 − a) q_n + (h/2) q_n ⊗ [0, ω_{n+½}]] / (1 + a)``, ``a = h² |ω_{n+½}|² / 16``,

    a rotation about ``ω_{n+½}`` by ``4 arctan(h |ω_{n+½}| / 4)``. Second order; time-reversible
    to the accuracy of the fixed-point solve, not symplectic. With a conservative torque the
    energy error stays bounded over long runs at moderate steps (1e5 steps of h = 0.01 on a
    heavy top), but on a chaotic top at h = 0.05 it grows slowly (about 13x over 1e5 steps with
    3 sweeps, 3-6x with 6-12), where NoSquish's does not.

    The half-step ``ω_{n+½}`` lives in ``solver_state`` (its three components; see
    ``AbstractLeapfrog`` for the offset). The user sees
    synchronous values ``(q_n, ω_n)`` with ``ω_{n+1} = ω_{n+½} + (h/2) I⁻¹ (T_n − ω_{n+½} ×
    I ω_{n+½})``, a second-order estimate that is also the ω the torque sees at the next step.
    Start: ``init`` takes the half step backwards as del Valle et al. (2024) do,
    ``ω_{−½} = ω₀ − (h/2) ω̇₀``. One torque evaluation per step, at ``(t_n, q_n, ω_n)``, frozen
    over the kick.

    The sweeps are written as ``ω' ← c + (δ/2) g(ω')`` with the gyroscopic rate
    ``g(ω) = −I⁻¹ (ω × I ω)`` and the loop invariant ``c = ω_{n−½} + δ (I⁻¹ T_n + ½ g(ω_{n−½}))``,
    ``δ`` the kick; the same map as the bracket above, rounded in a different order.

    Attributes:
        iterations: fixed-point sweeps for ``ω_{n+½}`` (static; default 3; unrolled).
    """

    iterations: int = eqx.field(static=True, default=3)

    def order(self, terms):
        return 2

    def start(self, body, t, h, y0: ComponentState, args):
        """``ω_{−½} = ω₀ − (h/2) ω̇(t₀, q₀, ω₀)``."""
        return axpy(-h / 2, body.omega_dot(t, y0.q, y0.omega, args), y0.omega)

    def leap(self, body, t0, t1, h, y0: ComponentState, omega_old, offset, args):
        inertia = body.inertia
        torque = body.torque(t0, y0.q, y0.omega, args)
        delta = offset + h / 2
        invariant = axpy(delta / 2, inertia.euler(omega_old, None), omega_old)
        if torque is not None:
            invariant = axpy(delta, inertia.solve(torque), invariant)
        omega_half = omega_old
        for _ in range(self.iterations):
            omega_half = axpy(delta / 2, inertia.euler(omega_half, None), invariant)
        a = (h * h / 16) * dot(omega_half, omega_half)
        reciprocal = 1 / (1 + a)
        rate = times_pure(y0.q, omega_half)
        q1 = tuple(
            ((1 - a) * x + (h / 2) * r) * reciprocal for x, r in zip(y0.q, rate, strict=True)
        )
        omega1 = axpy(h / 2, inertia.euler(omega_half, torque), omega_half)
        # float32: the Cayley map keeps |q| in exact arithmetic only (unit_in_float32)
        return ComponentState(unit_in_float32(q1), omega1), omega_half

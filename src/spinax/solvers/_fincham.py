"""Fincham's (1992) leapfrog rotational algorithm, textbook and Yade forms."""

from typing import ClassVar

import equinox as eqx

from .._components import axpy, normalize, times_pure
from ..models import ComponentState
from ._base import kick
from ._dem_common import (
    euler_quaternion_step,
    momentum_global,
    omega_from_momentum,
    torque_global,
)
from ._leapfrog import AbstractLeapfrog


class AbstractFincham(AbstractLeapfrog):
    """Fincham's leapfrog on ``(q_n, L^G_{n+½})``; ``midpoint`` picks the orientation that
    turns ``L_{n+½}`` into ``ω_{n+½}`` (``Fincham``: ``R(q_{n+½})``; ``FinchamYade``: ``R(q_n)``).
    """

    midpoint: eqx.AbstractClassVar[bool]

    def start(self, body, t, h, y0: ComponentState, args):
        """``L_{−½} = R(q₀) I ω₀ − (h/2) T^G₀``."""
        momentum = momentum_global(body.inertia, y0.q, y0.omega)
        return kick(momentum, torque_global(body, t, y0.q, y0.omega, args), -h / 2)

    def leap(self, body, t0, t1, h, y0: ComponentState, momentum_half, offset, args):
        inertia = body.inertia
        torque = torque_global(body, t0, y0.q, y0.omega, args)
        omega_n = omega_from_momentum(inertia, y0.q, kick(momentum_half, torque, offset))
        q_half = euler_quaternion_step(y0.q, omega_n, h / 2)
        momentum_half = kick(momentum_half, torque, offset + h / 2)
        omega_half = omega_from_momentum(inertia, q_half if self.midpoint else y0.q, momentum_half)
        q1 = normalize(axpy(h / 2, times_pure(q_half, omega_half), y0.q))
        omega1 = omega_from_momentum(inertia, q1, kick(momentum_half, torque, h / 2))
        return ComponentState(q1, omega1), momentum_half


class Fincham(AbstractFincham):
    """Fincham's leapfrog, the second-order textbook form (D. Fincham, Mol. Simul. 8, 165
    (1992); the explicit form quoted from Allen & Tildesley). With the
    global angular momentum ``L^G`` at half steps and ``q`` at whole steps:

    1. ``L_n = L_{n−½} + (h/2) T^G_n``, ``ω_n = I⁻¹ R(q_n)ᵀ L_n``;
    2. ``q_{n+½} = normalize(q_n + (h/2) · ½ q_n ⊗ [0, ω_n])``;
    3. ``L_{n+½} = L_{n−½} + h T^G_n``, ``ω_{n+½} = I⁻¹ R(q_{n+½})ᵀ L_{n+½}``;
    4. ``q_{n+1} = normalize(q_n + h · ½ q_{n+½} ⊗ [0, ω_{n+½}])``.

    Not symplectic; ``|q| = 1`` by renormalisation. ``L_{n+½}`` lives in ``solver_state`` (its
    three components; see ``AbstractLeapfrog`` for the offset). The user sees synchronous values
    ``(q_n, ω_n)`` with ``ω_{n+1} = I⁻¹ R(q_{n+1})ᵀ (L_{n+½} + (h/2) T^G_n)``, the torque frozen
    over the last half kick. Start (as del Valle et al. 2024): ``L_{−½} = R(q₀) I ω₀ − (h/2) T^G₀``.
    One torque evaluation per step, at ``(t_n, q_n, ω_n)``.

    See ``FinchamYade`` for the first-order variant that Yade implements.
    """

    midpoint: ClassVar[bool] = True

    def order(self, terms):
        return 2


class FinchamYade(AbstractFincham):
    """Fincham's leapfrog as Yade implements it (``rotAlgorithm='Fincham1992'``, Yade
    ``pkg/dem/NewtonIntegrator.cpp``; also del Valle et al. 2024's "Fincham"): the same steps
    as ``Fincham`` except that step 3 converts ``L_{n+½}`` to the body frame with the whole-step
    orientation, ``ω_{n+½} = I⁻¹ R(q_n)ᵀ L_{n+½}``. That makes the scheme **first order** in q and ω
    (del Valle et al.'s data: slope 1.00; the solver battery measures 1). Same solver state, start
    and synchronous output as ``Fincham``.
    """

    midpoint: ClassVar[bool] = False

    def order(self, terms):
        return 1

"""Fincham's (1992) leapfrog rotational algorithm, textbook and Yade forms."""

import diffrax as dfx
import jax.numpy as jnp

from .._components import axpy, normalize, times_pure
from ..models import ComponentState
from ._base import AbstractRotationSolver, body_at, kick, restart_if_jumped, step_size
from ._dem_common import (
    euler_quaternion_step,
    momentum_global,
    omega_from_momentum,
    torque_global,
)


class Fincham(AbstractRotationSolver):
    """Fincham's leapfrog, the second-order textbook form (D. Fincham, Mol. Simul. 8, 165
    (1992); the explicit form quoted from Allen & Tildesley). With the
    global angular momentum ``L^G`` at half steps and ``q`` at whole steps:

    1. ``L_n = L_{n−½} + (h/2) T^G_n``, ``ω_n = I⁻¹ R(q_n)ᵀ L_n``;
    2. ``q_{n+½} = normalize(q_n + (h/2) · ½ q_n ⊗ [0, ω_n])``;
    3. ``L_{n+½} = L_{n−½} + h T^G_n``, ``ω_{n+½} = I⁻¹ R(q_{n+½})ᵀ L_{n+½}``;
    4. ``q_{n+1} = normalize(q_n + h · ½ q_{n+½} ⊗ [0, ω_{n+½}])``.

    Not symplectic; ``|q| = 1`` by renormalisation. ``L_{n+½}`` lives in ``solver_state`` (its
    three components, with the offset ``h/2`` of the last step, so unequal steps kick over
    ``(h_prev + h)/2``). The
    user sees synchronous values ``(q_n, ω_n)`` with ``ω_{n+1} = I⁻¹ R(q_{n+1})ᵀ (L_{n+½} +
    (h/2) T^G_n)``, the torque frozen over the last half kick. Start (as del Valle et al.
    2024): ``L_{−½} = R(q₀) I ω₀ − (h/2) T^G₀``. One torque evaluation per step, at
    ``(t_n, q_n, ω_n)``.

    See ``FinchamYade`` for the first-order variant that Yade implements.
    """

    def order(self, terms):
        return 2

    def init(self, terms, t0, t1, y0: ComponentState, args):
        return _fincham_start(terms, t0, t1, y0, args)

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        return _fincham_step(terms, t0, t1, y0, args, solver_state, made_jump, midpoint=True)


class FinchamYade(AbstractRotationSolver):
    """Fincham's leapfrog as Yade implements it (``rotAlgorithm='Fincham1992'``, Yade
    ``pkg/dem/NewtonIntegrator.cpp``; also del Valle et al. 2024's "Fincham"): the same steps
    as ``Fincham`` except that step 3 converts ``L_{n+½}`` to the body frame with the whole-step
    orientation, ``ω_{n+½} = I⁻¹ R(q_n)ᵀ L_{n+½}``. That makes the scheme **first order** in q and ω
    (del Valle et al.'s data: slope 1.00; the solver battery measures 1). Same solver state, start
    and synchronous output as ``Fincham``.
    """

    def order(self, terms):
        return 1

    def init(self, terms, t0, t1, y0: ComponentState, args):
        return _fincham_start(terms, t0, t1, y0, args)

    def step(self, terms, t0, t1, y0: ComponentState, args, solver_state, made_jump):
        return _fincham_step(terms, t0, t1, y0, args, solver_state, made_jump, midpoint=False)


def _fincham_start(terms, t0, t1, y0: ComponentState, args):
    """``(L_{−½}, h/2)`` with ``L_{−½} = R(q₀) I ω₀ − (h/2) T^G₀``."""
    body, t = body_at(terms, t0, args)
    h = step_size(terms, t0, t1, y0)
    momentum = momentum_global(body.inertia, y0.q, y0.omega)
    return kick(momentum, torque_global(body, t, y0.q, y0.omega, args), -h / 2), h / 2


def _fincham_step(terms, t0, t1, y0: ComponentState, args, solver_state, made_jump, *, midpoint):
    """One Fincham step; ``midpoint`` picks ``R(q_{n+½})`` (textbook) or ``R(q_n)`` (Yade)."""
    body, t = body_at(terms, t0, args)
    inertia = body.inertia
    h = step_size(terms, t0, t1, y0)
    momentum_half, offset = restart_if_jumped(
        made_jump, lambda: _fincham_start(terms, t0, t1, y0, args), solver_state
    )
    torque = torque_global(body, t, y0.q, y0.omega, args)
    omega_n = omega_from_momentum(inertia, y0.q, kick(momentum_half, torque, offset))
    q_half = euler_quaternion_step(y0.q, omega_n, h / 2)
    momentum_half = kick(momentum_half, torque, offset + h / 2)
    omega_half = omega_from_momentum(inertia, q_half if midpoint else y0.q, momentum_half)
    q1 = normalize(axpy(h / 2, times_pure(q_half, omega_half), y0.q))
    omega1 = omega_from_momentum(inertia, q1, kick(momentum_half, torque, h / 2))
    y1 = ComponentState(q1, omega1)
    state = (momentum_half, jnp.asarray(h / 2, offset.dtype))
    return y1, None, dict(y0=y0, y1=y1), state, dfx.RESULTS.successful

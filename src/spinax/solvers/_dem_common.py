"""Pieces shared by the DEM rotation schemes (the comparison set of del Valle et al. 2024).

Frames follow DESIGN.md: ``ω`` and torques are body-frame unless a name says ``_global``.
Several DEM codes store the global angular momentum ``L^G = R I ω^B`` instead of ``ω^B``; the
conversions here are inverses of each other for a unit q, so a scheme written in ``L^G`` can keep
the user-facing state ``State(q, ω^B)`` without changing its arithmetic beyond round-off. (For
a q off the unit sphere a round trip scales ``L^G`` by ``|q|⁴``: schemes that convert every step
keep q normalised, or work in the body frame as ``Buss`` does.)

Staggered (leapfrog) schemes keep their half-step variables in ``solver_state`` together with
the offset between the half step and the current whole step, so a step of a different length
than the previous one (``SaveAt(ts=...)`` clipping, ``StepTo``) still kicks over the right
interval, ``(h_prev + h) / 2``.
"""

from collections.abc import Callable

import jax
from jaxtyping import Array, ArrayLike, Float

from .. import quaternion
from ..models import AbstractInertia, State, euler_equations
from ._base import BodyAccess, step_size


def explicit_start(terms, t0, t1, y0: State, args):
    """What the one-torque DEM schemes evaluate at the start of a step, frozen through it.

    Returns:
        ``(inertia, h, T^B, ω̇^B)``: the body's inertia, the signed step ``h`` (from
        ``terms.contr``), the body-frame torque at ``(t0, q0, ω0)`` and Euler's
        ``ω̇ = I⁻¹(T − ω × Iω)`` there.
    """
    access = BodyAccess(terms)
    inertia = access.body.inertia
    torque = access.torque(t0, y0.q, y0.omega, args)
    h = step_size(terms, t0, t1, y0.omega)
    return inertia, h, torque, euler_equations(inertia, y0.omega, torque)


def momentum_global(
    inertia: AbstractInertia, q: Float[ArrayLike, "*batch 4"], omega: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 3"]:
    """Global angular momentum ``L^G = R I ω^B``."""
    return quaternion.rotate(q, inertia.apply(omega))


def omega_from_momentum(
    inertia: AbstractInertia,
    q: Float[ArrayLike, "*batch 4"],
    momentum: Float[ArrayLike, "*batch 3"],
) -> Float[Array, "*batch 3"]:
    """Body-frame angular velocity ``ω^B = I⁻¹ Rᵀ L^G`` (the inverse of ``momentum_global``)."""
    return inertia.solve(quaternion.rotate(quaternion.conjugate(q), momentum))


def ssprk3(
    inertia: AbstractInertia,
    omega: Float[Array, "*batch 3"],
    torque: Float[Array, "*batch 3"],
    h: Float[Array, ""],
) -> Float[Array, "*batch 3"]:
    """One step of Euler's equations with the torque frozen: the third-order strong-stability-
    preserving Runge–Kutta method (Shu & Osher, J. Comput. Phys. 77, 439 (1988)) that SPIRAL
    uses for ``ω`` (del Valle et al., Comput. Phys. Commun. 297, 109077 (2024)):
    ``k1 = h f(ω)``, ``k2 = h f(ω + k1)``, ``k3 = h f(ω + (k1 + k2)/4)``,
    ``ω ← ω + (k1 + k2 + 4 k3)/6`` with ``f(ω) = I⁻¹ (T − ω × I ω)``.
    """
    k1 = h * euler_equations(inertia, omega, torque)
    k2 = h * euler_equations(inertia, omega + k1, torque)
    k3 = h * euler_equations(inertia, omega + (k1 + k2) / 4, torque)
    return omega + (k1 + k2 + 4 * k3) / 6


def euler_quaternion_step(
    q: Float[Array, "*batch 4"], omega: Float[Array, "*batch 3"], h: Float[Array, ""]
) -> Float[Array, "*batch 4"]:
    """``normalize(q + h · ½ q ⊗ [0, ω^B])``: the forward-Euler quaternion update of DEM codes."""
    return quaternion.normalize(q + h * quaternion.kinematics(q, omega))


def restart_if_jumped(made_jump, restart: Callable, carried):
    """``restart()`` after a jump in the vector field (diffrax ``made_jump``), else ``carried``.

    diffrax passes the Python constant ``False`` unless jumps are possible (``jump_ts``), so
    the usual case costs nothing; otherwise the restart is a ``lax.cond``.
    """
    if made_jump is False:
        return carried
    return jax.lax.cond(made_jump, restart, lambda: carried)

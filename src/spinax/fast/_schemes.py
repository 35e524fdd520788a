"""One step of each fast-path scheme on structure-of-arrays components.

Both follow their general-path counterparts operation for operation:
``spinax.Renormalise(spinax.solvers.RK4())`` and ``spinax.solvers.NoSquish()``.
"""

from typing import Any

import jax.numpy as jnp
from jax import lax

from ._soa import (
    EulerCoefficients,
    Quat,
    Vec,
    conjugate,
    euler_equations,
    kinematics,
    multiply,
    normalise,
    sincos,
)
from ._torque import SoaTorque

# Miller et al.'s free-rotor sequence: body axis (0-based) and fraction of the step.
_ROTOR = ((2, 0.5), (1, 0.5), (0, 1.0), (1, 0.5), (2, 0.5))


def rk4_step(
    torque: SoaTorque, euler: EulerCoefficients, t: Any, t_next: Any, q: Quat, omega: Vec
) -> tuple[Quat, Vec]:
    """Classical RK4 on ``y = (q, ω) ∈ R⁷``, then ``q ← q / |q|``.

    With ``h = t_next − t``: ``fᵢ = f(t + cᵢ h, y + h Σⱼ aᵢⱼ fⱼ)``,
    ``y₁ = y + (h/6)(f₁ + 2f₂ + 2f₃ + f₄)``, ``f = (½ q ⊗ [0, ω], I⁻¹(T − ω × I ω))``
    (Kutta, Z. Math. Phys. 46, 435 (1901)); four torque evaluations. The projection is
    Hairer, Lubich & Wanner, *Geometric Numerical Integration* (2006), §IV.4. Written out
    rather than through a tableau so that XLA sees the sparse coefficients (diffrax's generic
    stage sums are what performance.md found slow).
    """
    span = t_next - t
    h = span.astype(omega[0].dtype)
    y0 = (*q, *omega)

    def f(t_stage, y):
        qs, ws = y[:4], y[4:]
        return (*kinematics(qs, ws), *euler_equations(euler, ws, torque(t_stage, qs, ws)))

    def shifted(scale, k):
        return tuple(a + scale * b for a, b in zip(y0, k, strict=True))

    f1 = f(t, y0)
    f2 = f(t + 0.5 * span, shifted(0.5 * h, f1))
    f3 = f(t + 0.5 * span, shifted(0.5 * h, f2))
    f4 = f(t_next, shifted(h, f3))
    y1 = tuple(
        y + (h / 6) * (a + 2 * b + 2 * c + d)
        for y, a, b, c, d in zip(y0, f1, f2, f3, f4, strict=True)
    )
    return normalise(y1[:4]), y1[4:]


def _times_axis(x: Quat, k: int) -> Quat:
    """``P_k x = x ⊗ [0, e_k]`` (Miller et al.'s permutations), k = 0, 1, 2."""
    x0, x1, x2, x3 = x
    return ((-x1, x0, x3, -x2), (-x2, -x3, x0, x1), (-x3, x2, -x1, x0))[k]


def _kick(moments: Vec, omega: Vec, impulse: Vec | None) -> Vec:
    """``ω ← I⁻¹ (I ω + impulse)`` with q fixed.

    A torque-free kick still rounds through ``I ω`` and back, as the general path does: that
    rounding walks ``|L|``, and skipping it would part the two paths by ~1e-13 in 100 steps.
    """
    if impulse is None:
        return tuple(m * w / m for m, w in zip(moments, omega, strict=True))
    return tuple((m * w + j) / m for m, w, j in zip(moments, omega, impulse, strict=True))


def no_squish_step(
    torque: SoaTorque, moments: Vec, t: Any, t_next: Any, q: Quat, omega: Vec, tau: Vec | None
) -> tuple[Quat, Vec, Vec | None]:
    """NO_SQUISH (Miller, Eleftheriou, Pattnaik, Ndirango, Newns & Martyna, J. Chem. Phys. 116,
    8649 (2002)): half kick, free rotor about axes 3, 2, 1, 2, 3, half kick.

    ``tau`` is the torque at the step's start (the previous step's closing torque, first same
    as last); the returned torque, at ``(t_next, q₁, ω after the rotor)``, serves the next step.
    The rotor acts on ``(q, p)``, ``p = 2 q ⊗ [0, I ω]``: sub-step k over ``δ`` is
    ``ζ = δ pᵀ P_k q / (4 I_k)``, ``(q, p) ← cos ζ (q, p) + sin ζ (P_k q, P_k p)``.
    """
    h = (t_next - t).astype(omega[0].dtype)
    half = None if tau is None else tuple((h / 2) * x for x in tau)
    omega = _kick(moments, omega, half)
    p = tuple(
        2 * x
        for x in multiply(
            q, (jnp.zeros_like(omega[0]), *(m * w for m, w in zip(moments, omega, strict=True)))
        )
    )
    for k, fraction in _ROTOR:
        p_q, p_p = _times_axis(q, k), _times_axis(p, k)
        delta = h * fraction
        dot = p[0] * p_q[0] + p[1] * p_q[1] + p[2] * p_q[2] + p[3] * p_q[3]
        zeta = delta * dot / (4 * moments[k])
        # Materialise (sin ζ, cos ζ): XLA would otherwise recompute them (and every earlier
        # sub-step) inside each of the eight fused outputs.
        sin, cos = lax.optimization_barrier(sincos(zeta))
        q = tuple(cos * a + sin * b for a, b in zip(q, p_q, strict=True))
        p = tuple(cos * a + sin * b for a, b in zip(p, p_p, strict=True))
    omega = tuple(x / (2 * m) for x, m in zip(multiply(conjugate(q), p)[1:], moments, strict=True))
    tau = torque(t_next, q, omega)
    half = None if tau is None else tuple((h / 2) * x for x in tau)
    return q, _kick(moments, omega, half), tau

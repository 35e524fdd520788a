"""One step of each fast-path scheme on structure-of-arrays components.

RK4 follows ``spinax.Renormalise(spinax.solvers.RK4())`` operation for operation; NO_SQUISH is
``spinax.solvers.NoSquish()``'s map in fewer variables (equal to round-off).
"""

from typing import Any

from ._soa import (
    EulerCoefficients,
    Quat,
    Vec,
    euler_equations,
    product,
    sincos,
    times_pure,
)
from ._torque import SoaTorque

# Miller et al.'s free-rotor sequence: body axis (0-based) and fraction of the step.
_ROTOR = ((2, 0.5), (1, 0.5), (0, 1.0), (1, 0.5), (2, 0.5))


def rk4_step(
    torque: SoaTorque, euler: EulerCoefficients, t: Any, t_next: Any, q: Quat, omega: Vec
) -> tuple[Quat, Vec]:
    """Classical RK4 on ``y = (q, ω) ∈ R⁷``; the caller projects ``q ← q / |q|`` afterwards.

    With ``h = t_next − t``: ``fᵢ = f(t + cᵢ h, y + h Σⱼ aᵢⱼ fⱼ)``,
    ``y₁ = y + (h/6)(f₁ + 2f₂ + 2f₃ + f₄)``, ``f = (½ q ⊗ [0, ω], I⁻¹(T − ω × I ω))``
    (Kutta, Z. Math. Phys. 46, 435 (1901)); four torque evaluations. The projection is
    Hairer, Lubich & Wanner, *Geometric Numerical Integration* (2006), §IV.4. Written out
    rather than through a tableau so that XLA sees the sparse coefficients (diffrax's generic
    stage sums are what performance.md found slow).

    Returns the step's ``(q₁, ω₁)`` before the projection. The fast path projects at the start
    of the next step (or when it saves), the same operations in the same order as projecting
    at the end: XLA:CPU has no multi-output loop fusion, so a projection at the end would be
    one more fused loop recomputing the whole step (the norm needs all four components).
    """
    span = t_next - t
    h = span.astype(omega[0].dtype)
    y0 = (*q, *omega)

    # f = (½ g, ω̇) with g = q ⊗ [0, ω]: the ½ goes into q's stage weights, which is exact (a
    # power of two), so the numbers are the general path's while each stage saves 4 products.
    def f(t_stage, y):
        qs, ws = y[:4], y[4:]
        return (*times_pure(qs, ws), *euler_equations(euler, ws, torque(t_stage, qs, ws)))

    def weights(a):
        return (a / 2,) * 4 + (a,) * 3

    def shifted(a, k):
        return tuple(y + w * b for y, w, b in zip(y0, weights(a), k, strict=True))

    f1 = f(t, y0)
    f2 = f(t + 0.5 * span, shifted(0.5 * h, f1))
    f3 = f(t + 0.5 * span, shifted(0.5 * h, f2))
    f4 = f(t_next, shifted(h, f3))
    y1 = tuple(
        y + w * (a + 2 * b + 2 * c + d)
        for y, w, a, b, c, d in zip(y0, weights(h / 6), f1, f2, f3, f4, strict=True)
    )
    return y1[:4], y1[4:]


def _times_axis(x: Quat, k: int) -> Quat:
    """``P_k x = x ⊗ [0, e_k]`` (Miller et al.'s permutations), k = 0, 1, 2."""
    x0, x1, x2, x3 = x
    return ((-x1, x0, x3, -x2), (-x2, -x3, x0, x1), (-x3, x2, -x1, x0))[k]


def no_squish_step(
    torque: SoaTorque,
    inverse: Vec,
    t: Any,
    t_next: Any,
    q: Quat,
    momentum: Vec,
    tau: Vec | None,
) -> tuple[Quat, Vec, Vec | None]:
    """NO_SQUISH (Miller, Eleftheriou, Pattnaik, Ndirango, Newns & Martyna, J. Chem. Phys. 116,
    8649 (2002)): half kick, free rotor about axes 3, 2, 1, 2, 3, half kick.

    On ``(q, L)``, ``L = I ω`` the body angular momentum, with ``inverse = 1/I``. ``tau`` is
    the torque at the step's start (the previous step's closing torque, first same as last);
    the returned torque, at ``(t_next, q₁, ω after the rotor)``, serves the next step.

    The general path (``spinax.solvers.NoSquish``) runs the rotor on Miller's ``(q, p)``,
    ``p = 2 q ⊗ [0, L]``: sub-step k over ``δ`` turns both by ``ζ = δ pᵀ P_k q / (4 I_k)``.
    On ``(q, L)`` the same map takes fewer numbers: ``pᵀ P_k q = 2 L_k``, so
    ``ζ = δ L_k / (2 I_k)``, ``q ← cos ζ q + sin ζ P_k q``, and ``L`` turns about ``e_k`` by
    ``−2ζ``: ``(L_i, L_j) ← (c L_i + s L_j, c L_j − s L_i)``, ``c = cos 2ζ``, ``s = sin 2ζ``,
    ``(k, i, j)`` cyclic. Six components move per sub-step instead of eight, and carrying
    ``L`` rather than ω lets XLA keep the rotor's momenta between its fused loops instead of
    recomputing every sub-step in each output (2× on XLA:CPU, docs/benchmarks.md). Equal to
    the general path to round-off (tests/test_fast.py).
    """
    h = (t_next - t).astype(momentum[0].dtype)
    if tau is not None:
        momentum = tuple(x + (h / 2) * j for x, j in zip(momentum, tau, strict=True))
    for k, fraction in _ROTOR:
        zeta = (h * (fraction / 2)) * momentum[k] * inverse[k]
        sin, cos = sincos(zeta)
        q = tuple(cos * a + sin * b for a, b in zip(q, _times_axis(q, k), strict=True))
        sin_2, cos_2 = 2 * sin * cos, cos * cos - sin * sin
        i, j = (k + 1) % 3, (k + 2) % 3
        turned = list(momentum)
        turned[i] = cos_2 * momentum[i] + sin_2 * momentum[j]
        turned[j] = cos_2 * momentum[j] - sin_2 * momentum[i]
        momentum = tuple(turned)
    tau = torque(t_next, q, product(inverse, momentum))
    if tau is not None:
        momentum = tuple(x + (h / 2) * j for x, j in zip(momentum, tau, strict=True))
    return q, momentum, tau

"""Runge–Kutta–Munthe-Kaas steps driven by a diffrax Butcher tableau."""

from typing import Any

import diffrax as dfx
import jax.numpy as jnp
import numpy as np

from ..models import State
from ._base import omega_dot, step_size
from ._lie import dexpinv, translate


def _weighted_sum(h, weights, ks, zero):
    """``h Σⱼ wⱼ kⱼ``, skipping zero weights (they cost a pass over the batch each)."""
    return sum((h * float(w) * k for w, k in zip(weights, ks, strict=True) if w != 0), zero)


def rkmk_step(
    tableau: dfx.ButcherTableau, terms, t0, t1, y0: State, args: Any
) -> tuple[State, State | None]:
    """One RKMK step of an explicit tableau on ``(q, ω) ∈ S³ × R³``, and its embedded error.

    Stage ``i`` sits at ``(q₀ ⊗ Exp(σᵢ), ω₀ + δᵢ)`` with ``(σᵢ, δᵢ) = h Σⱼ aᵢⱼ kⱼ`` and
    ``kⱼ = (dexp⁻¹_{−σⱼ}(ωⱼ), ω̇ⱼ)``; the step is the same sum with the weights ``b``
    (Munthe-Kaas, Appl. Numer. Math. 29, 115 (1999), transcribed to the right
    action). With the exact dexp⁻¹ of so(3) the method has the order of the tableau.

    The error is ``h Σⱼ eⱼ kⱼ`` (``e = tableau.b_error``), a tangent-space vector: the
    rotation-vector gap between the two embedded solutions sits in slots 1-3 of the quaternion
    leaf (slot 0 is zero) and the ω gap in the ω leaf, so diffrax's controllers weigh it like
    any other component. It is ``None`` when the tableau's error weights are all zero.
    """
    h = step_size(terms, t0, t1, y0.omega)
    c = np.concatenate([[0.0], tableau.c])
    zero = jnp.zeros_like(y0.omega)
    ks_sigma, ks_omega = [], []
    for i, c_i in enumerate(c):
        if i == 0:
            q_i, omega_i, k_sigma = y0.q, y0.omega, y0.omega
        else:
            a = tableau.a_lower[i - 1]
            sigma = _weighted_sum(h, a, ks_sigma, zero)
            omega_i = y0.omega + _weighted_sum(h, a, ks_omega, zero)
            q_i, k_sigma = translate(y0.q, sigma), dexpinv(sigma, omega_i)
        ks_sigma.append(k_sigma)
        ks_omega.append(omega_dot(terms, t0 + float(c_i) * (t1 - t0), q_i, omega_i, args))

    sigma1 = _weighted_sum(h, tableau.b_sol, ks_sigma, zero)
    y1 = State(translate(y0.q, sigma1), y0.omega + _weighted_sum(h, tableau.b_sol, ks_omega, zero))
    if not np.any(tableau.b_error):
        return y1, None
    sigma_error = _weighted_sum(h, tableau.b_error, ks_sigma, zero)
    q_error = jnp.concatenate([jnp.zeros_like(sigma_error[..., :1]), sigma_error], axis=-1)
    return y1, State(q_error, _weighted_sum(h, tableau.b_error, ks_omega, zero))

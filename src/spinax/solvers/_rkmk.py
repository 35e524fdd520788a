"""Runge–Kutta–Munthe-Kaas steps driven by a diffrax Butcher tableau."""

from typing import Any

import diffrax as dfx
import jax.numpy as jnp
import numpy as np

from .._components import Vec, add
from ..models import ComponentState
from ._base import body_at, step_size
from ._lie import dexpinv, translate


def _weighted_sum(h, weights, ks: list[Vec]) -> Vec:
    """``h Σⱼ wⱼ kⱼ`` componentwise, skipping zero weights (each costs a pass over the batch).

    ``weights`` must have a nonzero entry.
    """
    terms = [(h * float(w), k) for w, k in zip(weights, ks, strict=True) if w != 0]
    total = tuple(terms[0][0] * x for x in terms[0][1])
    for hw, k in terms[1:]:
        total = tuple(a + hw * x for a, x in zip(total, k, strict=True))
    return total


def rkmk_step(
    tableau: dfx.ButcherTableau, terms, t0, t1, y0: ComponentState, args: Any
) -> tuple[ComponentState, ComponentState | None]:
    """One RKMK step of an explicit tableau on ``(q, ω) ∈ S³ × R³``, and its embedded error.

    Stage ``i`` sits at ``(q₀ ⊗ Exp(σᵢ), ω₀ + δᵢ)`` with ``(σᵢ, δᵢ) = h Σⱼ aᵢⱼ kⱼ`` and
    ``kⱼ = (dexp⁻¹_{−σⱼ}(ωⱼ), ω̇ⱼ)``; the step is the same sum with the weights ``b``
    (Munthe-Kaas, Appl. Numer. Math. 29, 115 (1999), transcribed to the right
    action). With the exact dexp⁻¹ of so(3) the method has the order of the tableau.

    The error is ``h Σⱼ eⱼ kⱼ`` (``e = tableau.b_error``), a tangent-space vector as a
    ``ComponentState``: the rotation-vector gap between the two embedded solutions in q's
    components 1-3 (component 0 is zero) and the ω gap in ω's, so diffrax's controllers weigh
    it like any other component. It is ``None`` when the tableau's error weights are all zero.
    """
    body, t_start = body_at(terms, t0)
    h = step_size(terms, t0, t1, y0)
    ks_sigma, ks_omega = [], []
    for i, c_i in enumerate(np.concatenate([[0.0], tableau.c])):
        if i == 0:
            t_i, q_i, omega_i, k_sigma = t_start, y0.q, y0.omega, y0.omega
        else:
            a = tableau.a_lower[i - 1]
            sigma = _weighted_sum(h, a, ks_sigma)
            omega_i = add(y0.omega, _weighted_sum(h, a, ks_omega))
            q_i, k_sigma = translate(y0.q, sigma), dexpinv(sigma, omega_i)
            t_i = body_at(terms, t0 + float(c_i) * (t1 - t0))[1]
        ks_sigma.append(k_sigma)
        ks_omega.append(body.omega_dot(t_i, q_i, omega_i, args))

    q1 = translate(y0.q, _weighted_sum(h, tableau.b_sol, ks_sigma))
    y1 = ComponentState(q1, add(y0.omega, _weighted_sum(h, tableau.b_sol, ks_omega)))
    if not np.any(tableau.b_error):
        return y1, None
    sigma_error = _weighted_sum(h, tableau.b_error, ks_sigma)
    q_error = (jnp.zeros_like(sigma_error[0]), *sigma_error)
    return y1, ComponentState(q_error, _weighted_sum(h, tableau.b_error, ks_omega))

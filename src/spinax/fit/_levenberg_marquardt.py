"""Levenberg-Marquardt on a flat parameter vector, one Jacobian evaluation per iteration.

Each iteration evaluates the residuals and their Jacobian ``(r, J)`` at a trial point (one
forward-mode pass through the ODE solve). A trial that lowers ``½|r|²`` is accepted and the
damping ``λ`` falls; otherwise ``λ`` rises and the next trial is computed from the last accepted
``(r, J)``. The step is Marquardt's scaled one,
``(JᵀJ + λ diag(JᵀJ)) δ = −Jᵀ r`` (D. W. Marquardt, SIAM J. Appl. Math. 11, 431 (1963); update
factors as in J. Nocedal, S. J. Wright, *Numerical Optimization*, 2nd ed., §10.3). Keeping the
accepted point's ``(r, J)`` means the solve is traced once, and the Jacobian at the optimum,
which the Fisher information needs, comes for free.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int


def levenberg_marquardt(
    residuals_and_jacobian: Callable[[Array], tuple[Array, Array]],
    theta: Float[Array, " p"],
    rows: Float[Array, " m"],
    *,
    max_steps: int,
    xtol: float,
) -> tuple[Array, Array, Array, Array, Int[Array, ""], Bool[Array, ""]]:
    """Minimise ``½ Σ_i w_i r_i(θ)²`` over the rows selected by ``w = rows`` (0 or 1).

    Args:
        residuals_and_jacobian: ``θ -> (r (m,), J (m, p))``.
        theta: the starting point.
        rows: the weight of each residual row (the horizon of a continuation stage).
        max_steps: the number of Jacobian evaluations allowed.
        xtol: stop when the next step is below ``xtol (|θ|_∞ + xtol)`` in max norm.

    Returns:
        ``(θ, r, J, r at the start, steps, converged)``: the best point found with its full
        (unselected) residuals and Jacobian.
    """
    r_shape, j_shape = jax.eval_shape(residuals_and_jacobian, theta)
    dtype = theta.dtype

    def next_trial(theta, r, jac, damping):
        jac = rows[:, None] * jac
        normal = jac.T @ jac
        scale = jnp.diagonal(normal)
        scale = jnp.maximum(scale, 1e-12 * jnp.max(scale))
        step = jnp.linalg.solve(normal + damping * jnp.diag(scale), -(jac.T @ (rows * r)))
        small = jnp.max(jnp.abs(step)) <= xtol * (jnp.max(jnp.abs(theta)) + xtol)
        return theta + step, small

    def cond(carry):
        steps, done = carry[-2:]
        return (~done) & (steps < max_steps)

    def body(carry):
        theta, r, jac, cost, r0, trial, damping, steps, _ = carry
        r_trial, j_trial = residuals_and_jacobian(trial)
        cost_trial = 0.5 * jnp.sum((rows * r_trial) ** 2)
        r0 = jnp.where(steps == 0, r_trial, r0)
        accept = cost_trial < cost  # False for NaN
        theta = jnp.where(accept, trial, theta)
        r = jnp.where(accept, r_trial, r)
        jac = jnp.where(accept, j_trial, jac)
        cost = jnp.where(accept, cost_trial, cost)
        damping = jnp.clip(jnp.where(accept, damping / 3, damping * 4), 1e-10, 1e10)
        trial, small = next_trial(theta, r, jac, damping)
        # A failed first evaluation (NaN at the guess) stops at once: nothing to improve from.
        done = small | ~jnp.isfinite(cost)
        return theta, r, jac, cost, r0, trial, damping, steps + 1, done

    # The first iteration evaluates the starting point itself (cost = ∞ accepts it), so the
    # solve appears once in the compiled loop.
    nan_r = jnp.full(r_shape.shape, jnp.nan, dtype)
    init = (
        theta,
        nan_r,
        jnp.full(j_shape.shape, jnp.nan, dtype),
        jnp.asarray(jnp.inf, dtype),
        nan_r,
        theta,
        jnp.asarray(1e-3, dtype),
        jnp.zeros((), int),
        jnp.asarray(False),
    )
    theta, r, jac, _, r0, _, _, steps, done = jax.lax.while_loop(cond, body, init)
    return theta, r, jac, r0, steps, done

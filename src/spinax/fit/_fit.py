"""``fit``: identify inertia, torque and initial state from observed motion.

Two stages, both for one body or for a batch of bodies (each its own parameters) in one compiled
program: an optax optimiser for ``steps`` steps (global progress from a poor guess), then a
Levenberg-Marquardt polish of the residuals (``_levenberg_marquardt``), which converges
quadratically on the near-zero residuals of good data and reaches the 1e-6 accuracies a
first-order optimiser cannot; its Jacobian at the optimum gives the Fisher information. When the
data determine only the ratios of the inertia
(torque-free motion), the fitted inertia is rescaled so that its trace equals the initial
guess's (``_identifiability``), which leaves every prediction unchanged.
"""

import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
from jax.flatten_util import ravel_pytree
from jaxtyping import Array, Bool, Float, Int

from ._data import Observations, bodies_leading
from ._identifiability import (
    Identifiability,
    _analyse,
    _reported_names,
    default_threshold,
    warn_if_deficient,
)
from ._levenberg_marquardt import levenberg_marquardt
from ._losses import Loss, as_loss
from ._model import Model, Simulation
from ._residuals import loss_and_gradient, over_bodies, residuals_and_jacobian

DEFAULT_OPTIMIZER = optax.adam(1e-2)


class Diagnostics(eqx.Module):
    """How the fit went (arrays have a leading axis N for a batch).

    Attributes:
        initial_loss: loss of the starting model.
        loss: loss of the fitted model.
        polish_steps: Levenberg-Marquardt iterations (Jacobian evaluations) over all stages.
        polish_converged: whether the polish met its tolerances within its step budget.
        identifiability: Fisher information, rank, scale degeneracy and standard errors.
    """

    initial_loss: Float[Array, "*batch"]
    loss: Float[Array, "*batch"]
    polish_steps: Int[Array, "*batch"]
    polish_converged: Bool[Array, "*batch"]
    identifiability: Identifiability


class FitResult(eqx.Module):
    """What ``fit`` returns; ``print(result)`` shows its ``summary()``.

    Attributes:
        model: the fitted model.
        loss_history: the loss before each optimiser step, ``(steps, *batch)``.
        diagnostics: see ``Diagnostics``.
    """

    model: Model
    loss_history: Float[Array, "steps ..."]
    diagnostics: Diagnostics

    def summary(self, index: int | None = None, *, bodies: int = 3) -> str:
        """A readable report: the loss before and after, the polish, and each fitted
        quantity with its standard error (``Identifiability.summary``).

        Args:
            index: one body of a batch; default all of them, up to ``bodies``.
            bodies: how many bodies of a batch to show when ``index`` is ``None``.
        """
        d = self.diagnostics
        batch = np.shape(d.loss)
        if index is not None or not batch:
            pick = (lambda x: np.asarray(x)) if index is None else (lambda x: np.asarray(x)[index])
            converged = "converged" if bool(pick(d.polish_converged)) else "not converged"
            head = (
                f"loss {float(pick(d.initial_loss)):.3e} -> {float(pick(d.loss)):.3e} "
                f"({self.loss_history.shape[0]} optimiser steps, Levenberg-Marquardt polish: "
                f"{int(pick(d.polish_steps))} steps, {converged})"
            )
            return head + "\n" + d.identifiability.summary(index)
        n = batch[0]
        parts = [f"FitResult of {n} bodies"]
        for k in range(min(n, bodies)):
            parts.append(f"body {k}: " + self.summary(k))
        if n > bodies:
            parts.append(f"... {n - bodies} more bodies: result.summary(index) shows one")
        return "\n".join(parts)

    def __repr__(self) -> str:
        if any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves(self)):
            return eqx.tree_pformat(self)  # inside a transformation: no values to show
        if not np.shape(self.diagnostics.loss):
            return "FitResult: " + self.summary()
        return self.summary()

    __str__ = __repr__


@eqx.filter_jit
def _optimiser_step(free, fixed, opt_state, data, loss, simulation, optimizer, batched):
    values, gradient = over_bodies(loss_and_gradient, batched)(free, fixed, data, loss, simulation)
    # optax mixes int32 step counts with floats (bias corrections): not strict-promotion safe.
    with jax.numpy_dtype_promotion("standard"):
        updates, opt_state = optimizer.update(gradient, opt_state, free)
    return eqx.apply_updates(free, updates), opt_state, values


def _polish(evaluate, theta, data, stages, max_steps, xtol):
    """Levenberg-Marquardt directly on the whole horizon and, with ``stages = K > 1``, also by
    continuation over growing horizons; the result with the lower full-horizon cost is kept.

    Continuation: stage k fits the observations up to ``t0 + (k/K)(t_end − t0)``, starting where
    stage k−1 ended. Over a short horizon the predicted orientations stay close to the data,
    where the loss is nearly quadratic in the parameters; the full horizon alone has local
    minima (orientation errors that wrap around). Neither route always wins (measured from
    30%-off starts: direct alone missed 14 of 256 random bodies, continuation with K = 4 none
    of those but 1 of another 16 that direct fitted), hence both. The direct pass is stage 0
    of one loop, so the solve is traced once.
    """
    r_shape, j_shape = jax.eval_shape(evaluate, theta)
    per_observation = r_shape.shape[0] // data.t.shape[-1]
    t = data.t
    dtype = theta.dtype
    start = theta

    def full_cost(r):
        return jnp.where(jnp.all(jnp.isfinite(r)), jnp.sum(r * r), jnp.inf)

    def stage(k, carry):
        best, current, r0, steps = carry
        horizon = t[0] + (t[-1] - t[0]) * k / stages
        horizon = jnp.where((k == 0) | (k == stages), jnp.inf, horizon)
        rows = jnp.repeat(t <= horizon, per_observation).astype(dtype)
        origin = jnp.where(k <= 1, start, current)
        theta, r, jac, r_start, taken, converged = levenberg_marquardt(
            evaluate, origin, rows, max_steps=max_steps, xtol=xtol
        )
        r0 = jnp.where(k == 0, r_start, r0)
        finished = (theta, r, jac, converged)
        better = ((k == 0) | (k == stages)) & (full_cost(r) < full_cost(best[1]))
        best = jax.tree.map(lambda new, old: jnp.where(better, new, old), finished, best)
        return best, theta, r0, steps + taken

    nan_r = jnp.full(r_shape.shape, jnp.nan, dtype)
    nan_j = jnp.full(j_shape.shape, jnp.nan, dtype)
    init = ((theta, nan_r, nan_j, jnp.asarray(False)), theta, nan_r, jnp.zeros((), int))
    passes = 1 if stages == 1 else stages + 1
    (theta, r, jac, converged), _, r0, steps = jax.lax.fori_loop(0, passes, stage, init)
    return theta, r, jac, r0, steps, converged


def _finish_one(free, fixed, data, loss, simulation, reference_trace, config):
    stages, max_steps, xtol, noise, rank_rtol, scale_tolerance = config
    theta, unravel = ravel_pytree(free)
    evaluate = residuals_and_jacobian(unravel, fixed, data, loss, simulation)
    if stages:
        theta, r, jac, r0, steps, converged = _polish(
            evaluate, theta, data, stages, max_steps, xtol
        )
    else:
        r, jac = evaluate(theta)
        r0, steps, converged = r, jnp.zeros((), int), jnp.asarray(False)
    theta, report = _analyse(
        theta, unravel, fixed, r, jac, data, noise, rank_rtol, scale_tolerance, reference_trace
    )
    return unravel(theta), loss.reduce(r0, data), loss.reduce(r, data), steps, converged, report


@eqx.filter_jit
def _finish(free, fixed, data, loss, simulation, reference_trace, config, batched):
    fn = lambda f, x, d, lo, s, tr: _finish_one(f, x, d, lo, s, tr, config)
    if batched:
        mapped = eqx.if_array(0)
        fn = eqx.filter_vmap(fn, in_axes=(mapped, mapped, mapped, None, None, 0))
    return fn(free, fixed, data, loss, simulation, reference_trace)


def _progress_bar(steps: int, enabled: bool):
    if not enabled or steps == 0:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm is optional: no bar, same result
        return None
    return tqdm(total=steps, desc="spinax.fit", unit="step")


def fit(
    model: Model,
    data: Observations,
    *,
    loss: Loss | str = "chordal",
    optimizer: optax.GradientTransformation = DEFAULT_OPTIMIZER,
    steps: int = 200,
    polish: bool = True,
    stages: int = 4,
    polish_steps: int = 50,
    xtol: float | None = None,
    noise: float | None = None,
    solver=None,
    stepsize_controller=None,
    dt0: float | None = None,
    adjoint=None,
    max_steps: int = 16**3,
    progress: bool = True,
) -> FitResult:
    """Fit the free parts of ``model`` to ``data``.

    Args:
        model: the starting model (its values are the initial guess); a batch of N bodies has
            leading axis N on every array, and ``data`` then holds N bodies too.
        data: the observations (``Observations``).
        loss: ``"chordal"`` (``1 − ⟨q, q̂⟩²``), ``"geodesic"`` (``θ²``) or a ``Loss``.
        optimizer: the optax optimiser of the first stage (default ``optax.adam(1e-2)``; pass
            the same object again to reuse the compiled step).
        steps: number of optimiser steps (0: polish only).
        polish: finish with Levenberg-Marquardt on the residuals.
        stages: ``K``; besides fitting the whole time span at once, the polish also fits
            growing horizons ``1/K, 2/K, ..., 1`` of it (continuation) and keeps the better
            result (``_polish``), which avoids most local minima; 1: the whole span only.
        polish_steps: its budget of Jacobian evaluations per stage.
        xtol: it stops when a step is below ``xtol (|θ|_∞ + xtol)`` (raw parameters);
            default 1e-12 in float64, 1e-5 in float32.
        noise: ``σ`` of each residual component for the standard errors: the orientation
            noise (rad per axis) where q is observed, the gyroscope's noise (rad/s) for ω
            alone (with ``Loss.omega_weight`` 1, the default); ``None`` estimates it from the
            residuals.
        solver, stepsize_controller, dt0, adjoint, max_steps: the simulation
            (``Simulation``); ``adjoint`` only affects the optimiser stage (``ForwardMode``
            default; the polish and the Fisher information always use forward mode).
        progress: show a tqdm bar with the current loss (if tqdm is installed).

    Returns:
        ``FitResult(model, loss_history, diagnostics)``.

    Raises:
        ValueError: if ``data`` is not ``Observations`` or the batch shapes differ, a body has
            fewer observed residual components (3 per observed orientation or ω) than free
            parameters, or the gyroscope's bias is fitted without observed ω.

    Warns:
        IdentifiabilityWarning: where the data do not determine every fitted quantity beyond
            the inertia's scale (constant or zero ω, an orientation from ω alone).
    """
    if not isinstance(data, Observations):
        raise ValueError(f"fit: data must be spinax.fit.Observations; got {type(data)}")
    if not isinstance(model, Model):
        raise ValueError(f"fit: model must be spinax.fit.Model; got {type(model)}")
    if model.batch_shape != data.batch_shape:
        raise ValueError(
            f"fit: the model's batch shape {model.batch_shape} differs from the data's "
            f"{data.batch_shape}"
        )
    if len(data.batch_shape) > 1:
        raise ValueError(f"fit: at most one batch axis; got {data.batch_shape}")
    loss = as_loss(loss)
    defaults = Simulation()
    simulation = Simulation(
        solver=defaults.solver if solver is None else solver,
        stepsize_controller=(
            defaults.stepsize_controller if stepsize_controller is None else stepsize_controller
        ),
        dt0=dt0,
        adjoint=defaults.adjoint if adjoint is None else adjoint,
        max_steps=max_steps,
    )
    batched = data.batch_shape != ()
    free, fixed = eqx.partition(model, model.free())
    if not jax.tree.leaves(free):
        raise ValueError("fit: the model has no free parameters (every fit_* flag is False)")
    if model.fit_gyro_bias and data.omega is None:
        raise ValueError("fit: fit_gyro_bias needs observed angular velocities (data.omega)")
    parameters = ravel_pytree(free)[0].size // max(int(np.prod(data.batch_shape)), 1)
    components = np.atleast_1d(np.asarray(data.components))
    if np.any(components < parameters):
        body = int(np.argmin(components))
        raise ValueError(
            f"fit: too few observations: {int(components[body])} observed residual components "
            f"(3 per observed orientation or ω sample){f' in body {body}' if batched else ''} "
            f"for {parameters} free parameters"
        )
    per_body = bodies_leading(data)  # what the fit maps over: one body's (T, ...) each
    reference_trace = jnp.trace(model.inertia.tensor(), axis1=-2, axis2=-1)

    history = []
    with jax.numpy_dtype_promotion("standard"):
        opt_state = optimizer.init(free) if steps else None
    bar = _progress_bar(steps, progress)
    for _ in range(steps):
        free, opt_state, values = _optimiser_step(
            free, fixed, opt_state, per_body, loss, simulation, optimizer, batched
        )
        history.append(values)
        if bar is not None:
            bar.update()
            bar.set_postfix(loss=f"{float(jnp.mean(values)):.3e}")
    if bar is not None:
        bar.close()
    shape = (0, *data.batch_shape)
    loss_history = jnp.stack(history) if history else jnp.zeros(shape, data.t.dtype)

    if polish and stages < 1:
        raise ValueError(f"fit: stages must be >= 1; got {stages}")
    if xtol is None:
        xtol = 1e-12 if data.t.dtype == jnp.float64 else 1e-5
    threshold = default_threshold(data.t.dtype)
    config = (stages if polish else 0, polish_steps, xtol, noise, threshold, threshold)
    free, initial, final, polish_count, converged, report = _finish(
        free, fixed, per_body, loss, simulation.forward(), reference_trace, config, batched
    )
    single = jax.tree.map(lambda x: x[0], model) if batched else model
    identifiability = Identifiability(
        names=_reported_names(single), noise_estimated=noise is None, **report
    )
    warn_if_deficient(identifiability)
    if history:
        initial = loss_history[0]
    if not np.all(np.isfinite(np.asarray(final))):
        warnings.warn(
            "spinax.fit: the fit failed: the loss is not finite for bodies "
            f"{np.flatnonzero(~np.isfinite(np.atleast_1d(np.asarray(final)))).tolist()} because "
            "their predictions are NaN (the solve failed: max_steps reached, or tolerances below "
            "the dtype's precision), so their parameters are not fitted; check the initial "
            "guess, the solver's max_steps and its tolerances",
            RuntimeWarning,
            stacklevel=2,
        )
    diagnostics = Diagnostics(initial, final, polish_count, converged, identifiability)
    return FitResult(eqx.combine(free, fixed), loss_history, diagnostics)

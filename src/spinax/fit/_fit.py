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

from ._data import Observations
from ._identifiability import Identifiability, _analyse, _reported_names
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
        polish_steps: Levenberg-Marquardt steps taken (0 without a polish).
        polish_converged: whether the polish met its tolerances within its step budget.
        identifiability: Fisher information, rank, scale degeneracy and standard errors.
    """

    initial_loss: Float[Array, "*batch"]
    loss: Float[Array, "*batch"]
    polish_steps: Int[Array, "*batch"]
    polish_converged: Bool[Array, "*batch"]
    identifiability: Identifiability


class FitResult(eqx.Module):
    """What ``fit`` returns.

    Attributes:
        model: the fitted model.
        loss_history: the loss before each optimiser step, ``(steps, *batch)``.
        diagnostics: see ``Diagnostics``.
    """

    model: Model
    loss_history: Float[Array, "steps ..."]
    diagnostics: Diagnostics


@eqx.filter_jit
def _optimiser_step(free, fixed, opt_state, data, loss, simulation, optimizer, batched):
    values, gradient = over_bodies(loss_and_gradient, batched)(free, fixed, data, loss, simulation)
    # optax mixes int32 step counts with floats (bias corrections): not strict-promotion safe.
    with jax.numpy_dtype_promotion("standard"):
        updates, opt_state = optimizer.update(gradient, opt_state, free)
    return eqx.apply_updates(free, updates), opt_state, values


def _finish_one(free, fixed, data, loss, simulation, reference_trace, config):
    polish, max_steps, xtol, noise, rank_rtol, scale_tolerance = config
    theta, unravel = ravel_pytree(free)
    evaluate = residuals_and_jacobian(unravel, fixed, data, loss, simulation)
    if polish:
        theta, r, jac, cost0, steps, converged = levenberg_marquardt(
            evaluate, theta, max_steps=max_steps, xtol=xtol
        )
        initial = loss.reduce(jnp.sqrt(2 * cost0), data)  # |r0|² = 2 cost0
    else:
        r, jac = evaluate(theta)
        initial = loss.reduce(r, data)
        steps, converged = jnp.zeros((), int), jnp.asarray(False)
    theta, report = _analyse(
        theta, unravel, fixed, r, jac, data, noise, rank_rtol, scale_tolerance, reference_trace
    )
    return unravel(theta), initial, loss.reduce(r, data), steps, converged, report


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
    polish_steps: int = 50,
    xtol: float = 1e-12,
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
        polish_steps: its budget of Jacobian evaluations.
        xtol: it stops when a step is below ``xtol (|θ|_∞ + xtol)`` (raw parameters).
        noise: orientation noise ``σ`` (rad per axis) for the standard errors; ``None``
            estimates it from the residuals.
        solver, stepsize_controller, dt0, adjoint, max_steps: the simulation
            (``Simulation``); ``adjoint`` only affects the optimiser stage (``ForwardMode``
            default; the polish and the Fisher information always use forward mode).
        progress: show a tqdm bar with the current loss (if tqdm is installed).

    Returns:
        ``FitResult(model, loss_history, diagnostics)``.

    Raises:
        ValueError: if ``data`` is not ``Observations`` or the batch shapes differ.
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
    reference_trace = jnp.trace(model.inertia.tensor(), axis1=-2, axis2=-1)

    history = []
    with jax.numpy_dtype_promotion("standard"):
        opt_state = optimizer.init(free) if steps else None
    bar = _progress_bar(steps, progress)
    for _ in range(steps):
        free, opt_state, values = _optimiser_step(
            free, fixed, opt_state, data, loss, simulation, optimizer, batched
        )
        history.append(values)
        if bar is not None:
            bar.update()
            bar.set_postfix(loss=f"{float(jnp.mean(values)):.3e}")
    if bar is not None:
        bar.close()
    shape = (0, *data.batch_shape)
    loss_history = jnp.stack(history) if history else jnp.zeros(shape, data.q.dtype)

    config = (polish, polish_steps, xtol, noise, 1e-8, 1e-8)
    free, initial, final, polish_count, converged, report = _finish(
        free, fixed, data, loss, simulation.forward(), reference_trace, config, batched
    )
    single = jax.tree.map(lambda x: x[0], model) if batched else model
    identifiability = Identifiability(
        names=_reported_names(single), noise_estimated=noise is None, **report
    )
    if history:
        initial = loss_history[0]
    if not np.all(np.isfinite(np.asarray(final))):
        warnings.warn(
            "spinax.fit: the fitted loss is not finite for bodies "
            f"{np.flatnonzero(~np.isfinite(np.atleast_1d(np.asarray(final)))).tolist()}; check "
            "the initial guess and the solver's max_steps",
            RuntimeWarning,
            stacklevel=2,
        )
    diagnostics = Diagnostics(initial, final, polish_count, converged, identifiability)
    return FitResult(eqx.combine(free, fixed), loss_history, diagnostics)

"""Residuals and losses of one body as functions of its free parameters, and their batching.

These are the pure functions every fitting and identifiability routine composes: ``free`` is the
fitted part of a ``Model`` (``eqx.partition(model, model.free())``), ``fixed`` the rest.
"""

import diffrax as dfx
import equinox as eqx
import jax

from ._losses import Loss
from ._model import Simulation, predict


def _measured(free, fixed, data, simulation: Simulation):
    """What one body's sensors should read: ``q̂`` and the gyroscope's ``ω̂ + b``."""
    model = eqx.combine(free, fixed)
    prediction = predict(model, data.t, simulation)
    return prediction.q, prediction.omega + model.gyro_bias[None, :]


def residuals(free, fixed, data, loss: Loss, simulation: Simulation):
    """Weighted residuals ``(T, k)`` of one body's predictions against its observations."""
    return loss.residuals(*_measured(free, fixed, data, simulation), data)


def loss_value(free, fixed, data, loss: Loss, simulation: Simulation):
    """The scalar loss of one body."""
    return loss(*_measured(free, fixed, data, simulation), data)


def loss_and_gradient(free, fixed, data, loss: Loss, simulation: Simulation):
    """``(loss, ∂loss/∂free)`` of one body: forward mode (``jacfwd``) when the simulation's
    adjoint is ``ForwardMode`` (cheapest for a handful of parameters), reverse mode otherwise."""

    def value(free):
        v = loss_value(free, fixed, data, loss, simulation)
        return v, v

    if isinstance(simulation.adjoint, dfx.ForwardMode):
        gradient, v = eqx.filter_jacfwd(value, has_aux=True)(free)
    else:
        gradient, v = eqx.filter_grad(value, has_aux=True)(free)
    return v, gradient


def over_bodies(fn, batched: bool):
    """``fn(free, fixed, data, *config)`` mapped over a leading body axis when ``batched``."""
    if not batched:
        return fn
    mapped = eqx.if_array(0)
    return eqx.filter_vmap(fn, in_axes=(mapped, mapped, mapped, None, None))


def residuals_and_jacobian(unravel, fixed, data, loss: Loss, simulation: Simulation):
    """``θ -> (r, J)`` for the flat free parameters ``θ`` (``unravel(θ)`` rebuilds them):
    ``r`` flattened ``(T·k,)`` and ``J = ∂r/∂θ`` by ``jax.jacfwd``, from one solve."""

    def flat_residuals(theta):
        r = residuals(unravel(theta), fixed, data, loss, simulation).reshape(-1)
        return r, r

    def evaluate(theta):
        jac, r = jax.jacfwd(flat_residuals, has_aux=True)(theta)
        return r, jac

    return evaluate

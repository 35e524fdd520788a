"""The fast path of ``integrate``: fixed-step RK4 and NO_SQUISH runs go to ``spinax.fast``.

``spinax.fast.integrate_fixed`` takes the general path's steps, operation for operation up to
round-off (tests/test_fast.py, tests/test_integrate_fast_path.py), several times faster on
batches (docs/benchmarks.md). ``integrate`` sends a run there only when nothing it asks for
needs diffrax (``fast_method``) and its times are known before tracing.
"""

from collections.abc import Callable
from typing import Any

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._renormalise import Renormalise
from ..fast import integrate_fixed
from ..fast._integrate import save_grid, whole_steps
from ..models import AbstractDiagonalInertia, RigidBody, State
from ..solvers import RK4, NoSquish
from ._representations import AbstractRepresentation, QuaternionRepresentation
from ._solution import direct_solution

_SAVE_Y = dfx.SubSaveAt(t1=True).fn  # SaveAt's default fn: save the state itself


def fast_method(
    body: RigidBody,
    t0,
    t1,
    dt0,
    solver: dfx.AbstractSolver,
    saveat: dfx.SaveAt,
    stepsize_controller: dfx.AbstractStepSizeController,
    adjoint: dfx.AbstractAdjoint,
    max_steps: int | None,
    progress_meter: dfx.AbstractProgressMeter,
    rep: AbstractRepresentation,
) -> tuple[str, tuple[float, float, float], np.ndarray, int] | None:
    """``(method, (t0, t1, dt0), save times, steps)`` if the fast path can take the run; or None.

    The run: ``Renormalise(spinax.solvers.RK4())`` or ``spinax.solvers.NoSquish()`` (one
    rotor sub-cycle); ``ConstantStepSize``; quaternions; an inertia with a principal body frame;
    ``SaveAt`` of ``t0``/``ts``/``t1`` only (no dense output, steps or ``fn``) whose times are
    equally spaced on the step grid ``t0 + k dt0``; concrete (untraced) ``t0``, ``t1``, ``dt0``
    and ``ts`` with a whole number of steps, at most ``max_steps``; a
    ``RecursiveCheckpointAdjoint`` (the default; the backward pass runs it) and no progress
    meter.
    """
    method = _method(solver)
    subs = saveat.subs
    if (
        method is None
        or type(stepsize_controller) is not dfx.ConstantStepSize
        or not isinstance(rep, QuaternionRepresentation)
        or not isinstance(body.inertia, AbstractDiagonalInertia)
        or saveat.dense
        or not isinstance(subs, dfx.SubSaveAt)
        or subs.steps
        or subs.fn is not _SAVE_Y
        or type(adjoint) is not dfx.RecursiveCheckpointAdjoint
        or not isinstance(progress_meter, dfx.NoProgressMeter)
        or dt0 is None
    ):
        return None
    try:
        t0_, t1_, dt_ = float(t0), float(t1), float(dt0)
        ts = [] if subs.ts is None else np.asarray(subs.ts, dtype=float).reshape(-1).tolist()
    except (TypeError, jax.errors.ConcretizationTypeError):  # traced
        return None
    ts = [t0_] * subs.t0 + ts + [t1_] * subs.t1
    try:
        steps = whole_steps(t1_ - t0_, dt_, "t1 − t0")
        save_grid(np.asarray(ts), t0_, dt_, steps)
    except ValueError:
        return None
    if max_steps is not None and steps > max_steps:
        return None
    return method, (t0_, t1_, dt_), np.asarray(ts), steps


def _method(solver: dfx.AbstractSolver) -> str | None:
    if isinstance(solver, Renormalise) and type(solver.solver) is RK4:
        return "rk4"
    if type(solver) is NoSquish and solver.substeps == 1:
        return "no_squish"
    return None


def fast_solution(
    body: RigidBody,
    state0: State,
    args,
    method: str,
    times: tuple[float, float, float],
    ts: np.ndarray,
    steps: int,
    general: Callable[[RigidBody, State, Any], State],
) -> dfx.Solution:
    """The fast path's result as a ``diffrax.Solution`` (``ts``, ``ys``; no interpolation).

    ``general(body, state0, args)`` is the same run's ``sol.ys`` through ``diffeqsolve``.
    Reverse-mode gradients are its gradients: the backward pass runs the general path with its
    ``RecursiveCheckpointAdjoint``, so memory stays bounded by the checkpoints rather than
    growing with the step count. Forward mode is unsupported, as for that adjoint.
    """
    ys = _solve((body, state0, args), times, method, tuple(ts.tolist()), general)
    dtype = state0.omega.dtype
    t0, t1 = (jnp.asarray(t, dtype) for t in times[:2])
    return direct_solution(t0, t1, jnp.asarray(ts, dtype), ys, f"spinax.fast ({method})", steps)


@eqx.filter_custom_vjp
def _solve(inputs, times, method, ts, general) -> State:
    body, state0, args = inputs
    t0, t1, dt = times
    return integrate_fixed(body, state0, t0, t1, dt, method=method, saveat_ts=ts, args=args)[1]


@_solve.def_fwd
def _solve_fwd(perturbed, inputs, times, method, ts, general):
    del perturbed
    return _solve.fn(inputs, times, method, ts, general), None


@_solve.def_bwd
def _solve_bwd(residuals, cotangent, perturbed, inputs, times, method, ts, general):
    del residuals, perturbed, times, method, ts
    ys, vjp = eqx.filter_vjp(lambda x: general(*x), inputs)
    # an output the loss does not use has cotangent None
    zero_if_none = lambda c, y: jnp.zeros_like(y) if c is None else c
    return vjp(jax.tree.map(zero_if_none, cotangent, ys, is_leaf=lambda c: c is None))[0]

"""``integrate_fixed``: fixed-step batched integration without diffrax's per-step machinery."""

import functools
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jaxtyping import Array, ArrayLike, Float, Real

from ..models import RigidBody, State
from ._schemes import no_squish_step, rk4_step
from ._soa import Vec, euler_coefficients, join_state, moments, normalise, product, split_state
from ._torque import soa_torque

METHODS = ("rk4", "no_squish")

# XLA:CPU's classic loop emitter vectorises RK4's long elementwise fusions better than the
# newer fusion emitters; NO_SQUISH's selects (in ``sincos``) vectorise only with the new ones.
# Both gain from 512-bit vectors on AVX-512 machines (docs/benchmarks.md). Options apply only
# when this jit is the outermost one (inside a caller's jit the caller's options rule).
CPU_COMPILER_OPTIONS = {
    "rk4": {"xla_cpu_use_fusion_emitters": False, "xla_cpu_prefer_vector_width": 512},
    "no_squish": {"xla_cpu_prefer_vector_width": 512},
}


def integrate_fixed(
    body: RigidBody,
    state0: State,
    t0: Real[ArrayLike, ""],
    t1: Real[ArrayLike, ""],
    dt: Real[ArrayLike, ""],
    *,
    method: str = "rk4",
    saveat_ts: Real[ArrayLike, " S"] | None = None,
    args: Any = None,
) -> tuple[Float[Array, " S"], State]:
    """Integrate a batch of rigid bodies with a constant step, fast.

    The same schemes as the general path, step for step: ``method="rk4"`` is
    ``spinax.Renormalise(spinax.solvers.RK4())`` (classical RK4 on ``(q, ω)``, then
    ``q ← q/|q|``; four torque evaluations per step) and ``method="no_squish"`` is
    ``spinax.solvers.NoSquish()`` (Miller et al. 2002; one torque evaluation per step).
    The state is held as seven ``(M,)`` arrays (structure of arrays), stepped by one
    ``lax.fori_loop`` per saved interval, and only the states at ``saveat_ts`` (default: ``t1``)
    are kept. Differentiable in every array of ``body``, ``state0`` and ``args`` (reverse mode
    stores each step's state; for long runs use ``spinax.integrate`` with checkpointing).

    Args:
        body: the rigid body (batch); its inertia must have a principal body frame.
        state0: initial state, batch shape ``B``.
        t0, t1: start and end time, concrete numbers (the step count is static).
        dt: the step, with the sign of ``t1 − t0``; ``(t1 − t0)/dt`` must be a whole number.
        method: ``"rk4"`` or ``"no_squish"``.
        saveat_ts: increasing (or, backwards, decreasing) save times on the step grid
            ``t0 + k dt`` and equally spaced; default ``[t1]``.
        args: passed to the torque law.

    Returns:
        ``(ts, states)``: ``ts`` of shape ``(S,)`` and a ``State`` with leading time axis,
        ``q (S, *B, 4)``, ``omega (S, *B, 3)`` (as ``diffrax.Solution.ts`` / ``.ys``).

    Raises:
        ValueError: unknown method, non-principal inertia, times that are not concrete,
            a step that does not divide the span, or save times off the grid.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not isinstance(body, RigidBody):
        raise ValueError(f"body must be a spinax.RigidBody; got {type(body).__name__}")
    if not isinstance(state0, State):
        raise ValueError(f"state0 must be a spinax.State; got {type(state0).__name__}")
    t0_, t1_, dt_ = (_concrete(x, name) for x, name in ((t0, "t0"), (t1, "t1"), (dt, "dt")))
    n_steps = whole_steps(t1_ - t0_, dt_, "t1 − t0")
    ts = np.asarray([t1_] if saveat_ts is None else _concrete_array(saveat_ts), dtype=float)
    first, every = save_grid(ts, t0_, dt_, n_steps)
    dynamic, static = eqx.partition((body, args), eqx.is_array)
    q, omega = split_state(state0)
    inertia = moments(body, state0.batch_shape, state0.omega.dtype)
    times = jnp.asarray([t0_, t1_, _clip_floor(t1_, dt_), dt_], dtype=float)
    inputs = (dynamic, inertia, q, omega, times)
    config = dict(
        static=static, method=method, batch_shape=state0.batch_shape,
        first=first, every=every, count=len(ts),
    )  # fmt: skip
    try:
        q, omega = _compiled(jax.default_backend(), method)(*inputs, **config)
    except ValueError as error:
        # Under a transformation (grad, vmap) or inside a caller's jit, jax refuses compiler
        # options; the outermost compilation then decides them.
        if "compiler_options" not in str(error):
            raise
        q, omega = _compiled("traced", method)(*inputs, **config)
    return jnp.asarray(ts, dtype=float), join_state(q, omega, state0.batch_shape)


def _clip_floor(t1: float, dt: float) -> float:
    """100 ulps before ``t1`` (towards ``t0``): a step ending past it ends at ``t1`` (diffrax)."""
    floor = np.asarray(t1, dtype=jnp.result_type(float))
    for _ in range(100):
        floor = np.nextafter(floor, -np.inf if dt > 0 else np.inf)
    return float(floor)


def _concrete(x, name: str) -> float:
    try:
        return float(x)
    except (TypeError, jax.errors.ConcretizationTypeError) as error:
        raise ValueError(
            f"integrate_fixed: {name} must be a concrete number (the number of steps is "
            "static); pass it as a Python float or mark it static in your jit"
        ) from error


def _concrete_array(x) -> np.ndarray:
    try:
        return np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, jax.errors.ConcretizationTypeError) as error:
        raise ValueError("integrate_fixed: saveat_ts must be concrete") from error


def whole_steps(span: float, dt: float, what: str) -> int:
    """The whole number of steps ``span / dt`` (to 1e-9 relative), or ValueError."""
    if not (math.isfinite(dt) and dt != 0):
        raise ValueError(f"integrate_fixed: dt must be finite and non-zero; got {dt}")
    ratio = span / dt
    steps = round(ratio)
    if steps < 0 or abs(ratio - steps) > 1e-9 * max(1.0, abs(ratio)):
        raise ValueError(
            f"integrate_fixed: {what} = {span} must be a whole, non-negative number of steps "
            f"dt = {dt} (got {ratio} steps); use spinax.integrate for other spans"
        )
    return steps


def save_grid(ts: np.ndarray, t0: float, dt: float, n_steps: int) -> tuple[int, int]:
    """Steps before the first save and between saves (save times equally spaced on the grid)."""
    ks = [whole_steps(t - t0, dt, "a save time − t0") for t in ts]
    if ks[-1] > n_steps:
        raise ValueError(f"integrate_fixed: save times must lie in [t0, t1]; got {ts}")
    gaps = set(np.diff(ks).tolist())
    if len(gaps) > 1 or (gaps and min(gaps) <= 0):
        raise ValueError(
            "integrate_fixed: saveat_ts must be equally spaced and increasing along the step "
            f"grid; got steps {ks}"
        )
    return ks[0], (gaps.pop() if gaps else 0)


@functools.cache
def _compiled(platform: str, method: str):
    options = CPU_COMPILER_OPTIONS[method] if platform == "cpu" else None
    return jax.jit(
        _run,
        static_argnames=("static", "method", "batch_shape", "first", "every", "count"),
        compiler_options=options,
    )


class _Scheme(NamedTuple):
    """A fast-path method as its loop sees it: ``carry = start(t0, q, ω)``, then
    ``carry = first_step(t, t_next, carry)`` once and ``step`` after; ``(q, ω) = observe(carry)``.
    """

    start: Callable
    first_step: Callable
    step: Callable
    observe: Callable


def _scheme(method: str, torque, inertia: Vec) -> _Scheme:
    if method == "rk4":
        euler = euler_coefficients(inertia)
        observe = lambda carry: (normalise(carry[0]), carry[1])
        # Renormalise(RK4()) projects after each step, not y0: the first step takes q0 as
        # given, each later one the projection of the previous step's q.
        return _Scheme(
            start=lambda t0, q, omega: (q, omega),
            first_step=lambda t, t_next, carry: rk4_step(torque, euler, t, t_next, *carry),
            step=lambda t, t_next, carry: rk4_step(torque, euler, t, t_next, *observe(carry)),
            observe=observe,
        )
    inverse = tuple(1 / m for m in inertia)
    step = lambda t, t_next, carry: no_squish_step(torque, inverse, t, t_next, *carry)
    return _Scheme(
        start=lambda t0, q, omega: (q, product(inertia, omega), torque(t0, q, omega)),
        first_step=step,
        step=step,
        observe=lambda carry: (carry[0], product(inverse, carry[1])),
    )


def _run(dynamic, inertia, q, omega, times, *, static, method, batch_shape, first, every, count):
    body, args = eqx.combine(dynamic, static)
    dtype = omega[0].dtype
    t0, t1, t1_floor, dt = times[0], times[1], times[2], times[3]
    inertia = tuple(inertia[:, i] for i in range(3))
    scheme = _scheme(method, soa_torque(body, inertia, batch_shape, dtype, args), inertia)

    def timed(step):
        def advance(t_carry):
            # diffrax's ConstantStepSize and clipping to t1: the step is t_next − t, not dt,
            # so that both paths take bit-identical steps.
            t, carry = t_carry
            t_next = t + dt
            t_next = jnp.where(t_next * jnp.sign(dt) > t1_floor * jnp.sign(dt), t1, t_next)
            return t_next, step(t, t_next, carry)

        return advance

    loop = lambda t_carry, n: lax.fori_loop(0, n, lambda _, c: timed(scheme.step)(c), t_carry)
    lead = lambda state: jax.tree.map(lambda a: a[None], state)
    # Saves at steps first, first + every, ...; one at step 0 is the initial state as given.
    saves = [first + j * every for j in range(count)]
    pieces = [lead((q, omega))] if saves[0] == 0 else []
    saves = [k for k in saves if k > 0]
    if saves:
        t_carry = timed(scheme.first_step)((t0, scheme.start(t0, q, omega)))
        t_carry = loop(t_carry, saves[0] - 1)
        pieces.append(lead(scheme.observe(t_carry[1])))

        def segment(t_carry, _):
            t_carry = loop(t_carry, every)
            return t_carry, scheme.observe(t_carry[1])

        if len(saves) > 1:
            pieces.append(lax.scan(segment, t_carry, length=len(saves) - 1)[1])
    return jax.tree.map(lambda *a: jnp.concatenate(a), *pieces)

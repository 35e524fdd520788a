"""The counted clock of a fixed-step float32 run: N requested steps are N steps of size h.

Why. diffrax ends a run at ``t1`` as soon as the next step would land within 100 ulp of ``t1``
(so that dense output never sees a sliver of an interval). In float32, 100 ulp of ``t1`` is
about ``100 · 2⁻²³ · |t1|``: more than one step once a run from 0 has more than about
``2²³ / 100 ≈ 84,000`` steps, and the last steps are merged into one longer step. 10⁶ steps of
``dt = 10⁻³`` to ``t1 = 1000`` became 999,994, the last one ``7 dt`` long; 10⁴ steps from
``t0 = 10⁴`` lost 97. In float64 the same happens only past ``4.5 · 10¹³`` steps, beyond what a
run can count (``MAX_FIXED_STEPS``), so float64 runs keep diffrax's own clock, unchanged.

How. The solver steps the step index instead of the time: ``τ = n − N`` runs over the
integers ``−N, …, −1, 0`` (exact in float32 up to ``2²⁴`` steps), one unit per step, and it
ends at 0, where 100 ulp are below the smallest normal number. The term (``CountedTerm``)
maps ``τ`` to the physical time ``t = t0 + (τ + N) h`` for the vector field, the torque and
``SaveAt(fn=...)``, and gives every step the control ``(τ₁ − τ₀) h = h``: each step has the
nominal size exactly, and no step inherits the rounding of the time before it.

The count. ``N = ⌈(t1 − t0) / dt⌉`` (diffrax's rule, with ``dt`` nudged one ulp away from zero
so that a span of exactly N steps is N) and ``h = (t1 − t0) / N``: the nominal ``dt`` when
``(t1 − t0) / dt`` is an integer, else N equal steps slightly shorter than ``dt``, as diffrax's
``ConstantStepSize`` does in either dtype.
"""

from typing import Any

import diffrax as dfx
import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, Real

from ..dynamics import AbstractBodyTerm

# The most steps a float32 counted clock can count (every integer up to 2**24 is exact).
MAX_FLOAT32_STEPS = 2**24


class CountedClock(eqx.Module):
    """The map between the step index ``τ ∈ [−N, 0]`` and the physical time.

    Attributes:
        t0: the physical start time.
        h: the step, ``(t1 − t0) / N`` (negative for a backward run).
        count: ``N`` as a float of the time dtype.
    """

    t0: Real[Array, ""]
    h: Real[Array, ""]
    count: Real[Array, ""]

    @staticmethod
    def of(t0, t1, dt0) -> "CountedClock":
        """The clock of ``⌈(t1 − t0) / dt0⌉`` equal steps from ``t0`` to ``t1``."""
        t0, t1, dt0 = jnp.asarray(t0), jnp.asarray(t1), jnp.asarray(dt0)
        span = t1 - t0
        count = jnp.ceil(span / jnp.nextafter(dt0, 2 * dt0))  # a span of N dt is N, not N + 1
        count = jnp.where(span == 0, 0, count)
        return CountedClock(t0, span / jnp.maximum(count, 1), count)

    def time(self, tau: Real[Array, ""]) -> Real[Array, ""]:
        """The physical time ``t0 + (τ + N) h`` of the clock's ``τ``."""
        return self.t0 + (tau + self.count) * self.h

    def tau(self, t: Real[Array, "*times"]) -> Real[Array, "*times"]:
        """The clock's ``τ`` of a physical time (inside ``[−N, 0]``)."""
        h = jnp.where(self.h == 0, 1, self.h)
        return jnp.clip((t - self.t0) / h - self.count, -self.count, 0)


class CountedSteps(dfx.AbstractStepSizeController):
    """Steps of one unit of ``τ``: from ``−N`` to 0 in N steps, each ending on an integer."""

    def wrap(self, direction):
        return self

    def init(self, terms, t0, t1, y0, dt0, args, func, error_order):
        return jnp.minimum(t0 + 1, t1), jnp.zeros((), jnp.int32)

    def adapt_step_size(
        self, t0, t1, y0, y1_candidate, args, y_error, error_order, controller_state
    ):
        # diffrax clips the step that would pass the end (τ = 0) to end there.
        return True, t1, t1 + 1, False, controller_state, dfx.RESULTS.successful


class CountedTerm(dfx.AbstractTerm):
    """A translation-invariant term (an ODE term, ``contr(t0, t1) = t1 − t0``) on the counted
    clock: evaluated at the physical time of ``τ``, controlled by ``(τ₁ − τ₀) h``.

    Attributes:
        term: the rigid-body term in physical time.
        clock: the map from ``τ`` to physical time.
    """

    term: dfx.AbstractTerm
    clock: CountedClock

    def vf(self, t, y, args):
        return self.term.vf(self.clock.time(t), y, args)

    def contr(self, t0, t1, **kwargs):
        return (t1 - t0) * self.clock.h

    def prod(self, vf, control):
        return self.term.prod(vf, control)

    def vf_prod(self, t, y, args, control):
        return self.term.vf_prod(self.clock.time(t), y, args, control)


class CountedBodyTerm(CountedTerm, AbstractBodyTerm):
    """A ``CountedTerm`` around a body term: still the term the spinax solvers declare, with
    the body read at the physical time of ``τ``."""

    term: AbstractBodyTerm

    def body_at(self, t):
        return self.term.body_at(self.clock.time(t))


def _counted(term: dfx.AbstractTerm, clock: CountedClock) -> CountedTerm:
    if isinstance(term, AbstractBodyTerm):
        return CountedBodyTerm(term, clock)
    return CountedTerm(term, clock)


def counted_terms(terms: Any, clock: CountedClock) -> Any:
    """``terms`` on the counted clock: each term of a ``MultiTerm`` (IMEX) wrapped apart, so
    that the solver still sees the term structure it expects (a body term stays one)."""
    if isinstance(terms, dfx.MultiTerm):
        return dfx.MultiTerm(*(_counted(term, clock) for term in terms.terms))
    return _counted(terms, clock)


def counted_saveat(saveat: dfx.SaveAt, clock: CountedClock) -> dfx.SaveAt:
    """``saveat`` with its requested times ``ts`` on the counted clock, and every ``fn``
    given the physical time."""

    def convert(sub: dfx.SubSaveAt) -> dfx.SubSaveAt:
        fn = sub.fn
        sub = eqx.tree_at(lambda s: s.fn, sub, lambda t, y, args: fn(clock.time(t), y, args))
        if sub.ts is None:
            return sub
        return eqx.tree_at(lambda s: s.ts, sub, clock.tau(jnp.asarray(sub.ts, clock.h.dtype)))

    subs = jtu.tree_map(convert, saveat.subs, is_leaf=_is_sub)
    return eqx.tree_at(lambda s: s.subs, saveat, subs)


def physical_times(ts: Any, saveat: dfx.SaveAt, clock: CountedClock, t0, t1) -> Any:
    """The saved times of a counted run (``sol.ts``, one array per ``SubSaveAt``) in physical
    time: ``t0 + n h``, with the ends ``τ = −N`` and ``τ = 0`` given as ``t0`` and ``t1``, and
    requested times ``SaveAt(ts=...)`` given back as they were asked for."""

    def back(sub: dfx.SubSaveAt, tau):
        if tau is None:
            return None
        if sub.ts is not None and not sub.steps:
            asked = [t0] * sub.t0 + [jnp.asarray(sub.ts, tau.dtype)] + [t1] * sub.t1
            return jnp.concatenate([jnp.atleast_1d(jnp.asarray(x, tau.dtype)) for x in asked])
        times = jnp.where(tau == -clock.count, t0, clock.time(tau))
        return jnp.where(jnp.isfinite(tau), jnp.where(tau == 0, t1, times), tau)

    if ts is None:
        return None
    return jtu.tree_map(back, saveat.subs, ts, is_leaf=_is_sub)


def _is_sub(x) -> bool:
    return isinstance(x, dfx.SubSaveAt)

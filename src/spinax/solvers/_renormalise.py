"""``Renormalise``: a diffrax solver with the quaternion projected to unit norm after each step."""

from typing import Any

import diffrax as dfx
import equinox as eqx
import jax.tree_util as jtu

from ..models import State


def _project(y):
    """The nearest point on the state's manifold, via its ``projected()`` method."""
    if not hasattr(y, "projected"):
        raise ValueError(
            "Renormalise needs a state with an orientation to project (spinax.State, or the "
            f"rotation-matrix state of integrate(representation='matrix')); got {type(y)}"
        )
    return y.projected()


class ProjectedInterpolation(dfx.AbstractLocalInterpolation):
    """The inner solver's local interpolation with ``q`` projected to the unit sphere.

    Projection keeps the inner interpolation's order (a slerp between step ends would be only
    second order inside a Tsit5 step) and gives ``|q| = 1`` to round-off at every dense-output
    time. At the step ends it reproduces the projected states exactly, since the projection
    of the inner solver's ``y1`` is the accepted state.

    Attributes:
        inner: the inner solver's local interpolation on this step.
    """

    t0: Any
    t1: Any
    inner: dfx.AbstractLocalInterpolation

    def evaluate(self, t0, t1=None, left: bool = True):
        value = _project(self.inner.evaluate(t0, left=left))
        if t1 is None:
            return value
        later = _project(self.inner.evaluate(t1, left=left))
        return jtu.tree_map(lambda a, b: a - b, later, value)


class _Interpolation(eqx.Module):
    """Builds a ``ProjectedInterpolation`` from the inner solver's dense info (``**info``)."""

    inner_cls: Any = eqx.field(static=True)

    def __call__(self, *, t0, t1, **info) -> ProjectedInterpolation:
        return ProjectedInterpolation(t0=t0, t1=t1, inner=self.inner_cls(t0=t0, t1=t1, **info))


class Renormalise(dfx.AbstractAdaptiveSolver, dfx.AbstractWrappedSolver):
    """Wrap ``solver`` so that ``q ← q / |q|`` after every step (``R`` ← nearest rotation for the
    rotation-matrix representation of ``spinax.integrate``).

    The standard projection method for an invariant manifold (Hairer, Lubich & Wanner,
    *Geometric Numerical Integration*, 2006, §IV.4, Algorithm 4.2): the inner step is taken as
    usual, its error estimate (and hence adaptivity with ``diffrax.PIDController``) is kept
    unchanged, and its end point is projected onto ``|q| = 1``. FSAL solvers (Tsit5, Dopri5)
    reuse their last stage, evaluated at the unprojected end point; the difference is of the
    size of the local error. Dense output (``SaveAt(ts=...)``, ``sol.evaluate``) projects the
    inner interpolation, so it also has ``|q| = 1``.

    ``y`` must have a ``projected()`` method (``spinax.State`` does). ``isinstance`` checks
    (implicit, adaptive, ...) are forwarded to ``solver``.

    Attributes:
        solver: the inner diffrax solver, e.g. ``diffrax.Tsit5()``.
    """

    solver: dfx.AbstractSolver

    @property
    def term_structure(self):
        return self.solver.term_structure

    @property
    def interpolation_cls(self):
        return _Interpolation(self.solver.interpolation_cls)

    @property
    def term_compatible_contr_kwargs(self):
        return self.solver.term_compatible_contr_kwargs

    @property
    def root_finder(self):
        """The inner implicit solver's root finder (diffrax sets its tolerances)."""
        return self.solver.root_finder

    @property
    def root_find_max_steps(self):
        return self.solver.root_find_max_steps

    @property
    def scan_kind(self):
        """The inner Runge-Kutta solver's loop kind (``DirectAdjoint`` sets it)."""
        return self.solver.scan_kind

    def order(self, terms):
        return self.solver.order(terms)

    def strong_order(self, terms):
        return self.solver.strong_order(terms)

    def error_order(self, terms):
        return self.solver.error_order(terms)

    def init(self, terms, t0, t1, y0: State, args):
        return self.solver.init(terms, t0, t1, y0, args)

    def step(self, terms, t0, t1, y0: State, args, solver_state, made_jump):
        y1, y_error, dense_info, solver_state, result = self.solver.step(
            terms, t0, t1, y0, args, solver_state, made_jump
        )
        return _project(y1), y_error, dense_info, solver_state, result

    def func(self, terms, t0, y0: State, args) -> State:
        return self.solver.func(terms, t0, y0, args)

"""The solvers' layout: ``ComponentState`` inside ``diffeqsolve``, the body from the term.

``spinax.integrate`` converts a ``State`` once at entry and at saves; a user calling
``diffrax.diffeqsolve`` directly passes ``RigidBodyTerm(body)`` and a ``ComponentState``.
"""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from diffrax._integrate import TermAndSolverIncompatible  # diffrax's error, not exported

import spinax
from spinax import quaternion, solvers

BODY = spinax.RigidBody(
    spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])),
    spinax.Gravity(jnp.asarray(1.0), jnp.array([0.1, 0.2, 0.5])),
)
STATE0 = spinax.State(
    quaternion.from_rotvec(jnp.array([[0.3, -0.2, 0.5], [1.0, 0.0, -0.4]])),
    jnp.array([[0.2, 1.0, 0.3], [-1.0, 0.5, 2.0]]),
)


def test_component_state_round_trip_is_exact():
    y = spinax.ComponentState.from_state(STATE0)
    assert len(y.q) == 4 and len(y.omega) == 3 and y.q[0].shape == (2,)
    back = y.to_state()
    np.testing.assert_array_equal(back.q, STATE0.q)
    np.testing.assert_array_equal(back.omega, STATE0.omega)


@pytest.mark.parametrize("solver", [solvers.NoSquish(), solvers.Renormalise(solvers.RK4())])
def test_diffeqsolve_on_components_equals_integrate(solver):
    sol = dfx.diffeqsolve(
        spinax.RigidBodyTerm(BODY),
        solver,
        0.0,
        1.0,
        0.01,
        spinax.ComponentState.from_state(STATE0),
        max_steps=200,
    )
    ours = spinax.integrate(BODY, STATE0, 0.0, 1.0, 0.01, solver=solver).ys
    theirs = sol.ys.to_state()
    # the same steps; XLA may order the arithmetic of the two programs differently
    np.testing.assert_allclose(theirs.q, ours.q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(theirs.omega, ours.omega, rtol=0, atol=1e-14)


def test_a_spinax_solver_given_a_state_says_what_it_needs():
    with pytest.raises(ValueError, match="ComponentState"):
        dfx.diffeqsolve(spinax.RigidBodyTerm(BODY), solvers.NoSquish(), 0.0, 0.1, 0.01, STATE0)


@pytest.mark.parametrize("solver", [solvers.NoSquish(), solvers.LieEuler(), solvers.Omelyan()])
def test_a_structure_aware_solver_declares_its_term(solver):
    """``term_structure`` is ``AbstractBodyTerm``: diffrax refuses a plain ``ODETerm`` with its
    own error before stepping, and the body term passes its check."""
    y0 = spinax.ComponentState.from_state(STATE0)
    assert solver.term_structure is spinax.dynamics.AbstractBodyTerm
    assert isinstance(spinax.RigidBodyTerm(BODY), solver.term_structure)
    term = dfx.ODETerm(lambda t, y, args: y)
    with pytest.raises(TermAndSolverIncompatible, match="AbstractBodyTerm"):
        dfx.diffeqsolve(term, solver, 0.0, 0.1, 0.01, y0)


def test_a_solver_stepped_by_hand_on_another_term_says_what_it_needs():
    term = dfx.ODETerm(lambda t, y, args: y)
    y0 = spinax.ComponentState.from_state(STATE0)
    with pytest.raises(ValueError, match=r"needs a spinax\.RigidBodyTerm"):
        solvers.NoSquish().init(term, 0.0, 0.1, y0, None)


class _Shifted(spinax.dynamics.AbstractBodyTerm):
    """A clock on a body term: its time ``τ`` is the physical time ``τ + shift`` (as a counted
    clock maps a step index to a time), in ``vf`` and in ``body_at`` alike."""

    term: spinax.RigidBodyTerm
    shift: jax.Array

    def vf(self, t, y, args):
        return self.term.vf(t + self.shift, y, args)

    def contr(self, t0, t1, **kwargs):
        return self.term.contr(t0, t1)

    def prod(self, vf, control):
        return self.term.prod(vf, control)

    def body_at(self, t):
        return self.term.body_at(t + self.shift)


def test_a_term_with_its_own_clock_gives_the_solvers_its_physical_time():
    """A wrapper that subclasses ``AbstractBodyTerm`` passes diffrax's term check, and the
    torque sees its physical time: τ in [0, 0.2] is integrate's run over [1, 1.2]."""
    drive = spinax.TorqueFunction(
        lambda t, state, args: jnp.sin(3 * t) * jnp.ones_like(state.omega)
    )
    body = spinax.RigidBody(BODY.inertia, drive)
    y0 = spinax.ComponentState.from_state(STATE0)

    def run(shift):  # one compilation: the shift is an array leaf of the term
        term = _Shifted(spinax.RigidBodyTerm(body), jnp.asarray(shift))
        return dfx.diffeqsolve(term, solvers.LieEuler(), 0.0, 0.2, 0.01, y0).ys.to_state().q[-1]

    ref = spinax.integrate(body, STATE0, 1.0, 1.2, 0.01, solver=solvers.LieEuler()).ys.q[-1]
    np.testing.assert_allclose(run(1.0), ref, rtol=0, atol=1e-12)
    assert float(jnp.max(jnp.abs(run(0.0) - ref))) > 1e-3  # the time reaches the torque


def test_backward_runs_see_physical_time():
    # A time-dependent torque read through the term's body_at: stepping back from t = 1 must undo
    # the forward run (to the method's error) only if the torque is evaluated at physical times.
    drive = spinax.TorqueFunction(
        lambda t, state, args: jnp.sin(3 * t) * jnp.ones_like(state.omega)
    )
    body = spinax.RigidBody(BODY.inertia, drive)
    solver = solvers.NoSquish()
    forward = spinax.integrate(body, STATE0, 0.0, 1.0, 1e-3, solver=solver).ys
    end = spinax.State(forward.q[-1], forward.omega[-1])
    back = spinax.integrate(body, end, 1.0, 0.0, -1e-3, solver=solver).ys
    assert float(jnp.max(quaternion.angle_between(back.q[-1], STATE0.q))) < 1e-5


def test_fixed_steps_pick_max_steps_from_the_step_count():
    # 10,000 steps of 1e-4: more than diffrax's default of 4096.
    sol = spinax.integrate(BODY, STATE0, 0.0, 1.0, 1e-4, solver=solvers.LieEuler())
    assert int(sol.stats["num_steps"]) == 10_000


@pytest.mark.parametrize(
    "solver",
    [solvers.NoSquish(), pytest.param(solvers.Renormalise(solvers.RK4()), marks=pytest.mark.slow)],
)
def test_gradient_along_q_itself_matches_central_differences(solver):
    """Off |q| = 1 too (the radial direction): one implementation, one derivative (issue 14,
    item 8: a second implementation of NoSquish once computed a different radial gradient)."""
    direction = jnp.array([[0.3, -0.5, 0.2, 0.7], [0.1, 0.4, -0.6, 0.2]])

    def loss(q0):
        ys = spinax.integrate(BODY, spinax.State(q0, STATE0.omega), 0.0, 0.2, 0.01, solver=solver)
        return jnp.sum(ys.ys.q[-1] * jnp.array([[0.2, -0.1, 0.4, 0.3]])) + jnp.sum(ys.ys.omega)

    derivative = jnp.sum(jax.grad(loss)(STATE0.q) * direction)
    eps = 1e-6
    central = (loss(STATE0.q + eps * direction) - loss(STATE0.q - eps * direction)) / (2 * eps)
    np.testing.assert_allclose(derivative, central, rtol=1e-6)

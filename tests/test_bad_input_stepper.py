"""``spinax.Stepper`` on bad input: integrate's policy (a concrete bad value is a ``ValueError``
naming the argument and the batch index, before any compilation). The traced half (NaN in the
offending body only, for each scheme) is in ``tests/test_stepper.py``."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax import solvers

BODY = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.5, 2.5, 3.5])))
Q = jnp.array([0.5, 0.5, -0.5, 0.5])
OMEGA = jnp.array([0.3, -1.1, 0.4])


def _batch(n: int = 4) -> spinax.State:
    return spinax.State(jnp.tile(Q, (n, 1)), jnp.tile(OMEGA, (n, 1)))


def _with(state: spinax.State, index: int, q=None, omega=None) -> spinax.State:
    q_new = state.q if q is None else state.q.at[index].set(q)
    omega_new = state.omega if omega is None else state.omega.at[index].set(omega)
    return spinax.State(q_new, omega_new)


@pytest.mark.parametrize(
    ("index", "q", "omega", "problem"),
    [
        (2, jnp.zeros(4), None, "state0.q is a zero quaternion at batch index (2,)"),
        (1, 2 * Q, None, "state0.q is not a unit quaternion"),
        (3, Q.at[1].set(jnp.nan), None, "state0.q has NaN or infinite entries at batch index (3,)"),
        (0, None, OMEGA.at[2].set(jnp.inf), "state0.omega has NaN or infinite entries at batch"),
    ],
    ids=["zero q", "norm-2 q", "NaN q", "infinite omega"],
)
@pytest.mark.parametrize("solver", [solvers.RK4(), solvers.NoSquish()], ids=["RK4", "NoSquish"])
def test_init_rejects_a_bad_body_naming_it(solver, index, q, omega, problem):
    stepper = spinax.Stepper(solver, BODY, 0.05)
    with pytest.raises(ValueError) as caught:
        stepper.init(_with(_batch(), index, q, omega))
    message = str(caught.value)
    assert message.startswith("Stepper.init: ") and problem in message, message
    assert f"({index},)" in message and "\n" not in message


@pytest.mark.parametrize("t0", [float("nan"), float("-inf")])
def test_init_rejects_a_non_finite_t0(t0):
    with pytest.raises(ValueError, match=r"^Stepper\.init: t0 must be finite"):
        spinax.Stepper(solvers.RK4(), BODY, 0.05).init(_batch(), t0)


def test_a_unit_q_to_float32_round_off_is_accepted():
    q = Q * (1 + 5e-6)  # inside integrate's 1e-5
    s = spinax.Stepper(solvers.RK4(), BODY, 0.05).init(spinax.State(q, OMEGA))
    np.testing.assert_array_equal(jnp.stack(s.y.q), q)


def test_batch_mismatch_between_body_and_state_names_both():
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.tile(jnp.array([1.0, 2.0, 3.0]), (3, 1))))
    with pytest.raises(ValueError) as caught:
        spinax.Stepper(solvers.RK4(), body, 0.05).init(_batch(2))
    message = str(caught.value)
    assert "body and state0" in message and "(2,)" in message and "(3, 3)" in message
    assert "inertia.moments" in message and "\n" not in message
    # A body wider than the state: steppers step the state's arrays (the message depends on
    # jax_numpy_rank_promotion, "raise" in this suite; both name the arguments).
    with pytest.raises(ValueError, match=r"^Stepper\.init: body.* state0.*\(\)"):
        spinax.Stepper(solvers.RK4(), body, 0.05).init(spinax.State(Q, OMEGA))


def test_a_sum_of_torques_of_different_batches_names_body_and_state():
    torque = spinax.BodyTorque(jnp.zeros((2, 3))) + spinax.GlobalTorque(jnp.zeros((3, 3)))
    body = spinax.RigidBody(BODY.inertia, torque)
    for call in (
        lambda: spinax.Stepper(solvers.NoSquish(), body, 0.05).init(_batch(3)),
        lambda: spinax.integrate(body, _batch(3), 0.0, 1.0, 0.1, solver=solvers.RK4()),
        lambda: spinax.valid_bodies(body, _batch(3)),
    ):
        with pytest.raises(ValueError) as caught:
            call()
        message = str(caught.value)
        assert "torque.torques[0].value (2, 3)" in message, message
        assert "torque.torques[1].value (3, 3)" in message and "\n" not in message


def test_a_complex_body_parameter_is_a_value_error():
    class Spin(eqx.Module):
        scale: jax.Array

        def __call__(self, t, state, args):
            return self.scale * state.omega

    body = spinax.RigidBody(BODY.inertia, spinax.TorqueFunction(Spin(jnp.asarray(1j))))
    with pytest.raises(ValueError, match="body parameters must be float32 or float64"):
        spinax.Stepper(solvers.RK4(), body, 0.05)


@pytest.fixture(scope="module")
def kicking():
    stepper = spinax.Stepper(solvers.NoSquish(), BODY, 0.05)
    return stepper, stepper.init(_batch())


@pytest.mark.parametrize(
    ("torque", "problem"),
    [
        (jnp.zeros((4, 3)).at[2, 1].set(jnp.nan), "torque has NaN or infinite entries at batch "
         "index (2,)"),
        ((0.0, jnp.zeros(4).at[3].set(jnp.inf), 0.0), "torque has NaN or infinite entries at "
         "batch index (3,)"),
        (jnp.array([0.0, 0.0, 1j]), "torque must be float32 or float64; got dtype complex"),
        ((0.0, 1j, 0.0), "torque must be float32 or float64; got dtype complex"),
        ((jnp.zeros(2), jnp.zeros(4), 0.0), "three components must broadcast together"),
    ],
    ids=["NaN value", "infinite component", "complex", "complex component", "ragged components"],
)  # fmt: skip
def test_kick_rejects_a_bad_torque(kicking, torque, problem):
    stepper, s = kicking
    with pytest.raises(ValueError) as caught:
        stepper.kick(s, torque, 0.5)
    message = str(caught.value)
    assert message.startswith("Stepper.kick: ") and problem in message, message


@pytest.mark.parametrize("fraction", [float("nan"), float("inf")])
def test_kick_and_drift_reject_a_non_finite_fraction(kicking, fraction):
    stepper, s = kicking
    with pytest.raises(ValueError, match=r"^Stepper\.kick: fraction must be finite"):
        stepper.kick(s, jnp.zeros(3), fraction)
    with pytest.raises(ValueError, match=r"^Stepper\.drift: fraction must be finite"):
        stepper.drift(s, fraction)


def test_step_kick_and_drift_need_a_stepper_state(kicking):
    stepper, s = kicking
    for method, call in (
        ("step", lambda: stepper.step(s.y)),
        ("kick", lambda: stepper.kick(s.y, jnp.zeros(3))),
        ("drift", lambda: stepper.drift(None)),
    ):
        with pytest.raises(ValueError, match=rf"^Stepper\.{method}: s must be a StepperState"):
            call()


def test_a_state_of_another_kind_of_solver_is_a_value_error(kicking):
    """A splitting's run holds ``(q, L^B)``, every other solver's ``(q, ω)``: a state from
    one kind given to the other is named, not stepped as the wrong variables."""
    stepper, s = kicking
    other = spinax.Stepper(solvers.RK4(), BODY, 0.05)
    for call in (
        lambda: other.step(s),
        lambda: other.state(s),
        lambda: stepper.step(other.init(_batch())),
    ):
        with pytest.raises(ValueError, match="another kind of solver"):
            call()

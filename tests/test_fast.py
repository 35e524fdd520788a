"""spinax.fast.integrate_fixed: the general path's numbers (to 1e-13), its gradients, its errors."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax.fast import integrate_fixed
from spinax.solvers import RK4, NoSquish

N = 3
DT = 0.01
TS = (0.1, 0.15, 0.2)  # 20 steps: NO_SQUISH's map amplifies round-off ~1e3-fold per 100 steps


def _state():
    rng = np.random.default_rng(5)
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return spinax.State(jnp.asarray(q), jnp.asarray(rng.uniform(-3, 3, (N, 3))))


def _bodies():
    moments = jnp.asarray([[1.0, 2.0, 3.0], [1.5, 1.5, 2.0], [2.0, 2.5, 4.0]])
    torque = (
        spinax.BodyTorque(jnp.asarray([0.1, -0.2, 0.3]))
        + spinax.GlobalTorque(jnp.asarray([0.0, 0.5, 0.0]))
        + spinax.Damping(jnp.asarray(0.4))
        + spinax.Gravity(jnp.asarray(1.0), jnp.asarray([0.1, 0.0, 0.5]))
    )
    return {
        "free": spinax.RigidBody(spinax.PrincipalMoments(moments)),
        "torques": spinax.RigidBody(spinax.PrincipalMoments(moments), torque),
    }


GENERAL = {"rk4": spinax.Renormalise(RK4()), "no_squish": NoSquish()}


def _general(body, state, method, ts):
    return dfx.diffeqsolve(
        spinax.RigidBodyTerm(body), GENERAL[method], 0.0, ts[-1], DT, state,
        saveat=dfx.SaveAt(ts=jnp.asarray(ts)), stepsize_controller=dfx.ConstantStepSize(),
    ).ys  # fmt: skip


@pytest.mark.parametrize("method", ["rk4", "no_squish"])
@pytest.mark.parametrize("torque", ["free", "torques"])
def test_same_numbers_as_general_path(method, torque):
    body, state = _bodies()[torque], _state()
    ts, fast = integrate_fixed(body, state, 0.0, TS[-1], DT, method=method, saveat_ts=TS)
    general = _general(body, state, method, TS)
    np.testing.assert_allclose(ts, TS, rtol=0, atol=0)
    assert fast.q.shape == (3, N, 4) and fast.omega.shape == (3, N, 3)
    np.testing.assert_allclose(fast.q, general.q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fast.omega, general.omega, rtol=0, atol=1e-13)
    # and the motion is not trivial: the bodies turned and ω changed
    assert float(jnp.min(jnp.abs(fast.q[-1] - state.q))) > 1e-3 or torque == "free"


@pytest.mark.parametrize("method", ["rk4", "no_squish"])
def test_save_at_t0_is_the_initial_state_and_later_saves_match(method):
    """A save at t0 returns the state as given (RK4 does not project y0; NO_SQUISH's ``L = I ω``
    is not rounded back), and the steps after it are the general path's."""
    body, state = _bodies()["torques"], _state()
    # off the unit sphere by a few ulps, as user input is: the projection must not touch it
    state = spinax.State(state.q * (1 + 4e-16), state.omega)
    ts = (0.0, 0.05, 0.1)
    _, fast = integrate_fixed(body, state, 0.0, 0.1, DT, method=method, saveat_ts=ts)
    assert bool(jnp.all(fast.q[0] == state.q)) and bool(jnp.all(fast.omega[0] == state.omega))
    general = _general(body, state, method, ts)
    np.testing.assert_allclose(fast.q, general.q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fast.omega, general.omega, rtol=0, atol=1e-13)
    _, still = integrate_fixed(body, state, 0.0, 0.0, DT, method=method)
    assert bool(jnp.all(still.q[0] == state.q)) and bool(jnp.all(still.omega[0] == state.omega))


@pytest.mark.parametrize("method", ["rk4", pytest.param("no_squish", marks=pytest.mark.slow)])
def test_gradient_matches_general_path(method):
    body, state = _bodies()["torques"], _state()

    def loss(moments, path):
        b = spinax.RigidBody(spinax.PrincipalMoments(moments), body.torque)
        if path == "fast":
            ys = integrate_fixed(b, state, 0.0, 0.1, DT, method=method)[1]
        else:
            ys = _general(b, state, method, (0.1,))
        return jnp.sum(ys.omega**2) + jnp.sum(ys.q[..., 1] ** 2)

    moments = body.inertia.moments
    fast = jax.grad(loss)(moments, "fast")
    general = jax.grad(loss)(moments, "general")
    assert float(jnp.max(jnp.abs(general))) > 0.1
    np.testing.assert_allclose(fast, general, rtol=1e-11, atol=1e-12)


def test_float32_and_batch_shape_kept():
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray([1.0, 2.0, 3.0], jnp.float32)))
    state = _state()
    state = spinax.State(state.q.astype(jnp.float32)[None], state.omega.astype(jnp.float32)[None])
    _, out = integrate_fixed(body, state, 0.0, 0.05, DT, method="rk4")
    assert out.q.shape == (1, 1, N, 4) and out.q.dtype == jnp.float32
    np.testing.assert_allclose(jnp.linalg.norm(out.q, axis=-1), 1, atol=1e-6)


def test_errors_name_the_problem():
    body, state = _bodies()["free"], _state()
    with pytest.raises(ValueError, match="method"):
        integrate_fixed(body, state, 0.0, 0.1, DT, method="rk45")
    with pytest.raises(ValueError, match="whole"):
        integrate_fixed(body, state, 0.0, 0.105, DT)
    with pytest.raises(ValueError, match="equally spaced"):
        integrate_fixed(body, state, 0.0, 0.1, DT, saveat_ts=(0.02, 0.05, 0.06))
    tensor = spinax.RigidBody(spinax.InertiaTensor(jnp.diag(jnp.asarray([1.0, 2.0, 3.0]))))
    with pytest.raises(ValueError, match="principal"):
        integrate_fixed(tensor, state, 0.0, 0.1, DT)
    with pytest.raises(ValueError, match="concrete"):
        jax.jit(lambda t1: integrate_fixed(body, state, 0.0, t1, DT))(0.1)


@pytest.mark.parametrize("method", ["rk4", "no_squish"])
def test_one_bad_body_leaves_the_others_alone(method):
    body, state = _bodies()["torques"], _state()
    bad = spinax.State(state.q, state.omega.at[1, 0].set(jnp.nan))
    _, good_run = integrate_fixed(body, state, 0.0, 0.1, DT, method=method)
    _, bad_run = integrate_fixed(body, bad, 0.0, 0.1, DT, method=method)
    assert bool(jnp.all(jnp.isnan(bad_run.omega[:, 1])))
    for i in (0, 2):
        np.testing.assert_array_equal(bad_run.q[:, i], good_run.q[:, i])
        np.testing.assert_array_equal(bad_run.omega[:, i], good_run.omega[:, i])


@pytest.mark.parametrize("method", ["rk4", "no_squish"])
def test_gradients_finite_at_rest_with_equal_moments(method):
    """ω = 0 and I1 = I2 = I3 (a sphere as PrincipalMoments), from the identity."""
    state = spinax.State(jnp.asarray([[1.0, 0.0, 0.0, 0.0]]), jnp.zeros((1, 3)))

    def loss(moments, omega):
        body = spinax.RigidBody(
            spinax.PrincipalMoments(moments), spinax.BodyTorque(jnp.asarray([0.0, 0.3, 0.0]))
        )
        start = spinax.State(state.q, omega)
        ys = integrate_fixed(body, start, 0.0, 0.05, DT, method=method)[1]
        return jnp.sum(ys.q[..., 2] ** 2) + jnp.sum(ys.omega**2)

    grads = jax.grad(loss, argnums=(0, 1))(jnp.ones(3), state.omega)
    assert all(bool(jnp.all(jnp.isfinite(g))) for g in grads)
    assert float(jnp.max(jnp.abs(grads[1]))) > 1e-3

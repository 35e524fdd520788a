"""spinax.analysis: known values, sign invariance, safe gradients, batches, SaveAt(fn=...)."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np

import spinax
from spinax import analysis

_INERTIA = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
_QUARTER_Z = jnp.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # 90° about z


def test_known_values():
    state = spinax.State(_QUARTER_Z, jnp.array([1.0, 1.0, 1.0]))
    assert float(analysis.kinetic_energy(state, _INERTIA)) == 3.0  # ½ (1 + 2 + 3)
    np.testing.assert_array_equal(analysis.angular_momentum(state, _INERTIA), [1, 2, 3])
    # L^B = (1, 2, 3) turned 90° about z: (−2, 1, 3).
    np.testing.assert_allclose(
        analysis.angular_momentum_global(state, _INERTIA), [-2, 1, 3], atol=1e-15
    )
    np.testing.assert_allclose(
        analysis.angular_momentum_norm(state, _INERTIA), np.sqrt(14), rtol=1e-15
    )
    body = spinax.RigidBody(_INERTIA)
    assert float(analysis.kinetic_energy(state, body)) == 3.0


def test_norm_and_orientation_errors():
    np.testing.assert_allclose(
        analysis.quaternion_norm_error(jnp.array([[2.0, 0, 0, 0], [0.6, 0, 0.8, 0]])),
        [1, 0],
        atol=1e-16,
    )
    identity = jnp.array([1.0, 0, 0, 0])
    about_x = jnp.array([np.cos(0.15), np.sin(0.15), 0.0, 0.0])  # 0.3 rad about x
    np.testing.assert_allclose(analysis.orientation_error(about_x, identity), 0.3, rtol=1e-14)
    np.testing.assert_allclose(
        analysis.orientation_error(-about_x, identity), 0.3, rtol=1e-14
    )  # q ≡ −q
    np.testing.assert_allclose(analysis.orientation_error(_QUARTER_Z, -_QUARTER_Z), 0.0, atol=1e-16)
    near_pi = jnp.array([1e-9, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(
        analysis.orientation_error(near_pi, identity), np.pi - 2e-9, rtol=1e-15
    )
    states = spinax.State(jnp.stack([about_x, identity]), jnp.zeros((2, 3)))
    np.testing.assert_allclose(analysis.orientation_error(states, identity), [0.3, 0.0], atol=1e-14)


def test_relative_omega_error():
    np.testing.assert_allclose(
        analysis.relative_omega_error(
            jnp.array([[1.0, 0, 0], [0.0, 1, 0]]), jnp.array([2.0, 0, 0])
        ),
        [0.5, np.sqrt(5) / 2],
        rtol=1e-15,
    )
    np.testing.assert_allclose(
        analysis.relative_omega_error(jnp.array([0.0, 3, 4]), jnp.zeros(3)), 5.0
    )


def test_gradients_are_finite_at_the_singular_points():
    identity = jnp.array([1.0, 0, 0, 0])
    grads = [
        jax.grad(lambda q: analysis.orientation_error(q, identity))(identity),
        jax.grad(lambda q: analysis.orientation_error(q, identity))(-identity),
        jax.grad(lambda w: analysis.relative_omega_error(w, jnp.zeros(3)))(jnp.zeros(3)),
        jax.grad(lambda w: analysis.angular_momentum_norm(spinax.State(identity, w), _INERTIA))(
            jnp.zeros(3)
        ),
    ]
    for g in grads:
        assert np.all(np.isfinite(np.asarray(g)))
    np.testing.assert_array_equal(grads[0], 0)


def test_broadcasts_over_time_and_bodies():
    inertia = spinax.PrincipalMoments(jnp.array([[1.0, 2.0, 3.0], [2.0, 2.0, 2.0]]))
    ys = spinax.State(jnp.broadcast_to(_QUARTER_Z, (5, 2, 4)), jnp.ones((5, 2, 3)))
    assert analysis.kinetic_energy(ys, inertia).shape == (5, 2)
    np.testing.assert_allclose(analysis.kinetic_energy(ys, inertia)[-1], [3.0, 3.0])
    assert analysis.angular_momentum_global(ys, inertia).shape == (5, 2, 3)


def test_invariants_inside_saveat_fn():
    """Torque-free asymmetric body: E, |L| and L^G conserved by a tight Tsit5 run."""
    state0 = spinax.State(
        jnp.array([[0.5, 0.5, 0.5, 0.5], [1.0, 0, 0, 0]]),
        jnp.array([[0.1, 2.0, 0.5], [1.0, -1.0, 0.3]]),
    )
    body = spinax.RigidBody(_INERTIA)

    def invariants(t, y, args):
        return (
            analysis.kinetic_energy(y, body),
            analysis.angular_momentum_norm(y, body),
            analysis.angular_momentum_global(y, body),
        )

    sol = spinax.integrate(
        body,
        state0,
        0.0,
        10.0,
        solver=spinax.Renormalise(dfx.Tsit5()),
        stepsize_controller=dfx.PIDController(rtol=1e-11, atol=1e-11),
        saveat=dfx.SaveAt(ts=jnp.linspace(0.0, 10.0, 11), fn=invariants),
    )
    energy, norm, L_global = (np.asarray(x) for x in sol.ys)
    assert energy.shape == (11, 2)
    np.testing.assert_allclose(energy, np.broadcast_to(energy[0], energy.shape), rtol=1e-9)
    np.testing.assert_allclose(norm, np.broadcast_to(norm[0], norm.shape), rtol=1e-9)
    np.testing.assert_allclose(L_global, np.broadcast_to(L_global[0], L_global.shape), atol=1e-9)

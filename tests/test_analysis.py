"""spinax.analysis: known values, sign invariance, safe gradients, batches, SaveAt(fn=...)."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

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


_GRAVITY = spinax.Gravity(2.0, jnp.array([0.0, 0.0, 0.5]))  # 2 kg, centre 0.5 m up body z


def test_gravity_potential_known_values_and_its_torque():
    upright = spinax.State(jnp.array([1.0, 0, 0, 0]), jnp.zeros(3))
    hanging = spinax.State(jnp.array([0.0, 1, 0, 0]), jnp.zeros(3))  # 180° about x
    body = spinax.RigidBody(_INERTIA, _GRAVITY)
    np.testing.assert_allclose(analysis.potential_energy(upright, body), 9.81, rtol=1e-15)
    np.testing.assert_allclose(analysis.potential_energy(hanging, body), -9.81, rtol=1e-15)
    # dV/dt along q̇ = ½ q ⊗ [0, ω] is minus the torque's power: V is the torque's potential.
    q = spinax.quaternion.from_rotvec(jnp.array([0.4, -0.3, 0.2]))
    omega = jnp.array([0.7, 0.1, -0.5])
    q_dot = 0.5 * spinax.quaternion.multiply(q, jnp.concatenate([jnp.zeros(1), omega]))
    potential = lambda q: analysis.potential_energy(spinax.State(q, omega), body)
    _, dV = jax.jvp(potential, (q,), (q_dot,))
    torque = _GRAVITY(0.0, spinax.State(q, omega))
    np.testing.assert_allclose(dV, -jnp.dot(torque, omega), rtol=1e-14)


def test_total_energy_of_sums_damping_and_laws_without_a_potential():
    state = spinax.State(jnp.broadcast_to(_QUARTER_Z, (2, 4)), jnp.ones((2, 3)))
    damped = spinax.RigidBody(_INERTIA, spinax.Damping(0.3) + _GRAVITY)
    np.testing.assert_allclose(analysis.total_energy(state, damped), [3.0 + 9.81] * 2)
    free = spinax.RigidBody(_INERTIA)
    np.testing.assert_array_equal(analysis.total_energy(state, free), [3.0, 3.0])
    for law in (spinax.BodyTorque(jnp.ones(3)), spinax.GlobalTorque(jnp.ones(3))):
        with pytest.raises(ValueError, match="no potential energy"):
            analysis.total_energy(state, spinax.RigidBody(_INERTIA, law))
        assert not analysis.has_potential(law) and not analysis.has_potential(law + _GRAVITY)
    assert analysis.has_potential(damped.torque) and analysis.has_potential(free.torque)

    class Spring(spinax.models.AbstractTorque):  # a user's conservative law: V = ½ k |q_vec|²
        def __call__(self, t, state, args=None):
            return jnp.zeros_like(state.omega)

        def potential(self, state):
            return 0.5 * jnp.sum(state.q[..., 1:] ** 2, axis=-1)

    sprung = spinax.RigidBody(_INERTIA, Spring() + _GRAVITY)
    expected = 3.0 + 9.81 + 0.5 * np.sin(np.pi / 4) ** 2
    np.testing.assert_allclose(analysis.total_energy(state, sprung), [expected] * 2, rtol=1e-15)


def test_invariants_inside_saveat_fn():
    """One tight Tsit5 run of four bodies under ``Gravity`` with masses (0, 0, 1, 1): the first
    two are torque-free, so E, |L| and L^G are conserved; the last two are tilted asymmetric
    heavy tops, whose total energy ½ω·Iω + V is conserved while ½ω·Iω alone swings by a large
    fraction. One run (one compilation) serves both."""
    body = spinax.RigidBody(
        _INERTIA, spinax.Gravity(jnp.array([0.0, 0.0, 1.0, 1.0]), jnp.array([0.1, 0.2, 0.3]))
    )
    q0 = jnp.array([[0.6, 0.0, 0.0], [0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.2, 1.0, -0.4]])
    state0 = spinax.State(
        spinax.quaternion.from_rotvec(q0),
        jnp.array([[0.1, 2.0, 0.5], [1.0, -1.0, 0.3], [0.0, 0.5, 3.0], [1.0, -0.5, 0.2]]),
    )

    def invariants(t, y, args):
        return (
            analysis.kinetic_energy(y, body),
            analysis.total_energy(y, body),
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
    kinetic, total, norm, L_global = (np.asarray(x) for x in sol.ys)
    assert kinetic.shape == total.shape == (11, 4)
    free, heavy = slice(0, 2), slice(2, 4)
    for conserved in (kinetic[:, free], norm[:, free], total):
        np.testing.assert_allclose(
            conserved, np.broadcast_to(conserved[0], conserved.shape), rtol=1e-9
        )
    np.testing.assert_allclose(
        L_global[:, free], np.broadcast_to(L_global[0, free], (11, 2, 3)), atol=1e-9
    )
    swing = np.ptp(kinetic[:, heavy], axis=0) / kinetic[0, heavy]
    assert np.all(swing > 0.1), swing

"""Rotational Langevin dynamics (``spinax.Langevin``, ``LangevinSplitting``) against analytic
oracles: equipartition, the sphere's angular-velocity correlation, reproducibility, gradients.

Ensemble averages over many independent bodies at one time (not long trajectories); each
statistical tolerance is 5 standard errors of the sample, estimated from the sample itself.
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax

KT = 1.3
N = 3000


def _rest(n, dtype=jnp.float64):
    q = jnp.tile(jnp.array([1.0, 0.0, 0.0, 0.0], dtype), (n, 1))
    return spinax.State(q, jnp.zeros((n, 3), dtype))


@eqx.filter_jit
def _final(body, state0, t1, dt, bath, key):
    return spinax.integrate(body, state0, 0.0, t1, dt, bath=bath, key=key).ys


def _per_axis(samples):
    """Mean and standard error of each column."""
    return samples.mean(0), samples.std(0, ddof=1) / np.sqrt(len(samples))


@pytest.mark.parametrize("kind", ["principal", "full"])
def test_equipartition_per_principal_axis(kind):
    """``⟨I_i ω_i²⟩ = kT`` on each principal axis after relaxing from rest (``e^{−2λt}`` <
    1e-5 left), for principal friction on a principal body and for a full ``Γ`` on a full
    inertia tensor whose principal frame is turned (``Γ`` and ``I`` do not commute)."""
    moments = np.array([1.0, 2.0, 3.0])
    if kind == "principal":
        inertia, axes = spinax.PrincipalMoments(jnp.asarray(moments)), np.eye(3)
        friction = jnp.array([0.6, 1.5, 2.4])
    else:
        axes = np.linalg.qr(np.random.default_rng(4).normal(size=(3, 3)))[0]
        axes = axes * np.sign(np.linalg.det(axes))
        inertia = spinax.InertiaTensor(jnp.asarray(axes @ np.diag(moments) @ axes.T))
        friction = jnp.array([[1.0, 0.3, 0.1], [0.3, 2.0, 0.2], [0.1, 0.2, 1.5]])
    bath = spinax.Langevin(KT, friction)
    ys = _final(spinax.RigidBody(inertia), _rest(N), 12.0, 0.05, bath, jax.random.key(7))
    omega_principal = np.asarray(ys.omega[-1]) @ axes  # ω^P = Rᵀ ω^B
    mean, se = _per_axis(moments * omega_principal**2)
    np.testing.assert_array_less(np.abs(mean - KT), 5 * se)
    assert np.all(se < 0.05 * KT)  # the test can tell kT from 0.75 kT


def test_sphere_angular_velocity_correlation():
    """A sphere from the canonical distribution: ``⟨ω(t)·ω(0)⟩ = e^{−γt/I} ⟨|ω(0)|²⟩``.

    For a sphere the rotor is exact and the OU step is exact, so there is no step bias; the
    estimator is the residual ``ω(t)·ω(0) − e^{−γt/I} |ω(0)|²``, of mean zero."""
    moment, gamma = 2.0, 0.8
    rng = np.random.default_rng(0)
    omega0 = rng.normal(size=(N, 3)) * np.sqrt(KT / moment)
    state0 = spinax.State(_rest(N).q, jnp.asarray(omega0))
    ts = jnp.array([0.5, 1.5, 3.0, 6.0])
    sol = spinax.integrate(
        spinax.RigidBody(spinax.Sphere(moment)),
        state0,
        0.0,
        6.0,
        0.1,
        bath=spinax.Langevin(KT, gamma),
        key=jax.random.key(3),
        saveat=dfx.SaveAt(ts=ts),
    )
    correlation = np.einsum("tnk,nk->tn", np.asarray(sol.ys.omega), omega0)
    decay = np.exp(-gamma * np.asarray(ts) / moment)
    residual = correlation - decay[:, None] * np.sum(omega0**2, -1)
    mean, se = residual.mean(1), residual.std(1, ddof=1) / np.sqrt(N)
    np.testing.assert_array_less(np.abs(mean), 5 * se)
    # the decay itself is resolved: the correlation at t = 6 is far from that at t = 0.5
    assert correlation[0].mean() - correlation[-1].mean() > 20 * se.max()


def test_same_key_same_trajectory_and_batch_independent():
    """The same key gives the same run bit for bit; body i of a batch of 3 moves exactly as
    body i of a batch of 5 (its noise depends on its index, not on the batch size)."""
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    bath = spinax.Langevin(KT, jnp.array([0.5, 1.0, 2.0]))
    omega = jnp.asarray(np.random.default_rng(1).normal(size=(5, 3)))
    five = spinax.State(_rest(5).q, omega)
    three = spinax.State(_rest(3).q, omega[:3])
    key = jax.random.key(11)
    a = _final(body, five, 1.0, 0.05, bath, key)
    b = _final(body, five, 1.0, 0.05, bath, key)
    c = _final(body, three, 1.0, 0.05, bath, key)
    other = _final(body, five, 1.0, 0.05, bath, jax.random.key(12))
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.omega, b.omega)
    np.testing.assert_array_equal(a.q[:, :3], c.q)
    np.testing.assert_array_equal(a.omega[:, :3], c.omega)
    assert not np.allclose(a.omega, other.omega)
    # unit norm without projection
    assert np.max(np.abs(np.linalg.norm(a.q, axis=-1) - 1)) < 1e-14


def test_gradient_of_mean_square_omega_in_friction():
    """``d⟨|ω(t)|²⟩/dγ`` for a sphere from rest against the derivative of
    ``(3kT/I)(1 − e^{−2γt/I})``: pathwise gradients at a fixed key, one per body (each body has
    its own γ), averaged; and the mean's gradient against central differences at that key."""
    moment, gamma, t1 = 2.0, 0.8, 1.5
    body = spinax.RigidBody(spinax.Sphere(moment))
    state0 = _rest(N)
    key = jax.random.key(5)

    def squares(gammas):
        bath = spinax.Langevin(KT, gammas[:, None])
        ys = spinax.integrate(body, state0, 0.0, t1, 0.1, bath=bath, key=key).ys
        return jnp.sum(ys.omega[-1] ** 2, -1)

    gammas = jnp.full(N, gamma)
    # One compiled program for the gradient and for the differences' values.
    total_and_grad = jax.jit(jax.value_and_grad(lambda g: jnp.sum(squares(g))))
    per_body = np.asarray(total_and_grad(gammas)[1])
    x = 2 * gamma * t1 / moment
    expected = (3 * KT / moment) * (2 * t1 / moment) * np.exp(-x)
    mean, se = per_body.mean(), per_body.std(ddof=1) / np.sqrt(N)
    assert abs(mean - expected) < 5 * se
    assert se < 0.1 * abs(expected)
    eps = 1e-5
    plus, minus = (total_and_grad(gammas + s * eps)[0] for s in (1, -1))
    np.testing.assert_allclose(mean, (plus - minus) / (2 * eps * N), rtol=1e-6)


def test_bad_input_names_the_field():
    body = spinax.RigidBody(spinax.Sphere(1.0))
    state0 = _rest(2)
    with pytest.raises(ValueError, match="kT"):
        spinax.Langevin(-1.0, 1.0)
    with pytest.raises(ValueError, match="kT"):
        spinax.Langevin(float("nan"), 1.0)
    with pytest.raises(ValueError, match="friction"):
        spinax.Langevin(1.0, jnp.array([1.0, -2.0, 1.0]))
    with pytest.raises(ValueError, match=r"friction.*positive-definite"):
        spinax.Langevin(1.0, jnp.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    with pytest.raises(ValueError, match=r"friction.*symmetry"):
        spinax.Brownian(1.0, jnp.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    bath = spinax.Langevin(1.0, 1.0)
    with pytest.raises(ValueError, match="key"):
        spinax.integrate(body, state0, 0.0, 1.0, 0.1, bath=bath)
    with pytest.raises(ValueError, match="dt0"):
        spinax.integrate(body, state0, 0.0, 1.0, bath=bath, key=jax.random.key(0))
    with pytest.raises(ValueError, match="does not run"):
        spinax.integrate(
            body, state0, 0.0, 1.0, 0.1, bath=bath, key=jax.random.key(0),
            solver=spinax.solvers.BrownianEuler(),
        )  # fmt: skip


def test_bad_body_under_jit_is_nan_in_itself_only():
    """A bath built under ``jit`` with one body's friction negative: that body is NaN, the
    others are as in a run without it."""
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    state0 = _rest(3)

    @jax.jit
    def run(friction):
        bath = spinax.Langevin(KT, friction)
        return spinax.integrate(body, state0, 0.0, 0.5, 0.05, bath=bath, key=jax.random.key(2)).ys

    good = jnp.array([[0.5, 1.0, 2.0]] * 3)
    bad = good.at[1, 2].set(-1.0)
    a, b = run(good), run(bad)
    assert np.all(np.isnan(b.omega[:, 1])) and np.all(np.isnan(b.q[:, 1]))
    np.testing.assert_array_equal(a.omega[:, [0, 2]], b.omega[:, [0, 2]])


@pytest.mark.slow
def test_weak_order_two_from_the_stationary_energy_bias():
    """The stationary ``⟨E_rot⟩ = 3kT/2`` is biased by the step only through the rotor (an
    asymmetric body's NO_SQUISH rotor does not keep ``E`` exactly): the bias at ``h`` and
    ``h/2`` has the ratio 4 of weak order 2, not the 2 of order 1. Energies averaged over 8
    saved times per body after relaxation; errors from the per-body spread."""
    n, kT = 40_000, 1.0
    moments = np.array([1.0, 2.0, 3.0])
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray(moments)))
    bath = spinax.Langevin(kT, jnp.array([0.3, 0.6, 0.9]))
    ts = jnp.arange(12.0, 40.1, 4.0)
    bias, se = [], []
    for dt in (1.0, 0.5):
        sol = spinax.integrate(
            body, _rest(n), 0.0, 40.0, dt, bath=bath, key=jax.random.key(3),
            saveat=dfx.SaveAt(ts=ts),
        )  # fmt: skip
        energy = 0.5 * np.sum(moments * np.asarray(sol.ys.omega) ** 2, -1).mean(0)
        bias.append(energy.mean() - 1.5 * kT)
        se.append(energy.std(ddof=1) / np.sqrt(n))
    big, small = bias
    assert big > 5 * se[0]  # the bias is resolved at h
    combined = np.hypot(se[1], se[0] / 4)
    assert abs(small - big / 4) < 5 * combined
    assert abs(small - big / 4) < abs(small - big / 2)

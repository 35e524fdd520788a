"""spinax.fit.fit: recovery of inertia and torque, noise and standard errors, torque-free
identifiability, batches.

Reference data come from a tight adaptive Dopri8 solve (rtol = atol = 1e-12), fits use fixed-step
Dopri8 (200 steps over 5 s), so the recovered values carry the fit's own discretisation error.
To keep compilation to a few programs, the scenes that share a model structure are fitted as one
batch (each body its own parameters), and the tests below read their rows.
"""

import re
import time

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

import spinax
from spinax import quaternion
from spinax.fit import (
    Model,
    Observations,
    PhysicalMoments,
    PhysicalTensor,
    PositiveMoments,
    Simulation,
    fit,
    identifiability,
    predict,
)

T = jnp.linspace(0.0, 5.0, 200)
FIT = dict(solver=dfx.Dopri8(), stepsize_controller=dfx.ConstantStepSize(), dt0=5.0 / 199)
# The default tier fits the whole horizon directly (stages=1), enough from these starts; the
# 256-body test uses the default polish (direct and continuation, the better kept).
DIRECT = dict(stages=1, progress=False)
REFERENCE = Simulation(
    solver=dfx.Dopri8(), stepsize_controller=dfx.PIDController(rtol=1e-12, atol=1e-12)
)
MOMENTS = np.array([1.3, 2.1, 2.9])
TORQUE = np.array([0.15, -0.25, 0.1])
OMEGA0 = np.array([0.6, 1.1, -0.8])
Q0 = np.array([0.8, 0.2, -0.4, 0.4]) / np.linalg.norm([0.8, 0.2, -0.4, 0.4])
OFF = np.array([1.3, 1.3, 0.7])  # the 30%-off start
TENSOR = np.array([[2.0, 0.3, -0.2], [0.3, 2.5, 0.15], [-0.2, 0.15, 3.0]])
NOISE = np.deg2rad(1.0)
N_BATCH, N_TRIALS = 16, 20
ADAM = optax.adam(2e-2)


def _scenes(rng, n_batch):
    """Truth rows: 0 the issue's body, 1 the same body torque-free, 2.. random bodies, last the
    full tensor. Returns tensors (N, 3, 3), torques, q0, omega0."""
    s = rng.uniform(0.3, 1.5, size=(n_batch, 3))
    moments = np.sum(s, axis=-1, keepdims=True) - s  # physical: I_k = Σs − s_k
    tensors = np.concatenate(
        [
            np.diag(MOMENTS)[None],
            np.diag(MOMENTS)[None],
            moments[:, :, None] * np.eye(3),
            TENSOR[None],
        ]
    )
    torques = np.concatenate(
        [TORQUE[None], np.zeros((1, 3)), rng.normal(0, 0.2, (n_batch, 3)), TORQUE[None]]
    )
    omega0 = np.concatenate(
        [OMEGA0[None], OMEGA0[None], rng.normal(0, 1, (n_batch, 3)), OMEGA0[None]]
    )
    q0 = np.array(quaternion.random(jax.random.key(7), (n_batch + 3,)))
    q0[:2] = Q0
    return tensors, torques, q0, omega0


@eqx.filter_jit
def _reference(truth):
    return eqx.filter_vmap(lambda m: predict(m, T, REFERENCE))(truth)


def _simulate(tensors, torques, q0, omega0):
    truth = Model(
        PhysicalTensor.from_inertia(tensors), spinax.BodyTorque(torques), q0=q0, omega0=omega0
    )
    return np.asarray(_reference(truth).q)


def _noisy(q, rng):
    noise = rng.normal(0, NOISE, size=(*q.shape[:-1], 3))
    return np.asarray(quaternion.multiply(q, quaternion.from_rotvec(noise)))


def _model(inertia, torques, q0, omega0, **flags):
    return Model(inertia, spinax.BodyTorque(torques), q0=q0, omega0=omega0, **flags)


@pytest.fixture(scope="module")
def scenes():
    rng = np.random.default_rng(6)
    tensors, torques, q0, omega0 = _scenes(rng, N_BATCH)
    return dict(
        q=_simulate(tensors, torques, q0, omega0),
        tensors=tensors,
        torques=torques,
        q0=q0,
        omega0=omega0,
        rng=rng,
    )


@pytest.fixture(scope="module")
def principal_batch(scenes):
    """One PositiveMoments fit of rows 0..17, N_TRIALS noisy copies of row 0, and a last body
    whose guess is NaN (it must not disturb the others)."""
    rows = slice(0, N_BATCH + 2)
    moments = np.diagonal(scenes["tensors"][rows], axis1=1, axis2=2)
    clean = scenes["q"][rows]
    noisy = _noisy(np.repeat(clean[:1], N_TRIALS, axis=0), scenes["rng"])

    def stack(x):
        x = x[rows]
        return np.concatenate([x, np.repeat(x[:1], N_TRIALS + 1, axis=0)])

    starts = moments * OFF
    # The torque-free body starts 30% off in a direction that keeps the order of its moments:
    # from MOMENTS * OFF (I2 > I3) Levenberg-Marquardt stops in a local minimum (loss 0.6).
    starts[1] = MOMENTS * np.array([1.3, 0.7, 1.3])
    log_starts = np.log(stack(starts))
    log_starts[-1] = np.nan
    start = PositiveMoments(log_starts)
    model = _model(start, stack(scenes["torques"]), stack(scenes["q0"]), stack(scenes["omega0"]))
    data = Observations(T, np.moveaxis(np.concatenate([clean, noisy, clean[:1]]), 0, 1))
    began = time.perf_counter()
    with pytest.warns(RuntimeWarning, match=rf"not finite for bodies \[{N_BATCH + 2 + N_TRIALS}\]"):
        result = fit(model, data, steps=0, noise=NOISE, **DIRECT, **FIT)
    jax.block_until_ready(result.model)
    wall = time.perf_counter() - began
    print(f"\nPositiveMoments batch of {data.q.shape[1]} bodies: fit incl. compile {wall:.1f} s")
    return result, moments, wall


def test_positive_moments_recovery(principal_batch):
    result, _moments, _ = principal_batch
    fitted = np.asarray(result.model.inertia.diagonal()[0])
    np.testing.assert_allclose(fitted, MOMENTS, rtol=1e-6)
    assert abs(fitted / MOMENTS - 1).max() < 1e-6
    assert bool(result.diagnostics.polish_converged[0])
    assert float(result.diagnostics.loss[0]) < 1e-14
    assert int(result.diagnostics.identifiability.rank[0]) == 3


def test_torque_free_determines_only_ratios(principal_batch):
    result, _moments, _ = principal_batch
    report = result.diagnostics.identifiability
    ratios_only = np.asarray(report.ratios_only)
    assert ratios_only[1] and not ratios_only[0] and not ratios_only[2 : N_BATCH + 2].any()
    assert int(report.rank[1]) == 2
    assert float(report.scale_sensitivity[1]) < 1e-10
    assert float(report.scale_sensitivity[0]) > 1e-3
    fitted = np.asarray(result.model.inertia.diagonal()[1])
    # Convention: the trace is held at the initial guess's.
    guess_trace = np.sum(MOMENTS * np.array([1.3, 0.7, 1.3]))
    assert np.sum(fitted) == pytest.approx(guess_trace, rel=1e-12)
    np.testing.assert_allclose(fitted / fitted.sum(), MOMENTS / MOMENTS.sum(), rtol=1e-6)
    np.testing.assert_allclose(fitted[1:] / fitted[0], MOMENTS[1:] / MOMENTS[0], rtol=1e-6)
    assert "only the ratios" in report.summary(1)
    assert "only the ratios" not in report.summary(0)


def test_batch_recovers_every_body(principal_batch):
    result, moments, _wall = principal_batch
    text = repr(result)
    n = N_BATCH + 2 + N_TRIALS + 1
    assert result.loss_history.shape == (0, n)  # no optimiser steps, n bodies
    assert text.startswith(f"FitResult of {n} bodies\nbody 0: loss ")
    assert "body 2: loss" in text and "body 3:" not in text
    assert f"... {n - 3} more bodies" in text and "only the ratios" in text  # body 1
    assert result.summary(5).startswith("loss ") and "I3" in result.summary(5)
    fitted = np.asarray(result.model.inertia.diagonal()[2 : N_BATCH + 2])
    np.testing.assert_allclose(fitted, moments[2:], rtol=1e-6)
    assert np.asarray(result.diagnostics.polish_converged[: N_BATCH + 2]).all()


def test_noise_standard_errors_cover_and_match_spread(principal_batch):
    result, _, _ = principal_batch
    rows = slice(N_BATCH + 2, -1)
    fitted = np.asarray(result.model.inertia.diagonal()[rows])
    report = result.diagnostics.identifiability
    errors = np.asarray(report.standard_errors[rows])
    assert report.names == ("I1", "I2", "I3")
    covered = np.all(np.abs(fitted - MOMENTS) <= 3 * errors, axis=1)
    assert covered.mean() >= 0.9
    ratio = errors.mean(axis=0) / fitted.std(axis=0, ddof=1)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio
    # Chordal residuals of 1° noise per axis: E|r|² = 3σ² per observation.
    loss = np.asarray(result.diagnostics.loss[rows])
    assert loss.mean() == pytest.approx(3 * NOISE**2, rel=0.05)


def test_a_bad_body_leaves_the_others_alone(principal_batch):
    result, _, _ = principal_batch
    assert np.isnan(float(result.diagnostics.loss[-1]))
    assert int(result.diagnostics.polish_steps[-1]) == 1  # stopped at its first evaluation
    assert np.isfinite(np.asarray(result.diagnostics.loss[:-1])).all()


def test_physical_moments_recovery(scenes):
    start = PhysicalMoments.from_inertia(MOMENTS * OFF)
    model = _model(start, TORQUE, Q0, OMEGA0)
    data = Observations(T, scenes["q"][0])
    result = fit(model, data, steps=0, **DIRECT, **FIT)
    # print(result) is the readable report, not array shapes.
    text = repr(result)
    assert str(result) == text and text.startswith("FitResult: loss ")
    assert "converged" in text and "Fisher information: rank 3 of 3" in text
    shown = [float(re.search(rf"{k} += +(\S+) ±", text).group(1)) for k in ("I1", "I2", "I3")]
    np.testing.assert_allclose(shown, MOMENTS, rtol=1e-6)
    assert "f64[" not in text and "Array" not in text
    np.testing.assert_allclose(result.model.inertia.diagonal(), MOMENTS, rtol=1e-6)
    assert isinstance(result.model.inertia, PhysicalMoments)
    fitted = result.diagnostics.identifiability
    assert fitted.rank == 3 and fitted.noise_estimated
    # The public report at the fitted model, for a stated σ: standard errors scale with σ.
    stated = identifiability(result.model, data, noise=0.01, simulation=Simulation(**FIT))
    assert not stated.noise_estimated and float(stated.noise) == 0.01
    np.testing.assert_allclose(stated.values, MOMENTS, rtol=1e-6)
    np.testing.assert_allclose(
        stated.standard_errors / 0.01, fitted.standard_errors / fitted.noise, rtol=1e-6
    )


def test_a_fit_from_principal_moments_returns_a_valid_model_and_consistent_report(scenes):
    """A plain ``PrincipalMoments`` start is fitted as ``PhysicalMoments`` (the triangle
    inequalities hold for every parameter value), and torque-free data then report
    "only the ratios", exactly as a ``PhysicalMoments`` start does, not "not meaningful"."""
    guess = np.array([1.5, 2.0, 2.6])  # physical, and in the order of the true moments
    model = _model(spinax.PrincipalMoments(guess), np.zeros(3), Q0, OMEGA0)
    assert isinstance(model.inertia, PhysicalMoments)
    np.testing.assert_allclose(model.inertia.diagonal(), guess, rtol=1e-14)
    result = fit(model, Observations(T, scenes["q"][1]), steps=0, **DIRECT, **FIT)
    fitted = np.asarray(result.model.inertia.diagonal())
    assert isinstance(result.model.inertia, PhysicalMoments)
    assert np.all(fitted > 0) and np.all(fitted.sum() - fitted > fitted)  # I_i + I_j > I_k
    spinax.PrincipalMoments(fitted)  # a valid model: its own checks pass
    np.testing.assert_allclose(fitted / fitted.sum(), MOMENTS / MOMENTS.sum(), rtol=1e-6)
    summary = result.diagnostics.identifiability.summary()
    assert "only the ratios" in summary and "not meaningful" not in summary
    loose = _model(spinax.PrincipalMoments(guess, physical=False), np.zeros(3), Q0, OMEGA0)
    assert isinstance(loose.inertia, PositiveMoments)
    held = _model(spinax.Sphere(jnp.asarray(2.0)), np.zeros(3), Q0, OMEGA0, fit_inertia=False)
    assert isinstance(held.inertia, spinax.Sphere)
    with pytest.raises(ValueError, match=r"Model\.inertia: a fitted Sphere"):
        _model(spinax.Sphere(jnp.asarray(2.0)), np.zeros(3), Q0, OMEGA0)


def test_rank_of_a_nearly_planar_physical_body_counts_every_moment():
    """I = (1, 2, 3 − 2e-9): PhysicalMoments' log s3 sits at log 1e-9, so its Jacobian column is
    1e-9 times the others. The rank (of the column-normalised J) still counts it: torque-free
    data give rank 2 of 3 and "only the ratios", as PositiveMoments does
    (test_torque_free_determines_only_ratios), with no "not meaningful" warning."""
    t = jnp.linspace(0.0, 2.0, 21)
    simulation = Simulation(dfx.Heun(), dfx.ConstantStepSize(), dt0=0.05)
    model = Model(PhysicalMoments.from_inertia([1.0, 2.0, 3.0 - 2e-9]), q0=Q0, omega0=OMEGA0)
    data = Observations(t, predict(model, t, simulation).q)
    report = identifiability(model, data, noise=0.01, simulation=simulation)
    assert int(report.rank) == 2 and bool(report.ratios_only)
    assert float(np.min(report.singular_values)) < 1e-6 * float(np.max(report.singular_values))
    assert "not meaningful" not in report.summary()


def test_physical_tensor_recovery(scenes):
    start = PhysicalTensor.from_inertia(np.diag(np.diagonal(TENSOR) * OFF))
    model = _model(start, TORQUE, scenes["q0"][-1], OMEGA0)
    result = fit(model, Observations(T, scenes["q"][-1]), steps=0, **DIRECT, **FIT)
    fitted = np.asarray(result.model.inertia.tensor())
    np.testing.assert_allclose(fitted, TENSOR, atol=1e-5 * np.abs(TENSOR).max())
    report = result.diagnostics.identifiability
    assert report.names == ("I11", "I22", "I33", "I12", "I13", "I23")
    assert int(report.rank) == 6 and not bool(report.ratios_only)


def test_known_torque_recovered_with_known_inertia(scenes, capsys):
    """Adam stage (with progress bar), then the Levenberg-Marquardt polish."""
    model = _model(
        spinax.PrincipalMoments(MOMENTS),
        np.zeros(3),
        Q0,
        OMEGA0,
        fit_inertia=False,
        fit_torque=True,
    )
    data = Observations(T, scenes["q"][0])
    result = fit(model, data, optimizer=ADAM, steps=15, stages=1, **FIT)
    np.testing.assert_allclose(result.model.torque.value, TORQUE, atol=1e-6 * np.abs(TORQUE).max())
    history = np.asarray(result.loss_history)
    assert history.shape == (15,) and history[-1] < 0.5 * history[0]
    assert float(result.diagnostics.initial_loss) == pytest.approx(history[0], rel=1e-10)
    report = result.diagnostics.identifiability
    assert report.names == (
        "I1",
        "I2",
        "I3",
        "torque.value[0]",
        "torque.value[1]",
        "torque.value[2]",
    )
    np.testing.assert_array_equal(report.standard_errors[:3], 0)  # the inertia is held
    assert "spinax.fit" in capsys.readouterr().err  # the tqdm bar


def test_fit_rejects_bad_arguments(scenes):
    model = _model(PositiveMoments.from_inertia(MOMENTS), TORQUE, Q0, OMEGA0)
    data = Observations(T, scenes["q"][0])
    with pytest.raises(ValueError, match="Observations"):
        fit(model, {"t": T, "q": scenes["q"][0]})
    with pytest.raises(ValueError, match="batch shape"):
        fit(model, Observations(T, np.moveaxis(scenes["q"][:2], 0, 1)))
    frozen = _model(PositiveMoments.from_inertia(MOMENTS), TORQUE, Q0, OMEGA0, fit_inertia=False)
    with pytest.raises(ValueError, match="no free parameters"):
        fit(frozen, data)


def test_free_selects_the_fitted_torque_fields():
    torque = spinax.Damping(0.3) + spinax.Gravity(2.0, [0.0, 0.0, 0.1])
    every = Model(
        PositiveMoments.from_inertia(MOMENTS), torque, q0=Q0, omega0=OMEGA0, fit_torque=True
    )
    free = jax.tree.leaves(eqx.filter(every, every.free()))
    assert len(free) == 1 + 4  # log moments; damping c, gravity mass, offset, g
    offset_only = Model(
        PositiveMoments.from_inertia(MOMENTS),
        torque,
        q0=Q0,
        omega0=OMEGA0,
        fit_inertia=False,
        fit_torque=lambda t: t.torques[1].offset,
        fit_initial_omega=True,
    )
    free = eqx.filter(offset_only, offset_only.free())
    np.testing.assert_array_equal(free.torque.torques[1].offset, [0.0, 0.0, 0.1])
    assert free.torque.torques[1].mass is None and free.inertia.log_moments is None
    np.testing.assert_array_equal(free.omega0, OMEGA0)
    # Joint scale: I → 2I and the fitted offset → 2·offset; the held mass stays.
    scaled = offset_only.scaled(2.0, torque=True)
    np.testing.assert_allclose(scaled.inertia.diagonal(), 2 * MOMENTS)
    np.testing.assert_allclose(scaled.torque.torques[1].offset, [0.0, 0.0, 0.2])
    assert float(scaled.torque.torques[1].mass) == 2.0


@pytest.mark.slow
def test_unknown_torque_and_inertia_share_one_scale(scenes):
    """Fitting I and a body torque together: I → cI, T → cT leaves the motion unchanged, so
    only I/tr(I) and T/tr(I) are identifiable; the trace is held at the guess's."""
    model = _model(
        PositiveMoments.from_inertia(MOMENTS * OFF), 0.5 * TORQUE, Q0, OMEGA0, fit_torque=True
    )
    result = fit(model, Observations(T, scenes["q"][0]), steps=0, progress=False, **FIT)
    report = result.diagnostics.identifiability
    assert bool(report.ratios_only) and bool(report.scale_includes_torque)
    assert int(report.rank) == 5
    fitted = np.asarray(result.model.inertia.diagonal())
    assert fitted.sum() == pytest.approx(np.sum(MOMENTS * OFF), rel=1e-12)
    scale = fitted.sum() / MOMENTS.sum()
    np.testing.assert_allclose(fitted, scale * MOMENTS, rtol=1e-6)
    np.testing.assert_allclose(result.model.torque.value, scale * TORQUE, rtol=1e-6)
    assert "scaling the inertia and torque" in report.summary()


@pytest.mark.slow
def test_batch_of_256_bodies():
    rng = np.random.default_rng(256)
    tensors, torques, q0, omega0 = _scenes(rng, 256)
    rows = slice(2, 258)
    q = _simulate(tensors[rows], torques[rows], q0[rows], omega0[rows])
    moments = np.diagonal(tensors[rows], axis1=1, axis2=2)
    model = _model(
        PositiveMoments.from_inertia(moments * OFF), torques[rows], q0[rows], omega0[rows]
    )
    data = Observations(T, np.moveaxis(q, 0, 1))
    began = time.perf_counter()
    result = fit(model, data, steps=0, progress=False, **FIT)
    jax.block_until_ready(result.model)
    print(f"\n256 bodies: fit incl. compile {time.perf_counter() - began:.1f} s")
    np.testing.assert_allclose(result.model.inertia.diagonal(), moments, rtol=1e-6)


@pytest.mark.slow
def test_noise_50_trials(scenes):
    rng = np.random.default_rng(50)
    noisy = _noisy(np.repeat(scenes["q"][:1], 50, axis=0), rng)
    rep = lambda x: np.repeat(np.asarray(x)[None], 50, axis=0)
    model = _model(
        PositiveMoments.from_inertia(rep(MOMENTS * OFF)), rep(TORQUE), rep(Q0), rep(OMEGA0)
    )
    result = fit(
        model, Observations(T, np.moveaxis(noisy, 0, 1)), steps=0, noise=NOISE, **DIRECT, **FIT
    )
    fitted = np.asarray(result.model.inertia.diagonal())
    errors = np.asarray(result.diagnostics.identifiability.standard_errors)
    covered = np.all(np.abs(fitted - MOMENTS) <= 3 * errors, axis=1)
    assert covered.mean() >= 0.9
    ratio = errors.mean(axis=0) / fitted.std(axis=0, ddof=1)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio

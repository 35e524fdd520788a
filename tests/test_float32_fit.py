"""float32 fits (issue 14): tolerances and thresholds follow the dtype; a failed fit says so.

The float64 defaults (inner solve rtol 1e-10, atol 1e-12; rank and scale thresholds 1e-8) are
below float32 round-off (eps = 1.2e-7): the solve rejected every step (NaN predictions) and the
inertia-torque scale degeneracy (sensitivity ~1e-7 in float32) went unseen.
"""

import diffrax as dfx
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax.fit import (
    Model,
    Observations,
    PositiveMoments,
    Simulation,
    default_controller,
    default_threshold,
    fit,
    identifiability,
    predict,
)

F32 = jnp.float32
MOMENTS = np.array([1.1, 1.7, 2.4])
TORQUE = np.array([0.2, -0.1, 0.15])
OMEGA0 = np.array([0.9, -0.4, 0.7])
Q0 = np.array([0.9, 0.3, 0.0, -0.3]) / np.linalg.norm([0.9, 0.3, 0.0, -0.3])
T = np.linspace(0.0, 3.0, 40)
STEPS = dict(solver=dfx.Tsit5(), stepsize_controller=dfx.ConstantStepSize(), dt0=3.0 / 78)


def _model(dtype, moments=MOMENTS, torque=TORQUE, **flags):
    return Model(
        PositiveMoments.from_inertia(spinax.PrincipalMoments(jnp.asarray(moments, dtype))),
        spinax.BodyTorque(jnp.asarray(torque, dtype)),
        q0=jnp.asarray(Q0, dtype),
        omega0=jnp.asarray(OMEGA0, dtype),
        **flags,
    )


def test_default_inner_solve_follows_the_dtype():
    """With the default controller a float32 prediction is finite and matches float64 to
    float32 accuracy (the float64 tolerances gave NaN at 176 of 200 times)."""
    eps32 = float(np.finfo(np.float32).eps)
    single_tol, double_tol = default_controller(F32), default_controller(jnp.float64)
    assert (double_tol.rtol, double_tol.atol) == (1e-10, 1e-12)
    assert min(single_tol.rtol, single_tol.atol) > 4 * eps32
    assert default_threshold(F32) == pytest.approx(eps32**0.5)
    simulation = Simulation(solver=dfx.Tsit5())
    single = predict(_model(F32), jnp.asarray(T, F32), simulation)
    double = predict(_model(jnp.float64), jnp.asarray(T), simulation)
    assert single.q.dtype == F32
    angle = spinax.quaternion.angle_between(single.q.astype(jnp.float64), double.q)
    assert float(jnp.max(angle)) < 2e-4
    np.testing.assert_allclose(single.omega, double.omega, rtol=0, atol=2e-4)


def test_float32_identifiability_sees_the_inertia_torque_scale():
    """At the true float32 model, with inertia and torque free: only the ratios are
    identifiable (I → cI with T → cT leaves the motion unchanged), so the rank is 5 of 6."""
    truth = _model(F32, fit_torque=True)
    reference = predict(truth, jnp.asarray(T, F32), Simulation(**STEPS))
    data = Observations(jnp.asarray(T, F32), reference.q, reference.omega)
    report = identifiability(truth, data, noise=1e-3, simulation=Simulation(**STEPS))
    assert bool(report.ratios_only) and bool(report.scale_includes_torque)
    assert int(report.rank) == 5
    assert 0 < float(report.scale_sensitivity) < np.sqrt(np.finfo(np.float32).eps)


def _data():
    reference = predict(_model(F32), jnp.asarray(T, F32), Simulation(**STEPS))
    return Observations(jnp.asarray(T, F32), reference.q, reference.omega)


@pytest.mark.slow
def test_float32_fit_converges():
    guess = _model(F32, MOMENTS * np.array([1.15, 0.9, 1.1]), TORQUE * 0.7, fit_torque=True)
    result = fit(guess, _data(), steps=0, stages=1, progress=False, **STEPS)
    diagnostics = result.diagnostics
    assert bool(diagnostics.polish_converged) and float(diagnostics.loss) < 1e-9
    assert bool(diagnostics.identifiability.ratios_only)
    fitted = np.asarray(result.model.inertia.diagonal(), np.float64)
    np.testing.assert_allclose(fitted / fitted[-1], MOMENTS / MOMENTS[-1], rtol=2e-4)
    scale = fitted[-1] / MOMENTS[-1]  # the shared inertia-torque scale
    torque = np.asarray(result.model.torque.value, np.float64)
    np.testing.assert_allclose(torque / scale, TORQUE, rtol=0, atol=2e-4)


@pytest.mark.slow
def test_float32_fit_that_fails_says_so():
    guess = _model(F32, MOMENTS * 1.1, TORQUE, fit_torque=False)
    tight = dict(solver=dfx.Tsit5(), stepsize_controller=dfx.PIDController(rtol=1e-12, atol=1e-12))
    with pytest.warns(RuntimeWarning, match=r"fit failed: the loss is not finite for bodies \[0\]"):
        result = fit(guess, _data(), steps=0, stages=1, progress=False, max_steps=64, **tight)
    assert not bool(result.diagnostics.polish_converged)

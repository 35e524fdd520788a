"""spinax.fit parameterisations: known values, physical validity for every raw value, scale,
and gradients of the fitting loss against central differences (finite at equal moments)."""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import spinax
from spinax.fit import (
    Loss,
    Model,
    Observations,
    PhysicalMoments,
    PhysicalTensor,
    PositiveMoments,
    Simulation,
    predict,
)
from spinax.fit._residuals import loss_and_gradient

MOMENTS = np.array([1.3, 2.1, 2.9])
# A body frame that is not principal: off-diagonal products of inertia, triangle inequality held.
TENSOR = np.array([[2.0, 0.3, -0.2], [0.3, 2.5, 0.1], [-0.2, 0.1, 3.0]])
raw = arrays(np.float64, 3, elements=st.floats(-4, 4))


def test_positive_moments_are_exp_of_raw():
    p = PositiveMoments(jnp.log(jnp.array([1.0, 2.0, 4.0])))
    np.testing.assert_allclose(p.diagonal(), [1.0, 2.0, 4.0], rtol=1e-15)
    np.testing.assert_allclose(
        PositiveMoments.from_inertia(MOMENTS).diagonal(), MOMENTS, rtol=1e-15
    )


def test_physical_moments_from_second_moments():
    # s = (1, 2, 3) ⇒ I = (s2 + s3, s1 + s3, s1 + s2) = (5, 4, 3).
    p = PhysicalMoments(jnp.log(jnp.array([1.0, 2.0, 3.0])))
    np.testing.assert_allclose(p.diagonal(), [5.0, 4.0, 3.0], rtol=1e-15)
    np.testing.assert_allclose(p.second_moments(), [1.0, 2.0, 3.0], rtol=1e-15)
    guess = spinax.PrincipalMoments(jnp.asarray(MOMENTS))
    np.testing.assert_allclose(PhysicalMoments.from_inertia(guess).diagonal(), MOMENTS, rtol=1e-14)


def test_physical_tensor_known_value_and_round_trip():
    # L = diag(1, 2, 3) ⇒ Σ = diag(1, 4, 9), tr Σ = 14, I = diag(13, 10, 5).
    p = PhysicalTensor(jnp.log(jnp.array([1.0, 2.0, 3.0])), jnp.zeros(3))
    np.testing.assert_allclose(p.tensor(), np.diag([13.0, 10.0, 5.0]), atol=1e-14)
    fitted = PhysicalTensor.from_inertia(TENSOR)
    np.testing.assert_allclose(fitted.tensor(), TENSOR, atol=1e-14)
    np.testing.assert_allclose(
        fitted.second_moment(), np.trace(TENSOR) / 2 * np.eye(3) - TENSOR, atol=1e-14
    )
    np.testing.assert_allclose(fitted.to_inertia().matrix, TENSOR, atol=1e-14)


def test_physical_tensor_apply_and_solve_match_numpy(rng):
    p = PhysicalTensor.from_inertia(TENSOR)
    v = rng.normal(size=(5, 3))
    np.testing.assert_allclose(p.apply(v), v @ TENSOR.T, atol=1e-13)
    np.testing.assert_allclose(p.solve(v), np.linalg.solve(TENSOR, v.T).T, atol=1e-13)


@pytest.mark.parametrize("cls", [PositiveMoments, PhysicalMoments, PhysicalTensor])
def test_scaled_multiplies_the_tensor(cls):
    p = cls.from_inertia(MOMENTS if cls is not PhysicalTensor else TENSOR)
    np.testing.assert_allclose(p.scaled(2.5).tensor(), 2.5 * p.tensor(), rtol=1e-14)
    np.testing.assert_allclose(p.trace(), np.trace(p.tensor()), rtol=1e-15)


def test_batched_parameters():
    guesses = np.array([[1.0, 1.5, 2.0], [2.0, 2.0, 3.0]])
    p = PhysicalMoments.from_inertia(guesses)
    assert p.log_second_moments.shape == (2, 3)
    np.testing.assert_allclose(p.diagonal(), guesses, rtol=1e-14)
    np.testing.assert_allclose(p.scaled(jnp.array([1.0, 3.0])).diagonal()[1], 3 * guesses[1])
    t = PhysicalTensor.from_inertia(np.stack([TENSOR, 2 * TENSOR]))
    np.testing.assert_allclose(t.tensor()[1], 2 * TENSOR, atol=1e-13)


@settings(max_examples=40, deadline=None)
@given(raw)
def test_physical_moments_always_satisfy_strict_triangle(theta):
    moments = np.asarray(PhysicalMoments(jnp.asarray(theta)).diagonal())
    total = moments.sum()
    assert np.all(moments > 0)
    assert np.all(total - 2 * moments > 0)  # I_i + I_j − I_k = 2 s_k > 0


@settings(max_examples=40, deadline=None)
@given(raw, arrays(np.float64, 3, elements=st.floats(-5, 5)))
def test_physical_tensor_always_physical(log_diagonal, lower):
    tensor = np.asarray(PhysicalTensor(jnp.asarray(log_diagonal), jnp.asarray(lower)).tensor())
    np.testing.assert_allclose(tensor, tensor.T, atol=0)
    moments = np.linalg.eigvalsh(tensor)
    scale = moments.max()
    assert moments.min() > 0
    # Σ's smallest eigenvalue, ½ tr I − λ_max(I), is positive: the strict triangle inequality.
    assert moments.sum() / 2 - moments.max() > -1e-12 * scale


def test_to_inertia_gives_the_physics_models():
    assert isinstance(PositiveMoments.from_inertia(MOMENTS).to_inertia(), spinax.PrincipalMoments)
    # PositiveMoments admits non-physical moments (triangle violated): a non-physical model.
    inertia = PositiveMoments.from_inertia([1.0, 1.0, 3.0]).to_inertia()
    assert not inertia.physical
    assert isinstance(PhysicalTensor.from_inertia(TENSOR).to_inertia(), spinax.InertiaTensor)


@pytest.mark.parametrize(
    ("cls", "guess", "problem"),
    [
        (PositiveMoments, [1.0, -1.0, 2.0], "positive"),
        (PhysicalMoments, [1.0, 1.0, 3.0], "triangle"),
        (PhysicalMoments, [1.0, 1.0, 2.0], "triangle"),  # planar: on the boundary
        (PhysicalTensor, np.diag([1.0, 1.0, 3.0]), "positive-definite"),
    ],
)
def test_bad_guesses_raise(cls, guess, problem):
    with pytest.raises(ValueError, match=problem):
        cls.from_inertia(jnp.asarray(guess))


def test_full_tensor_has_no_principal_diagonal():
    with pytest.raises(ValueError, match="principal"):
        PhysicalTensor.from_inertia(TENSOR).diagonal()


# Gradients of the fitting loss through the ODE solve. A cheap fixed-step solver suffices: the
# derivative of the discrete solution is compared with differences of the same discrete solution.
_SIM = Simulation(solver=dfx.Heun(), stepsize_controller=dfx.ConstantStepSize(), dt0=0.05)
_T = jnp.linspace(0.0, 2.0, 21)
_Q0 = jnp.array([0.9, 0.1, -0.3, 0.2]) / jnp.linalg.norm(jnp.array([0.9, 0.1, -0.3, 0.2]))
_OMEGA0 = jnp.array([0.4, -1.1, 0.8])
_TORQUE = spinax.BodyTorque(jnp.array([0.2, -0.1, 0.3]))


@eqx.filter_jit
def _losses_and_gradients(frees, fixed, data):
    return eqx.filter_vmap(loss_and_gradient, in_axes=(0, None, None, None, None))(
        frees, fixed, data, Loss("geodesic"), _SIM
    )


def _data():
    other = np.array([[1.8, -0.2, 0.1], [-0.2, 2.4, 0.25], [0.1, 0.25, 2.7]])
    truth = Model(PhysicalTensor.from_inertia(other), _TORQUE, q0=_Q0, omega0=_OMEGA0)
    return Observations(_T, predict(truth, _T, _SIM).q)


@pytest.mark.parametrize(
    ("cls", "guesses"),
    [
        (PositiveMoments, [MOMENTS, [2.0, 2.0, 2.0], [1.5, 1.5, 2.5]]),
        # ~15 s each on 2 cores; PositiveMoments runs by default, the same solve underneath
        pytest.param(
            PhysicalMoments, [MOMENTS, [2.0, 2.0, 2.0], [1.5, 1.5, 2.5]], marks=pytest.mark.slow
        ),
        pytest.param(
            PhysicalTensor,
            [TENSOR, np.diag([2.0, 2.0, 2.0]), np.diag([1.5, 1.5, 2.5])],
            marks=pytest.mark.slow,
        ),
    ],
    ids=["positive", "physical", "tensor"],
)
def test_loss_gradient_matches_central_differences(cls, guesses):
    """Generic, sphere and symmetric-top points: jacfwd through the solve vs differences."""
    data = _data()
    h = 1e-5
    models = [
        Model(cls.from_inertia(jnp.asarray(g)), _TORQUE, q0=_Q0, omega0=_OMEGA0) for g in guesses
    ]
    free, fixed = eqx.partition(models[0], models[0].free())
    flats = [jax.flatten_util.ravel_pytree(eqx.filter(m, m.free()))[0] for m in models]
    unravel = jax.flatten_util.ravel_pytree(free)[1]
    p = flats[0].shape[0]
    eye = np.eye(p)
    points = [f + s * h * eye[k] for f in flats for k in range(p) for s in (1, -1)]
    stacked = jnp.stack([*flats, *points])
    frees = jax.vmap(unravel)(stacked)
    values, gradients = _losses_and_gradients(frees, fixed, data)
    flat_gradients = jax.vmap(lambda g: jax.flatten_util.ravel_pytree(g)[0])(gradients)
    differences = np.asarray(values[len(flats) :]).reshape(len(flats), p, 2)
    central = (differences[..., 0] - differences[..., 1]) / (2 * h)
    analytic = np.asarray(flat_gradients[: len(flats)])
    assert np.all(np.isfinite(analytic))
    assert np.all(np.abs(analytic).max(axis=1) > 1e-3)  # not trivially zero
    np.testing.assert_allclose(analytic, central, rtol=1e-6, atol=1e-6 * np.abs(analytic).max())

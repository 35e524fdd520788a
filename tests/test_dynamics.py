"""Euler's equations, the rigid-body vector field and RigidBodyTerm with diffrax's own solvers."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import spinax
from spinax.models import ComponentState, split_damping


def test_euler_equations_equal_the_lecture_component_form(rng):
    """docs/lecture.md, example 8: ω̇_x = [T_x + ω_y ω_z (I_yy − I_zz)] / I_xx and cyclic."""
    n = 50
    moments = rng.uniform(0.5, 1.0, size=(n, 3))
    omega, torque = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    Ixx, Iyy, Izz = moments.T
    wx, wy, wz = omega.T
    Tx, Ty, Tz = torque.T
    lecture = np.stack(
        [
            (Tx + wy * wz * (Iyy - Izz)) / Ixx,
            (Ty + wz * wx * (Izz - Ixx)) / Iyy,
            (Tz + wx * wy * (Ixx - Iyy)) / Izz,
        ],
        axis=-1,
    )
    inertia = spinax.PrincipalMoments(jnp.asarray(moments))
    got = spinax.euler_equations(inertia, jnp.asarray(omega), jnp.asarray(torque))
    np.testing.assert_allclose(got, lecture, rtol=1e-13, atol=1e-14)


def test_euler_equations_are_frame_covariant(rng):
    """A full tensor V D Vᵀ in the body frame gives V times the principal-frame answer."""
    V = Rotation.random(4, random_state=7).as_matrix()
    D = rng.uniform(1, 2, size=(4, 3))
    tensor = spinax.InertiaTensor(jnp.asarray(np.einsum("nij,nj,nkj->nik", V, D, V)))
    omega, torque = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    principal = spinax.euler_equations(
        spinax.PrincipalMoments(jnp.asarray(D)),
        jnp.asarray(np.einsum("nji,nj->ni", V, omega)),
        jnp.asarray(np.einsum("nji,nj->ni", V, torque)),
    )
    got = spinax.euler_equations(tensor, jnp.asarray(omega), jnp.asarray(torque))
    np.testing.assert_allclose(got, np.einsum("nij,nj->ni", V, principal), rtol=1e-11, atol=1e-13)


def test_vector_field_quaternion_rate_lecture_example_7():
    """q = (0, 1/√2, 0, 1/√2), ω^B = (0, 0, 1): q̇ = ½ q ⊗ [0, ω] = (−1/(2√2), 0, −1/(2√2), 0)."""
    s = 1 / np.sqrt(2)
    state = spinax.State(jnp.array([0.0, s, 0.0, s]), jnp.array([0.0, 0.0, 1.0]))
    body = spinax.RigidBody(spinax.Sphere(1.0))
    derivative = spinax.vector_field(0.0, state, body)
    h = 1 / (2 * np.sqrt(2))
    np.testing.assert_allclose(derivative.q, [-h, 0, -h, 0], atol=1e-16)
    np.testing.assert_array_equal(derivative.omega, [0, 0, 0])


def test_rigid_body_term_is_an_ode_term_exposing_the_body(rng):
    body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])),
        spinax.GlobalTorque(jnp.array([0.0, 0.0, 1.0])),
    )
    term = spinax.RigidBodyTerm(body)
    assert isinstance(term, dfx.ODETerm)
    assert term.body is body
    q = rng.normal(size=(3, 4))
    state = spinax.State(
        jnp.asarray(q / np.linalg.norm(q, axis=-1, keepdims=True)),
        jnp.asarray(rng.normal(size=(3, 3))),
    )
    vf = term.vf(0.2, state, None)
    expected = spinax.vector_field(0.2, state, body)
    np.testing.assert_array_equal(vf.q, expected.q)
    np.testing.assert_array_equal(vf.omega, expected.omega)
    assert term.contr(1.0, 0.25) == -0.75
    scaled = term.prod(vf, 0.5)
    np.testing.assert_array_equal(scaled.omega, 0.5 * vf.omega)
    with pytest.raises(ValueError, match="RigidBody"):
        spinax.RigidBodyTerm(spinax.Sphere(1.0))


_BODY = spinax.RigidBody(
    spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])),
    spinax.Gravity(1.0, jnp.array([0.0, 0.1, 0.2])) + spinax.Damping(0.3),
)
_STATE0 = spinax.State(
    jnp.array([[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5]]),
    jnp.array([[0.3, 2.0, -0.4], [1.0, 0.0, 0.5]]),
)
_T1 = 0.5


@pytest.fixture(scope="module")
def reference():
    sol = dfx.diffeqsolve(
        spinax.RigidBodyTerm(_BODY),
        dfx.Dopri8(),
        0.0,
        _T1,
        None,
        _STATE0,
        stepsize_controller=dfx.PIDController(rtol=1e-12, atol=1e-12),
    )
    return sol.ys


# Implicit solvers take seconds to compile each: one per family runs by default, the rest are slow.
_slow = pytest.mark.slow


@pytest.mark.parametrize(
    "solver",
    [
        dfx.Tsit5(),
        dfx.Heun(),
        dfx.Kvaerno5(),
        pytest.param(dfx.Dopri5(), marks=_slow),
        pytest.param(dfx.Dopri8(), marks=_slow),
        pytest.param(dfx.Midpoint(), marks=_slow),
        pytest.param(dfx.Ralston(), marks=_slow),
        pytest.param(dfx.Bosh3(), marks=_slow),
        pytest.param(dfx.Kvaerno3(), marks=_slow),
        pytest.param(dfx.Kvaerno4(), marks=_slow),
    ],
    ids=lambda s: type(s).__name__,
)
def test_diffrax_solvers_accept_the_term_unchanged(solver, reference):
    """diffeqsolve(RigidBodyTerm(body), solver, ...) with an orientation-dependent torque."""
    sol = dfx.diffeqsolve(
        spinax.RigidBodyTerm(_BODY),
        solver,
        0.0,
        _T1,
        None,
        _STATE0,
        stepsize_controller=dfx.PIDController(rtol=1e-7, atol=1e-7),
    )
    assert sol.result == dfx.RESULTS.successful
    np.testing.assert_allclose(sol.ys.q, reference.q, atol=1e-5)
    np.testing.assert_allclose(sol.ys.omega, reference.omega, atol=1e-5)


@pytest.mark.parametrize(
    "solver",
    [
        dfx.KenCarp3(),
        pytest.param(dfx.KenCarp4(), marks=_slow),
        pytest.param(dfx.KenCarp5(), marks=_slow),
    ],
    ids=lambda s: type(s).__name__,
)
def test_imex_solvers_take_the_damping_split(solver, reference):
    """KenCarp gets MultiTerm(RigidBodyTerm(non-stiff part), DampingTerm(damping))."""
    terms = spinax.dynamics.imex_terms(_BODY)
    assert isinstance(terms.terms[0], spinax.RigidBodyTerm)
    assert isinstance(terms.terms[1].body.torque, spinax.Damping)
    sol = spinax.integrate(
        _BODY,
        _STATE0,
        0.0,
        _T1,
        solver=solver,
        stepsize_controller=dfx.PIDController(rtol=1e-7, atol=1e-7),
    )
    np.testing.assert_allclose(sol.ys.q, reference.q, atol=1e-5)
    np.testing.assert_allclose(sol.ys.omega, reference.omega, atol=1e-5)


def test_damping_split_and_damping_term_on_components():
    """``split_damping`` merges the linear laws and the proportional laws, keeps the rest; the
    implicit term is ``ω̇ = −I⁻¹(c ω + γ I ω)`` on a ``ComponentState`` with ``q̇ = 0``."""
    gravity = spinax.Gravity(1.0, jnp.array([0.0, 0.1, 0.2]))
    torque = (
        spinax.Damping(jnp.array([0.1, 0.2, 0.3]))
        + gravity
        + spinax.Damping(0.2)
        + spinax.ProportionalDamping(0.4)
    )
    split = split_damping(torque)
    coefficient = jnp.array([0.1, 0.2, 0.3]) + 0.2
    np.testing.assert_array_equal(split.linear.coefficient, coefficient)
    np.testing.assert_array_equal(split.proportional.gamma, 0.4)
    assert split.rest is gravity
    body = spinax.RigidBody(_BODY.inertia, torque)
    term = spinax.dynamics.imex_terms(body).terms[1]
    rate = term.vf(0.0, ComponentState.from_state(_STATE0), None).to_state()
    moments = jnp.array([1.0, 2.0, 3.0])
    expected = -(coefficient[None] * _STATE0.omega + 0.4 * moments[None] * _STATE0.omega)
    np.testing.assert_allclose(rate.omega, expected / moments[None], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(rate.q, 0.0)


def test_vector_field_is_jit_vmap_grad_safe():
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    state = spinax.State(jnp.array([1.0, 0, 0, 0]), jnp.zeros(3))

    def energy_rate(omega):
        derivative = spinax.vector_field(0.0, spinax.State(state.q, omega), body)
        return jnp.sum(body.inertia.apply(omega) * derivative.omega)  # dE/dt = 0 torque-free

    grad = jax.jit(jax.vmap(jax.grad(energy_rate)))(jnp.array([[0.0, 0, 0], [1.0, 2, 3]]))
    assert np.all(np.isfinite(grad))
    np.testing.assert_allclose(
        jax.vmap(energy_rate)(jnp.array([[0.3, -1.0, 2.0]])), [0.0], atol=1e-14
    )

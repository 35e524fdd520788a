"""Inertia models, torque laws, State and RigidBody: known values, oracles, validation."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import spinax


def _random_unit_quaternions(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _random_spd(rng, n):
    """Physical inertia tensors V diag(I) Vᵀ with I obeying the triangle inequality."""
    moments = rng.uniform(1, 2, size=(n, 3))
    V = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    return np.einsum("nij,nj,nkj->nik", V, moments, V), moments, V


# --- inertia: known values and oracles ---


def test_diagonal_models_known_values():
    omega = jnp.array([1.0, -2.0, 0.5])
    cases = [
        (spinax.Sphere(2.0), [2.0, 2.0, 2.0]),
        (spinax.SymmetricTop(3.0, 5.0), [3.0, 3.0, 5.0]),
        (spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0]),
    ]
    for model, moments in cases:
        np.testing.assert_array_equal(model.diagonal(), moments)
        np.testing.assert_array_equal(model.tensor(), np.diag(moments))
        np.testing.assert_allclose(model.apply(omega), np.array(moments) * np.array(omega))
        np.testing.assert_allclose(model.solve(omega), np.array(omega) / np.array(moments))
        m, q_bp = model.principal()
        np.testing.assert_array_equal(m, moments)
        np.testing.assert_array_equal(q_bp, [1.0, 0.0, 0.0, 0.0])


def test_inertia_tensor_matches_numpy(rng):
    matrix, moments, _ = _random_spd(rng, 8)
    model = spinax.InertiaTensor(jnp.asarray(matrix))
    L = rng.normal(size=(8, 3))
    np.testing.assert_allclose(
        model.apply(jnp.asarray(L)), np.einsum("nij,nj->ni", matrix, L), rtol=1e-14
    )
    np.testing.assert_allclose(
        model.solve(jnp.asarray(L)), np.linalg.solve(matrix, L[..., None])[..., 0], rtol=1e-12
    )
    principal, q_bp = model.principal()
    np.testing.assert_allclose(principal, np.sort(moments, axis=-1), rtol=1e-12)
    R = np.asarray(spinax.quaternion.to_matrix(q_bp))
    np.testing.assert_allclose(np.linalg.det(R), 1.0, rtol=1e-12)
    rebuilt = np.einsum("nij,nj,nkj->nik", R, np.asarray(principal), R)
    np.testing.assert_allclose(rebuilt, matrix, atol=1e-12)
    with pytest.raises(ValueError, match="need not be principal"):
        model.diagonal()


def test_inertia_tensor_solve_gradient_matches_inverse(rng):
    matrix, _, _ = _random_spd(rng, 1)
    L = jnp.asarray(rng.normal(size=3))

    def f(m):
        return jnp.sum(spinax.InertiaTensor(m).solve(L) ** 2)

    def g(m):
        return jnp.sum(jnp.linalg.solve(m, L) ** 2)

    m = jnp.asarray(matrix[0])
    a, b = jax.jit(jax.grad(f))(m), jax.jit(jax.grad(g))(m)
    np.testing.assert_allclose(a, 0.5 * (b + b.T), rtol=1e-10, atol=1e-12)


def test_batched_model_broadcasts_over_state_batch():
    model = spinax.PrincipalMoments(jnp.array([[1.0, 2.0, 3.0], [2.0, 2.0, 2.0]]))
    np.testing.assert_array_equal(model.apply(jnp.ones(3)), [[1, 2, 3], [2, 2, 2]])
    shared = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(shared.apply(jnp.ones((2, 3))), [[1, 2, 3], [1, 2, 3]])
    np.testing.assert_array_equal(spinax.Sphere(jnp.array([1.0, 4.0])).tensor()[1], 4 * np.eye(3))


# --- validation ---


@pytest.mark.parametrize(
    ("build", "condition"),
    [
        (lambda: spinax.PrincipalMoments(jnp.array([1.0, 1.0, 3.0])), "triangle"),
        (lambda: spinax.PrincipalMoments(jnp.array([2.0, 1.0, 2 / 3])), "triangle"),
        (
            lambda: spinax.PrincipalMoments(jnp.array([1.0, -2.0, 3.0]), physical=False),
            "positivity",
        ),
        (lambda: spinax.PrincipalMoments(jnp.array([1.0, jnp.nan, 3.0])), "finite"),
        (lambda: spinax.Sphere(0.0), "positivity"),
        (lambda: spinax.SymmetricTop(1.0, 2.5), "triangle"),
        (
            lambda: spinax.InertiaTensor(jnp.array([[2.0, 0.1, 0], [0, 2, 0], [0, 0, 2]])),
            "symmetry",
        ),
        (lambda: spinax.InertiaTensor(jnp.array([[1.0, 2, 0], [2, 1, 0], [0, 0, 1]])), "definite"),
        (lambda: spinax.InertiaTensor(jnp.diag(jnp.array([1.0, 1, 3]))), "triangle"),
        (lambda: spinax.Damping(-1.0), "non-negativity"),
        (lambda: spinax.ProportionalDamping(jnp.inf), "finite"),
        (lambda: spinax.BodyTorque(jnp.array([0.0, jnp.nan, 0.0])), "finite"),
    ],
)
def test_invalid_models_name_the_condition(build, condition):
    with pytest.raises(ValueError, match=condition):
        build()


def test_equality_boundary_and_opt_out_are_accepted():
    spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    spinax.PrincipalMoments(jnp.array([3.0, 1.0, 2.0]))
    spinax.SymmetricTop(1.0, 2.0)
    spinax.PrincipalMoments(jnp.array([2.0, 1.0, 2 / 3]), physical=False)
    spinax.InertiaTensor(jnp.diag(jnp.array([1.0, 1, 3])), physical=False)


def test_wrong_shapes_raise():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        spinax.PrincipalMoments(jnp.ones(4))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        spinax.InertiaTensor(jnp.eye(2))
    with pytest.raises(ValueError, match=r"State\.q"):
        spinax.State(jnp.ones(3), jnp.ones(3))
    with pytest.raises(ValueError, match="same batch shape"):
        spinax.State(jnp.ones((2, 4)), jnp.ones((3, 3)))
    with pytest.raises(ValueError, match="inertia model"):
        spinax.RigidBody(jnp.ones(3))


# --- torques ---


def _states(rng, n=5):
    return spinax.State(
        jnp.asarray(_random_unit_quaternions(rng, n)), jnp.asarray(rng.normal(size=(n, 3)))
    )


def test_torque_laws_against_scipy(rng):
    state = _states(rng)
    R = Rotation.from_quat(np.asarray(spinax.quaternion.to_xyzw(state.q))).as_matrix()
    t = 0.3
    np.testing.assert_array_equal(spinax.NoTorque()(t, state), np.zeros((5, 3)))
    value = np.array([1.0, -2.0, 0.5])
    np.testing.assert_array_equal(
        spinax.BodyTorque(jnp.asarray(value))(t, state), np.tile(value, (5, 1))
    )
    expected = np.einsum("nji,j->ni", R, value)  # Rᵀ T^G
    np.testing.assert_allclose(
        spinax.GlobalTorque(jnp.asarray(value))(t, state), expected, rtol=1e-13, atol=1e-15
    )
    omega = np.asarray(state.omega)
    np.testing.assert_allclose(spinax.Damping(0.5)(t, state), -0.5 * omega)
    per_axis = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(spinax.Damping(jnp.asarray(per_axis))(t, state), -per_axis * omega)
    mass, offset, g = 2.0, np.array([0.0, 0.1, 0.3]), np.array([0.0, 0.0, -9.81])
    weight_body = np.einsum("nji,j->ni", R, mass * g)
    np.testing.assert_allclose(
        spinax.Gravity(mass, jnp.asarray(offset))(t, state),
        np.cross(offset, weight_body),
        rtol=1e-13,
        atol=1e-15,
    )
    law = spinax.TorqueFunction(lambda t, s, args: args * t * s.omega)
    np.testing.assert_allclose(law(t, state, 2.0), 2.0 * t * omega)


def test_proportional_damping_is_callable_alone_with_its_inertia(rng):
    """``−γ I ω`` on a body (its inertia), alone (the law's own inertia: a full tensor here),
    and a clear error when it has none."""
    state = _states(rng)
    inertia = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    body = spinax.RigidBody(inertia, spinax.ProportionalDamping(0.7))
    expected = -0.7 * np.array([1.0, 2, 3]) * np.asarray(state.omega)
    np.testing.assert_allclose(body.torque_on(0.0, state), expected, rtol=1e-15)
    np.testing.assert_allclose(spinax.ProportionalDamping(0.7, inertia)(0.0, state), expected)
    matrix, _, _ = _random_spd(rng, 1)
    tensor = spinax.InertiaTensor(jnp.asarray(matrix[0]))
    alone = spinax.ProportionalDamping(jnp.asarray(0.7), tensor)
    expected = -0.7 * np.asarray(state.omega) @ matrix[0].T
    np.testing.assert_allclose(jax.jit(lambda s: alone(0.0, s))(state), expected, rtol=1e-14)
    with pytest.raises(ValueError, match="ProportionalDamping needs the inertia"):
        spinax.ProportionalDamping(0.7)(0.0, state)
    with pytest.raises(ValueError, match=r"ProportionalDamping\.inertia"):
        spinax.ProportionalDamping(0.7, "I")


def test_every_law_on_components_is_its_array_form(rng):
    """One formula per law: ``on_components`` (the solvers') stacked is ``law.on`` and, for
    the laws that need no inertia, ``law(t, state)``; a law written on arrays (a user's
    ``__call__``) joins a sum through the default ``on_components``; a law with neither
    formula says so."""
    state = _states(rng)
    inertia = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    components = inertia.components()
    q, omega = spinax._components.unstack(state.q), spinax._components.unstack(state.omega)
    user = spinax.TorqueFunction(lambda t, s, args: t * s.omega[..., ::-1])
    laws = [
        spinax.BodyTorque(jnp.array([1.0, -2.0, 0.5])),
        spinax.GlobalTorque(jnp.array([0.3, 0.2, -0.1])),
        spinax.Damping(jnp.array([0.1, 0.2, 0.3])),
        spinax.Gravity(2.0, jnp.array([0.0, 0.1, 0.3])),
        user,
    ]
    for law in [*laws, spinax.ProportionalDamping(0.4), sum(laws[1:], laws[0])]:
        value = spinax._components.stack(law.on_components(inertia, components, 0.3, q, omega))
        expected = law.on(inertia, 0.3, state)  # components may broadcast (BodyTorque's do)
        np.testing.assert_array_equal(np.broadcast_to(value, expected.shape), expected)
    for law in laws:
        np.testing.assert_array_equal(law(0.3, state), law.on(inertia, 0.3, state))
    np.testing.assert_allclose(user(0.3, state), 0.3 * np.asarray(state.omega)[:, ::-1])

    class Formless(spinax.AbstractTorque):
        pass

    with pytest.raises(TypeError, match="Formless: a torque law defines on_components"):
        Formless()(0.0, state)


def test_torques_add(rng):
    state = _states(rng)
    inertia = spinax.Sphere(2.0)
    total = (
        spinax.Damping(0.5)
        + spinax.BodyTorque(jnp.array([1.0, 0, 0]))
        + spinax.ProportionalDamping(0.25)
    )
    assert len(total.torques) == 3
    body = spinax.RigidBody(inertia, total)
    omega = np.asarray(state.omega)
    expected = -0.5 * omega + np.array([1.0, 0, 0]) - 0.25 * 2.0 * omega
    np.testing.assert_allclose(body.torque_on(0.0, state), expected, rtol=1e-14)


def test_batched_torque_parameters(rng):
    state = _states(rng, 2)
    law = spinax.Damping(jnp.array([[1.0], [3.0]]))  # isotropic, one coefficient per body
    np.testing.assert_allclose(law(0.0, state), -np.array([[1.0], [3.0]]) * np.asarray(state.omega))


def test_rigid_body_omega_dot_and_default_torque(rng):
    state = _states(rng)
    inertia = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    body = spinax.RigidBody(inertia)
    assert isinstance(body.torque, spinax.NoTorque)
    np.testing.assert_allclose(
        body.omega_dot(0.0, state), spinax.euler_equations(inertia, state.omega, jnp.zeros((5, 3)))
    )


def test_state_projected_keeps_zero_quaternion():
    state = spinax.State(jnp.array([[2.0, 0, 0, 0], [0.0, 0, 0, 0]]), jnp.ones((2, 3)))
    np.testing.assert_array_equal(state.projected().q, [[1, 0, 0, 0], [0, 0, 0, 0]])
    assert state.batch_shape == (2,)


def _primitives(jaxpr, inside_loop=False):
    """``(name, inside a while loop)`` for every primitive of a jaxpr and its sub-jaxprs."""
    for eqn in jaxpr.eqns:
        yield eqn.primitive.name, inside_loop
        for value in eqn.params.values():
            for sub in value if isinstance(value, tuple | list) else (value,):
                sub = getattr(sub, "jaxpr", sub)
                if isinstance(sub, jax.extend.core.Jaxpr):
                    yield from _primitives(sub, inside_loop or eqn.primitive.name == "while")


def test_the_principal_frame_is_computed_once_per_run_not_per_step(rng):
    """A full tensor's eigen-decomposition (its components' principal frame) happens outside
    the time loop, for the schemes written in principal axes; none for a diagonal model."""
    matrix, _, _ = _random_spd(rng, 2)
    state = _states(rng, 2)
    diagonal = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
    for inertia, tensor in ((spinax.InertiaTensor(jnp.asarray(matrix)), True), (diagonal, False)):
        body = spinax.RigidBody(inertia, spinax.BodyTorque(jnp.array([0.1, 0.2, 0.3])))
        for solver in (spinax.solvers.NoSquish(), spinax.solvers.ExactFreeSplitting()):
            run = functools.partial(spinax.integrate, body, t0=0.0, t1=0.1, dt0=0.01, solver=solver)
            jaxpr = jax.make_jaxpr(lambda s, run=run: run(s).ys.q)(state)
            eighs = [loop for name, loop in _primitives(jaxpr.jaxpr) if name == "eigh"]
            assert eighs and not any(eighs) if tensor else not eighs, (inertia, solver)

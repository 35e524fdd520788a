"""Bad input (issue 14): one policy for the algebra, the models and ``integrate``.

A concrete bad value is a ``ValueError`` naming the argument, the problem and the batch index
(none for one element); under ``jit``/``vmap``/``grad`` exactly the offending body is NaN and
every other body is bit for bit what it would be with a harmless body in its place, adaptive
step-size control included. Bitwise comparisons are made within one compiled program (a batch
of another size is another program, whose round-off differs).
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax import euler, matrix, quaternion

ZERO_Q = np.zeros(4)
ONE_Q = np.array([1.0, 0.0, 0.0, 0.0])
REFLECTION = np.diag([1.0, -1.0, 1.0])  # det −1
SINGULAR = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])  # det 0
ROTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

# (function of one array argument, bad value, good value, problem)
CONVERSIONS = [
    (quaternion.normalize, ZERO_Q, ONE_Q, "zero quaternion"),
    (quaternion.inverse, ZERO_Q, ONE_Q, "zero quaternion"),
    (quaternion.to_matrix, ZERO_Q, ONE_Q, "zero quaternion"),
    (quaternion.to_rotvec, ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda q: quaternion.to_axis_angle(q)[1], ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda q: quaternion.angle_between(ONE_Q, q), ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda q: quaternion.slerp(q, ONE_Q, 0.25), ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda a: quaternion.from_axis_angle(a, 0.7), np.zeros(3), np.ones(3), "zero vector"),
    (quaternion.from_matrix, REFLECTION, ROTATION, "determinant <= 0"),
    (matrix.to_quaternion, -np.eye(3), ROTATION, "determinant <= 0"),
    (matrix.orthonormalize, SINGULAR, 1.1 * ROTATION, "determinant <= 0"),
    (matrix.from_quaternion, ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda q: euler.from_quaternion(q, "zyx"), ZERO_Q, ONE_Q, "zero quaternion"),
    (lambda R: euler.from_matrix(R, "XYZ"), REFLECTION, ROTATION, "determinant <= 0"),
]


@pytest.mark.parametrize("fn, bad, good, problem", CONVERSIONS)
def test_unbatched_bad_input_raises_like_batched(fn, bad, good, problem):
    with pytest.raises(ValueError, match=problem) as unbatched:
        fn(jnp.asarray(bad))
    assert "batch index" not in str(unbatched.value)
    batch = jnp.asarray(np.stack([good, bad, good, bad]))
    with pytest.raises(ValueError, match=rf"{problem}.* at batch index \(1,\), \(3,\)"):
        fn(batch)
    traced = jax.jit(fn)
    assert np.all(np.isnan(np.asarray(traced(jnp.asarray(bad)))))
    np.testing.assert_allclose(traced(jnp.asarray(good)), fn(jnp.asarray(good)), atol=1e-15)


# --- models ---

GOOD_MOMENTS = np.array([[1.5, 2.0, 2.5], [1.5, 1.5, 1.5], [2.0, 3.0, 4.0], [1.0, 1.2, 1.4]])


def test_concrete_invalid_models_name_the_batch_index():
    moments = GOOD_MOMENTS.copy()
    moments[2] = [1.0, 1.0, 2.5]  # 1 + 1 < 2.5
    with pytest.raises(ValueError, match=r"triangle inequality .* at batch index \(2,\)$"):
        spinax.PrincipalMoments(jnp.asarray(moments))
    with pytest.raises(ValueError, match=r"triangle inequality .* is violated$"):
        spinax.PrincipalMoments(jnp.asarray(moments[2]))
    grid = np.broadcast_to(GOOD_MOMENTS[0], (2, 3, 3)).copy()
    grid[1, 2, 0] = -1.0
    with pytest.raises(ValueError, match=r"positivity .* at batch index \(1, 2\)$"):
        spinax.PrincipalMoments(jnp.asarray(grid))
    with pytest.raises(ValueError, match=r"Sphere: finite values .* at batch index \(3,\)$"):
        spinax.Sphere(jnp.array([1.0, 2.0, 3.0, np.inf]))
    with pytest.raises(ValueError, match=r"SymmetricTop: the triangle .* batch index \(0,\)$"):
        spinax.SymmetricTop(jnp.array([1.0, 1.0]), jnp.array([2.5, 1.0]))
    tensors = np.stack([np.eye(3), np.eye(3) + 0.1 * np.triu(np.ones((3, 3)), 1)])
    with pytest.raises(ValueError, match=r"symmetry .* at batch index \(1,\)$"):
        spinax.InertiaTensor(jnp.asarray(tensors))
    with pytest.raises(ValueError, match=r"Damping: non-negativity .* batch index \(1,\)$"):
        spinax.Damping(jnp.array([0.5, -0.1]))


@pytest.mark.parametrize(
    "build, bad",
    [
        (lambda m: spinax.PrincipalMoments(m).moments, [3.0, 1.0, 1.5]),
        (lambda m: spinax.SymmetricTop(m[..., 0], m[..., 2]).diagonal(), [1.0, 1.0, 2.2]),
        (lambda m: spinax.Sphere(m[..., 0]).diagonal(), [-1.0, 1.0, 1.0]),
        (lambda m: spinax.InertiaTensor(jax.vmap(jnp.diag)(m)).tensor(), [1.0, 4.0, 1.0]),
    ],
)
def test_traced_invalid_model_is_nan_in_that_body_only(build, bad):
    moments = jnp.asarray(GOOD_MOMENTS).at[1].set(jnp.asarray(bad))
    out = np.asarray(jax.jit(build)(moments))
    assert np.all(np.isnan(out[1]))
    good = np.asarray(jax.jit(build)(jnp.asarray(GOOD_MOMENTS)))
    np.testing.assert_array_equal(np.delete(out, 1, 0), np.delete(good, 1, 0))
    mapped = np.asarray(jax.vmap(lambda m: build(m[None])[0])(moments))
    assert np.all(np.isnan(mapped[1])) and np.all(np.isfinite(np.delete(mapped, 1, 0)))


def test_model_built_under_jit_and_grad_poisons_only_its_body():
    """A model built inside ``jit`` (integrated) and inside ``grad`` (Euler's equations): a row
    violating the triangle inequality is NaN, and every other body and its gradient equal, bit
    for bit, those of the same program with a valid row there."""
    omega0 = jnp.array([[0.4, -0.3, 0.9], [0.5, 0.1, 0.0], [1.1, 0.2, -0.5], [-0.7, 0.8, 0.1]])
    torque = jnp.array([[0.1, 0.0, -0.2], [0.0, 0.1, 0.0], [0.0, 0.3, 0.0], [0.2, 0.2, 0.2]])
    state0 = spinax.State(quaternion.random(jax.random.key(3), (4,)), omega0)
    body = lambda m: spinax.RigidBody(spinax.PrincipalMoments(m), spinax.BodyTorque(torque))

    @jax.jit
    def run(moments):
        ts = jnp.linspace(0.0, 1.0, 3)
        sol = spinax.integrate(
            body(moments), state0, 0.0, 1.0, 0.25, solver=dfx.Heun(), saveat=dfx.SaveAt(ts=ts)
        )
        return sol.ys.q

    def loss(moments):  # weighted |ω̇|² of every body
        omega_dot = body(moments).omega_dot(0.0, state0)
        return jnp.sum(jnp.arange(1.0, 5.0)[:, None] * omega_dot**2)

    gradient = jax.jit(jax.grad(loss))
    bad = jnp.asarray(GOOD_MOMENTS).at[1].set(jnp.array([1.0, 1.0, 2.5]))
    good = jnp.asarray(GOOD_MOMENTS)
    bad_q, good_q = run(bad), run(good)
    assert np.all(np.isnan(bad_q[:, 1]))
    np.testing.assert_array_equal(np.delete(bad_q, 1, 1), np.delete(good_q, 1, 1))
    bad_grad, good_grad = gradient(bad), gradient(good)
    np.testing.assert_array_equal(np.delete(bad_grad, 1, 0), np.delete(good_grad, 1, 0))
    assert np.all(np.isfinite(good_grad))


# --- integrate: state, times, shapes and dtypes ---

BODY = spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray(GOOD_MOMENTS)), spinax.NoTorque())
FIXED = dict(solver=spinax.solvers.RKMK4())


def _state(n=4):
    q = quaternion.random(jax.random.key(11), (n,))
    omega = jnp.asarray(np.linspace(-1.0, 1.0, 3 * n).reshape(n, 3))
    return spinax.State(q, omega)


@pytest.mark.parametrize(
    "field, index, value, problem",
    [
        ("q", 2, [np.nan, 0.0, 0.0, 1.0], r"state0\.q has NaN or infinite entries"),
        ("q", 0, [1.0, np.inf, 0.0, 0.0], r"state0\.q has NaN or infinite entries"),
        ("omega", 3, [0.0, -np.inf, 0.0], r"state0\.omega has NaN or infinite entries"),
        ("q", 1, [0.0, 0.0, 0.0, 0.0], r"state0\.q is a zero quaternion"),
        ("q", 3, [0.6, 0.8, 0.0, 0.1], r"state0\.q is not a unit quaternion"),
        # finite entries whose squares overflow: not unit, though their norm is not finite
        ("q", 2, [1e200, -1e200, 0.0, 0.0], r"state0\.q is not a unit quaternion"),
        ("omega", 1, [np.nan, 0.0, 1e300], r"state0\.omega has NaN or infinite entries"),
    ],
)
def test_integrate_rejects_a_bad_state(field, index, value, problem):
    state = _state()
    state = spinax.State(
        state.q.at[index].set(jnp.asarray(value)) if field == "q" else state.q,
        state.omega.at[index].set(jnp.asarray(value)) if field == "omega" else state.omega,
    )
    with pytest.raises(ValueError, match=rf"{problem}.* at batch index \({index},\)$"):
        spinax.integrate(BODY, state, 0.0, 1.0, 0.1, **FIXED)
    one = jax.tree.map(lambda x: x[index], state)
    single = spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray(GOOD_MOMENTS[index])))
    with pytest.raises(ValueError, match=rf"{problem}[^\n]*$") as error:
        spinax.integrate(single, one, 0.0, 1.0)  # exact path
    assert "batch index" not in str(error.value)
    assert not bool(spinax.valid_bodies(BODY, state)[index])


def test_unit_tolerance_of_the_initial_quaternion():
    state = _state()
    inside = spinax.State(state.q.at[0].multiply(1 + 0.9e-5), state.omega)
    spinax.integrate(BODY, inside, 0.0, 0.2, 0.1, **FIXED)
    outside = spinax.State(state.q.at[0].multiply(1 - 1.1e-5), state.omega)
    with pytest.raises(ValueError, match=r"not a unit quaternion .*1e-05.*\(0,\)"):
        spinax.integrate(BODY, outside, 0.0, 0.2, 0.1, **FIXED)


def test_traced_bad_state_is_nan_in_that_body_only():
    state = _state()
    run = jax.jit(
        lambda q, omega: spinax.integrate(BODY, spinax.State(q, omega), 0.0, 1.0, 0.1, **FIXED).ys
    )
    good = run(state.q, state.omega)
    for q, omega, index in [
        (state.q.at[2].set(0.0), state.omega, 2),
        (state.q.at[0].multiply(1.5), state.omega, 0),
        (state.q, state.omega.at[3, 1].set(jnp.nan), 3),
    ]:
        out = run(q, omega)
        assert np.all(np.isnan(out.q[:, index])) and np.all(np.isnan(out.omega[:, index]))
        for a, b in ((out.q, good.q), (out.omega, good.omega)):
            np.testing.assert_array_equal(np.delete(a, index, 1), np.delete(b, index, 1))


@pytest.mark.parametrize(
    "t0, t1, dt0, problem",
    [
        (np.nan, 1.0, 0.1, r"t0 must be finite; got nan"),
        (0.0, np.nan, None, r"t1 must be finite; got nan"),
        (0.0, 1.0, np.nan, r"dt0 must be finite; got nan"),
        (0.0, np.inf, 0.1, r"t1 must be finite; got inf"),
        (0.0, -np.inf, None, r"t1 must be finite; got -inf"),
        (0.0, 2.0, 0.0, r"dt0 must be nonzero"),
        (0.0, 2.0, -0.1, r"dt0 must have the sign of t1 − t0 .* forwards.*got dt0 = -0\.1"),
        (3.0, 1.0, 0.25, r"dt0 must have the sign of t1 − t0 .* backwards.*got dt0 = 0\.25"),
    ],
)
def test_integrate_rejects_bad_times(t0, t1, dt0, problem):
    with pytest.raises(ValueError, match=problem):
        spinax.integrate(BODY, _state(), t0, t1, dt0, **FIXED)


def test_backwards_integration_with_a_negative_step_is_accepted():
    sol = spinax.integrate(BODY, _state(), 1.0, 0.0, -0.25, **FIXED)
    assert np.all(np.isfinite(sol.ys.q))


@pytest.mark.parametrize(
    "kwargs",
    [dict(), dict(dt0=0.25, solver=spinax.solvers.RKMK4()), dict(solver=spinax.solvers.RKMK32())],
    ids=["exact", "fixed", "adaptive"],
)
def test_empty_batch_gives_empty_results(kwargs):
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.ones((0, 3))), spinax.NoTorque())
    state = spinax.State(jnp.zeros((0, 4)), jnp.zeros((0, 3)))
    ts = jnp.linspace(0.0, 1.0, 3)
    sol = spinax.integrate(body, state, 0.0, 1.0, saveat=dfx.SaveAt(ts=ts), **kwargs)
    assert sol.ys.q.shape == (3, 0, 4) and sol.ys.omega.shape == (3, 0, 3)
    assert sol.result == dfx.RESULTS.successful
    assert spinax.valid_bodies(body, state).shape == (0,)


def test_dtypes_other_than_float32_and_float64_are_refused():
    with pytest.raises(
        ValueError,
        match=r"PrincipalMoments\.moments must be float32 or float64; got dtype complex128",
    ):
        spinax.PrincipalMoments(jnp.array([1.0, 2.0, 2.5], dtype=jnp.complex128))
    with pytest.raises(ValueError, match=r"InertiaTensor parameters .* float16"):
        spinax.InertiaTensor(jnp.eye(3, dtype=jnp.float16))
    state = _state()
    with pytest.raises(ValueError, match=r"State\.q must be float32 or float64; got dtype float16"):
        spinax.State(state.q.astype(jnp.float16), state.omega.astype(jnp.float16))
    with pytest.raises(ValueError, match=r"State\.omega must be .* got dtype complex128"):
        spinax.State(state.q, state.omega.astype(jnp.complex128))
    with pytest.raises(ValueError, match=r"^q must be float32 or float64; got dtype bfloat16"):
        quaternion.to_matrix(jnp.ones(4, jnp.bfloat16))
    with pytest.raises(ValueError, match=r"^R must be float32 or float64; got dtype complex64"):
        matrix.orthonormalize(jnp.eye(3, dtype=jnp.complex64))
    law = spinax.TorqueFunction(_ComplexLaw(jnp.ones(3, jnp.complex128)))
    with pytest.raises(ValueError, match="body parameters must be float32 or float64"):
        spinax.integrate(spinax.RigidBody(BODY.inertia, law), state, 0.0, 1.0)
    smuggled = jax.tree.map(lambda x: x.astype(jnp.complex128), BODY)  # past the constructor
    with pytest.raises(ValueError, match="body parameters must be float32 or float64"):
        spinax.integrate(smuggled, state, 0.0, 1.0)


class _ComplexLaw(eqx.Module):
    """A user torque law holding a complex parameter."""

    gain: jax.Array

    def __call__(self, t, state, args):
        return jnp.real(self.gain) * state.omega


# --- adaptive batches: a non-finite body leaves step-size control ---

ADAPTIVE = dict(
    solver=spinax.Renormalise(dfx.Tsit5()),
    stepsize_controller=dfx.PIDController(rtol=1e-9, atol=1e-9),
    saveat=dfx.SaveAt(ts=jnp.linspace(0.0, 1.5, 4)),
)


def _adaptive_run():
    moments = jnp.asarray(GOOD_MOMENTS)

    def run(q, omega, torque, poison_after):
        def law(t, state, args):
            # body k's torque becomes NaN after poison_after[k] (inf: never)
            return jnp.where((t > poison_after)[:, None], jnp.nan, torque)

        body = spinax.RigidBody(spinax.PrincipalMoments(moments), spinax.TorqueFunction(law))
        sol = spinax.integrate(body, spinax.State(q, omega), 0.0, 1.5, **ADAPTIVE)
        return sol.ys, sol.stats["num_steps"], sol.stats["num_rejected_steps"]

    return jax.jit(run)


def test_adaptive_batch_a_nan_body_leaves_step_control():
    """Entry (NaN, inf) and mid-run (a torque that turns NaN at t = 0.6) faults: every other
    body is bit for bit the run with a resting torque-free body in that slot, with the same
    step counts; against the batch without that body (another program) equal to round-off
    with the same number of steps."""
    run = _adaptive_run()
    state = _state()
    torque = jnp.array([[0.2, -0.1, 0.3], [0.0, 0.0, 0.0], [-0.3, 0.2, 0.1], [0.1, 0.4, -0.2]])
    never = jnp.full(4, jnp.inf)
    at_rest = state.omega.at[1].set(0.0)
    ref, ref_steps, ref_rejected = run(state.q, at_rest, torque, never)
    faults = [
        (state.q, state.omega.at[1].set(jnp.nan), never),
        (state.q.at[1].set(jnp.inf), at_rest, never),
        (state.q, at_rest, never.at[1].set(0.6)),
    ]
    for q, omega, poison_after in faults:
        out, steps, rejected = run(q, omega, torque, poison_after)
        assert (int(steps), int(rejected)) == (int(ref_steps), int(ref_rejected))
        for a, b in ((out.q, ref.q), (out.omega, ref.omega)):
            np.testing.assert_array_equal(np.delete(a, 1, 1), np.delete(b, 1, 1))
    ts = np.asarray(ADAPTIVE["saveat"].subs.ts)
    assert np.all(np.isfinite(out.q[ts < 0.6, 1])) and np.all(np.isnan(out.q[ts > 0.6, 1]))

    keep = np.array([0, 2, 3])
    sub_body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.asarray(GOOD_MOMENTS[keep])),
        spinax.TorqueFunction(lambda t, s, args: torque[keep]),
    )
    alone = spinax.integrate(
        sub_body, spinax.State(state.q[keep], state.omega[keep]), 0.0, 1.5, **ADAPTIVE
    )
    assert int(alone.stats["num_steps"]) == int(ref_steps)
    np.testing.assert_allclose(alone.ys.q, ref.q[:, keep], rtol=0, atol=1e-13)


def test_valid_bodies_finds_every_kind_of_bad_body():
    """Everything built under ``jit``: a zero and a non-unit q, an invalid inertia row, a NaN
    torque parameter and a NaN ω; the mask is False exactly there."""
    state = _state(6)
    moments = np.concatenate([GOOD_MOMENTS, GOOD_MOMENTS[:2]])
    moments[3] = [1.0, 1.0, 3.0]
    torque = np.zeros((6, 3))
    torque[4, 1] = np.nan
    q = state.q.at[0].set(0.0).at[2].multiply(1.01)
    omega = state.omega.at[5, 2].set(jnp.nan)

    @jax.jit
    def mask(moments, torque, q, omega):
        body = spinax.RigidBody(spinax.PrincipalMoments(moments), spinax.BodyTorque(torque))
        return spinax.valid_bodies(body, spinax.State(q, omega))

    np.testing.assert_array_equal(
        mask(jnp.asarray(moments), jnp.asarray(torque), q, omega),
        [False, True, False, False, False, False],
    )
    np.testing.assert_array_equal(spinax.valid_bodies(BODY, _state()), [True] * 4)


# --- overflows, spans and batch mismatches (issue 28) ---

_ONE = spinax.State(jnp.array([0.6, 0.0, 0.8, 0.0]), jnp.array([0.2, -0.7, 1.3]))
_BODY = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.2, 1.9, 2.6])))


@pytest.mark.parametrize(
    ("t0", "t1", "dt0", "names"),
    [
        (0.0, 2.0, 1e-300, ("dt0 = 1e-300", "2e+300 fixed steps")),
        (0.0, 1.0, 5e-324, ("dt0 = 4.94066e-324", "inf fixed steps")),  # a subnormal
        (0.0, 1e308, 1.0, ("dt0 = 1", "t1 = 1e+308")),
        (-1e308, 1e308, 1.0, ("t1 − t0 must be finite", "t0 = -1e+308 to t1 = 1e+308")),
        (-1e308, 1e308, None, ("t1 − t0 must be finite",)),
    ],
)
def test_overflowing_steps_and_spans_are_one_line_value_errors(t0, t1, dt0, names):
    solver = spinax.solvers.RK4() if dt0 is not None else None
    with pytest.raises(ValueError) as caught:
        spinax.integrate(_BODY, _ONE, t0, t1, dt0, solver=solver)
    message = str(caught.value)
    assert all(name in message for name in names) and "\n" not in message, message


def test_batch_mismatch_between_body_and_state_names_both_arguments():
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.tile(jnp.array([1.2, 1.9, 2.6]), (3, 1))))
    state = spinax.State(jnp.tile(_ONE.q, (2, 1)), jnp.tile(_ONE.omega, (2, 1)))
    for call, names in (
        (lambda: spinax.integrate(body, state, 0.0, 1.0, 0.1, solver=spinax.solvers.RK4()),
         "body and state0"),
        (lambda: spinax.integrate(body, state, 0.0, 1.0), "body and state0"),  # exact path
        (lambda: spinax.valid_bodies(body, state), "body and state"),
    ):  # fmt: skip
        with pytest.raises(ValueError) as caught:
            call()
        message = str(caught.value)
        assert message.startswith(names) and "batch shape (2,)" in message, message
        assert "inertia.moments (3, 3)" in message and "\n" not in message

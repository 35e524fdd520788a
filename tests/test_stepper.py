"""``spinax.Stepper``: the solvers one step at a time in the caller's loop.

Oracles: ``spinax.integrate`` with the same solver (the same steps inside ``diffeqsolve``),
a fine ``Renormalise(RK4)`` run for the order, and the caller's torque written by hand.
"""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _solver_cases_dem import CASES as DEM_CASES
from _solver_cases_geometric import CASES as GEOMETRIC_CASES
from jax import lax

import spinax
from spinax import quaternion, solvers

CASES = GEOMETRIC_CASES + DEM_CASES
IDS = [case[0] for case in CASES]
SPLITTINGS = [
    case
    for case in CASES
    if isinstance(case[1], type) and issubclass(case[1], solvers.AbstractSplitting)
]

MOMENTS = jnp.array([1.0, 2.0, 3.0])
OFFSET = jnp.array([0.1, 0.2, 0.5])  # centre of mass from the pivot, body frame
G = jnp.array([0.0, 0.0, -1.0])  # m g, global frame (m = 1)
STATE0 = spinax.State(
    quaternion.from_rotvec(jnp.array([0.3, -0.2, 0.5])), jnp.array([0.2, 1.0, 0.3])
)


class Drive(eqx.Module):
    """A time-dependent body torque ``a (cos t, sin 2t, ½)``: the step times must match."""

    amplitude: jax.Array

    def __call__(self, t, state, args):
        t = jnp.asarray(t, state.omega.dtype)
        direction = jnp.stack([jnp.cos(t), jnp.sin(2 * t), jnp.full_like(t, 0.5)])
        return self.amplitude * jnp.broadcast_to(direction, state.omega.shape)


def heavy_top(moments=MOMENTS, amplitude=0.0) -> spinax.RigidBody:
    torque = spinax.Gravity(jnp.asarray(1.0), OFFSET, G)
    if amplitude:
        torque = torque + spinax.TorqueFunction(Drive(jnp.asarray(amplitude)))
    return spinax.RigidBody(spinax.PrincipalMoments(moments), torque)


def gravity_by_hand(state: spinax.State) -> jax.Array:
    """The caller's own model: ``T^B = r × (Rᵀ m g)``, from ``q`` through the rotation matrix."""
    weight_body = jnp.einsum("...ji,j->...i", quaternion.to_matrix(state.q), G)
    return jnp.cross(jnp.broadcast_to(OFFSET, weight_body.shape), weight_body)


def gravity_global_by_hand(state: spinax.State) -> jax.Array:
    """The same torque in the global frame, ``T^G = (R r) × m g``."""
    lever = jnp.einsum("...ij,j->...i", quaternion.to_matrix(state.q), OFFSET)
    return jnp.cross(lever, jnp.broadcast_to(G, lever.shape))


# Every solver in the default tier would cost minutes of compilation on 2 cores; these cover
# each kind of carried solver state (none; a cached torque; an FSAL stage; a staggered
# velocity), and NoSquish4's composition is in the kick/drift test. The rest run with -m slow.
DEFAULT_TIER = ("RK4", "NoSquish", "Renormalise(Tsit5)", "SpiralLeapfrog")
DOPRI5 = ("Renormalise(Dopri5)", lambda: spinax.Renormalise(dfx.Dopri5()))  # FSAL, like Tsit5
TIERED = [
    pytest.param(case, id=case[0], marks=() if case[0] in DEFAULT_TIER else pytest.mark.slow)
    for case in [*CASES, DOPRI5]
]


@eqx.filter_jit
def stepped(stepper: spinax.Stepper, state0, t0, steps) -> tuple[spinax.State, jax.Array]:
    """``steps`` calls of ``stepper.step`` in a ``fori_loop``: the state and the time."""
    s = stepper.init(state0, t0)
    s = lax.fori_loop(0, steps, lambda i, s: stepper.step(s), s)
    return stepper.state(s), s.t


def verlet(stepper: spinax.Stepper, model, frame="body"):
    """The caller's velocity-Verlet step with its own torque ``model(state)``, for ``lax.scan``."""

    def one_step(carry, _):
        s, torque = carry
        for w in stepper.weights:
            s = stepper.kick(s, torque, w / 2, frame=frame)
            s = stepper.drift(s, w)
            torque = model(stepper.state(s))
            s = stepper.kick(s, torque, w / 2, frame=frame)
        return (s, torque), None

    return one_step


@eqx.filter_jit
def kicked(stepper: spinax.Stepper, model, state0, steps, frame="body") -> spinax.State:
    """``steps`` velocity-Verlet steps in a ``fori_loop`` (``steps`` traced) from t = 0."""
    one_step = verlet(stepper, model, frame)
    carry = (stepper.init(state0), model(state0))
    s, _ = lax.fori_loop(0, steps, lambda i, carry: one_step(carry, None)[0], carry)
    return stepper.state(s)


def final(sol) -> spinax.State:
    return spinax.State(sol.ys.q[-1], sol.ys.omega[-1])


def assert_states_close(a: spinax.State, b: spinax.State, atol=1e-12):
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=atol)
    np.testing.assert_allclose(a.omega, b.omega, rtol=0, atol=atol)


# --- step equals integrate ---


@pytest.mark.parametrize("case", TIERED)
def test_steps_equal_integrate(case):
    """k steps from t0 = 0.3 under gravity and a time-driven torque (so every stage time
    counts) equal integrate's run; the time is t0 + k dt."""
    body, dt, steps, t0 = heavy_top(amplitude=0.5), 0.01, 30, 0.3
    solver = case[1]()
    sol = spinax.integrate(body, STATE0, t0, t0 + steps * dt, dt, solver=solver)
    stepper = spinax.Stepper(solver, body, jnp.asarray(dt))
    out, t = stepped(stepper, STATE0, jnp.asarray(t0), jnp.asarray(steps))
    assert_states_close(out, final(sol))
    np.testing.assert_allclose(t, t0 + steps * dt, rtol=1e-15)


def test_backward_steps_equal_integrate_backwards():
    solver, body = solvers.NoSquish(), heavy_top(amplitude=0.5)
    out, t = stepped(spinax.Stepper(solver, body, -0.01), STATE0, jnp.asarray(1.0), 25)
    ref = spinax.integrate(body, STATE0, 1.0, 0.75, -0.01, solver=solver)
    assert_states_close(out, final(ref))
    np.testing.assert_allclose(t, 0.75, rtol=1e-15)


def test_time_is_not_a_running_sum():
    """After 1000 steps of 0.1 the time is 100.3 to one ulp (a running sum is 1.4e-12 off)."""
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(amplitude=0.5), 0.1)
    _, t = stepped(stepper, STATE0, jnp.asarray(0.3), jnp.asarray(1000))
    assert abs(float(t) - 100.3) <= np.spacing(100.3)


# --- kick and drift in the caller's loop ---


def test_kick_drift_order_two_with_the_callers_gravity():
    """NoSquish with the caller's hand-written gravity torque keeps order 2 (slope 2.0 ± 0.1)."""
    span, body = 2.0, heavy_top()
    free = spinax.Stepper(solvers.NoSquish(), spinax.RigidBody(body.inertia), 0.1)
    ref = final(spinax.integrate(body, STATE0, 0.0, span, 1e-3, solver=solvers.RK4()))
    errors = []
    for dt in (0.02, 0.01, 0.005):
        stepper = eqx.tree_at(lambda s: s.dt, free, jnp.asarray(dt))
        out = kicked(stepper, gravity_by_hand, STATE0, jnp.asarray(round(span / dt)))
        errors.append(float(spinax.analysis.orientation_error(out.q, ref.q)))
    slopes = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(slopes - 2.0) < 0.1), (errors, slopes)


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(case, id=case[0], marks=() if case[0] == "NoSquish" else pytest.mark.slow)
        for case in SPLITTINGS
    ],
)
def test_kick_drift_equals_integrate_with_the_same_torque_law(case):
    """The caller's torque between the half kicks is the solver's step with that torque law."""
    solver, body, steps, dt = case[1](), heavy_top(), 30, 0.01
    stepper = spinax.Stepper(solver, spinax.RigidBody(body.inertia), dt)
    out = kicked(stepper, gravity_by_hand, STATE0, jnp.asarray(steps))
    ref = spinax.integrate(body, STATE0, 0.0, steps * dt, dt, solver=solver)
    assert_states_close(out, final(ref))


def test_a_global_frame_torque_is_rotated_to_the_body_frame():
    """``frame="global"`` with the caller's ``T^G = (R r) × m g``: integrate's heavy top."""
    solver, body, steps, dt = solvers.NoSquish(), heavy_top(), 30, 0.01
    stepper = spinax.Stepper(solver, spinax.RigidBody(body.inertia), dt)
    out = kicked(stepper, gravity_global_by_hand, STATE0, jnp.asarray(steps), "global")
    ref = spinax.integrate(body, STATE0, 0.0, steps * dt, dt, solver=solver)
    assert_states_close(out, final(ref))


def test_kick_adds_the_impulse_to_the_body_angular_momentum():
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(), 0.1)
    s = stepper.init(STATE0)
    torque = jnp.array([0.3, -0.1, 0.2])
    out = stepper.state(stepper.kick(s, torque, 0.5))
    np.testing.assert_allclose(MOMENTS * out.omega, MOMENTS * STATE0.omega + 0.05 * torque)
    np.testing.assert_array_equal(out.q, STATE0.q)
    kicked_components = stepper.state(stepper.kick(s, tuple(torque), 0.5))
    np.testing.assert_array_equal(kicked_components.omega, out.omega)


def test_drift_of_a_free_body_equals_a_torque_free_step():
    body = spinax.RigidBody(spinax.PrincipalMoments(MOMENTS))
    stepper = spinax.Stepper(solvers.NoSquish(), body, 0.1)
    s = stepper.init(STATE0)
    drifted, stepped_once = stepper.drift(s), stepper.step(s)
    assert_states_close(stepper.state(drifted), stepper.state(stepped_once), atol=1e-15)
    assert float(drifted.t) == float(stepped_once.t) == 0.1


# --- jit, scan, vmap, grad ---


def test_vmap_over_groups_equals_the_batched_state():
    """vmap over a leading group axis equals one batched state of all the bodies."""
    rng = np.random.default_rng(13)
    q = quaternion.from_rotvec(jnp.asarray(rng.normal(size=(2, 3, 3))))
    omega = jnp.asarray(rng.normal(size=(2, 3, 3)))
    moments = jnp.asarray(rng.uniform(1.0, 2.0, size=(2, 3, 3)))
    moments = moments.at[..., 2].set(moments[..., 0] + moments[..., 1] - 0.1)

    def run(moments, q, omega):
        stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(moments), 0.05)
        return stepped(stepper, spinax.State(q, omega), jnp.asarray(0.0), 10)[0]

    grouped = jax.vmap(run)(moments, q, omega)
    flat = run(moments.reshape(6, 3), q.reshape(6, 4), omega.reshape(6, 3))
    np.testing.assert_allclose(grouped.q.reshape(6, 4), flat.q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(grouped.omega.reshape(6, 3), flat.omega, rtol=0, atol=1e-14)


def test_new_dt_and_moments_do_not_recompile():
    traces = []

    @jax.jit
    def run(moments, dt):
        traces.append(1)
        stepper = spinax.Stepper(solvers.RK4(), heavy_top(moments, amplitude=0.5), dt)
        s = stepper.init(STATE0)
        s, _ = lax.scan(lambda s, _: (stepper.step(s), None), s, None, length=5)
        return stepper.state(s)

    run(MOMENTS, 0.01)
    out = run(MOMENTS + 0.5, 0.02)
    body = heavy_top(MOMENTS + 0.5, amplitude=0.5)
    ref = spinax.integrate(body, STATE0, 0.0, 0.1, 0.02, solver=solvers.RK4())
    assert len(traces) == 1
    assert_states_close(out, final(ref))


_GRAD_POINTS = {  # (q0, ω0, moments): one compilation serves all (made float64 arrays alike)
    "generic": (STATE0.q, STATE0.omega, (1.2, 2.0, 2.5)),
    "identity, zero omega, equal moments": ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0,) * 3),
    "180 degrees": ((0.0, 1.0, 0.0, 0.0), (0.0, 0.5, 0.0), (1.2, 2.0, 2.5)),
}


@jax.jit
def _loss(q0, omega0, moments):
    """A smooth function of the state after 10 NoSquish steps (a ``scan``: static count)."""
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(moments), 0.05)
    out, _ = stepped(stepper, spinax.State(q0, omega0), jnp.asarray(0.0), 10)
    return jnp.sum(out.q * jnp.array([0.1, 0.2, 0.3, 0.4])) + jnp.sum(out.omega**2)


_grad = jax.jit(jax.grad(_loss, argnums=(1, 2)))


def _central_differences(q0, omega0, moments, h=1e-6):
    def along(argnum, x):
        out = []
        for i in range(x.size):
            e = jnp.zeros_like(x).at[i].set(h)
            args = [q0, omega0, moments]
            args[argnum] = x + e
            plus = _loss(*args)
            args[argnum] = x - e
            out.append((plus - _loss(*args)) / (2 * h))
        return jnp.stack(out)

    return along(1, omega0), along(2, moments)


@pytest.mark.parametrize("point", _GRAD_POINTS.values(), ids=list(_GRAD_POINTS))
def test_grad_through_steps_equals_central_differences(point):
    """d loss/d(ω0, moments) by reverse mode through the Stepper loop: finite, and equal to
    central differences."""
    point = [jnp.asarray(np.asarray(x, np.float64)) for x in point]
    grads, ref = _grad(*point), _central_differences(*point)
    for g, r in zip(grads, ref, strict=True):
        assert np.all(np.isfinite(g))
        np.testing.assert_allclose(g, r, rtol=0, atol=1e-8)


# --- bad input ---


@pytest.mark.parametrize("dt", [0.0, float("nan"), float("inf")])
def test_bad_dt_is_a_value_error(dt):
    with pytest.raises(ValueError, match=r"Stepper\.dt"):
        spinax.Stepper(solvers.NoSquish(), heavy_top(), dt)


def test_traced_bad_dt_is_nan():
    # the error policy under transformations: the bad value becomes NaN (README)
    run = jax.jit(lambda dt: spinax.Stepper(solvers.NoSquish(), heavy_top(), dt).dt)
    assert float(run(0.1)) == 0.1
    assert bool(jnp.isnan(run(0.0)))


def test_non_scalar_dt_is_a_value_error():
    with pytest.raises(ValueError, match=r"Stepper\.dt must be a scalar"):
        spinax.Stepper(solvers.NoSquish(), heavy_top(), jnp.array([0.1, 0.2]))


@pytest.mark.parametrize(
    "torque",
    [jnp.zeros(4), jnp.zeros((3, 3)), jnp.zeros((2, 5, 3)), (jnp.zeros(5), jnp.zeros(5))],
    ids=["last axis 4", "batch 3 for 5", "extra axis", "two components"],
)
def test_torque_of_the_wrong_shape_is_a_value_error(torque):
    batch = spinax.State(jnp.tile(STATE0.q, (5, 1)), jnp.tile(STATE0.omega, (5, 1)))
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(), 0.1)
    with pytest.raises(ValueError, match="torque"):
        stepper.kick(stepper.init(batch), torque, 0.5)


def test_unknown_frame_is_a_value_error():
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(), 0.1)
    with pytest.raises(ValueError, match="frame"):
        stepper.kick(stepper.init(STATE0), jnp.zeros(3), 0.5, frame="world")


@pytest.mark.parametrize("solver", [solvers.RK4(), solvers.SpiralLeapfrog(), solvers.Omelyan()])
def test_kick_and_drift_need_a_splitting(solver):
    s = spinax.Stepper(solvers.RK4(), heavy_top(), 0.1).init(STATE0)  # any state will do
    stepper = spinax.Stepper(solver, heavy_top(), 0.1)
    with pytest.raises(ValueError, match="kick–drift–kick splitting"):
        stepper.kick(s, jnp.zeros(3), 0.5)
    with pytest.raises(ValueError, match="kick–drift–kick splitting"):
        stepper.drift(s)


def test_bad_solver_body_and_state_are_value_errors():
    with pytest.raises(ValueError, match="solver"):
        spinax.Stepper(lambda y: y, heavy_top(), 0.1)
    with pytest.raises(ValueError, match="body"):
        spinax.Stepper(solvers.NoSquish(), spinax.PrincipalMoments(MOMENTS), 0.1)
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(), 0.1)
    with pytest.raises(ValueError, match="state0"):
        stepper.init((STATE0.q, STATE0.omega))
    with pytest.raises(ValueError, match="IMEX"):
        spinax.Stepper(dfx.KenCarp4(), heavy_top(), 0.1)


def _three_bodies(q1_scale: float, q2_scale: float) -> spinax.State:
    """Three bodies with STATE0's ω: body 0's ``q`` unit, bodies 1 and 2 scaled."""
    q = jnp.stack([STATE0.q, q1_scale * STATE0.q, q2_scale * STATE0.q])
    return spinax.State(q, jnp.tile(STATE0.omega, (3, 1)))


@pytest.mark.parametrize("case", TIERED)
def test_traced_bad_bodies_become_nan_in_themselves_only(case):
    """Under jit, a zero q (body 1) and a norm-2 q (body 2) start as NaN and stay NaN; body 0
    is bit for bit what it is beside two good bodies (the same compiled program)."""
    stepper = spinax.Stepper(case[1](), heavy_top(amplitude=0.5), jnp.asarray(0.01))
    steps = jnp.asarray(3)
    bad, _ = stepped(stepper, _three_bodies(0.0, 2.0), jnp.asarray(0.3), steps)
    good, _ = stepped(stepper, _three_bodies(1.0, 1.0), jnp.asarray(0.3), steps)
    for bad_x, good_x in ((bad.q, good.q), (bad.omega, good.omega)):
        assert bool(jnp.all(jnp.isnan(bad_x[1:])))
        np.testing.assert_array_equal(bad_x[0], good_x[0])
        assert bool(jnp.all(jnp.isfinite(good_x)))


def test_traced_nan_torque_in_a_kick_is_nan_in_its_body_only():
    stepper = spinax.Stepper(solvers.NoSquish(), heavy_top(), jnp.asarray(0.01))
    state = _three_bodies(1.0, 1.0)

    def model(mask):
        return lambda s: gravity_by_hand(s) * mask[:, None]

    bad = kicked(stepper, model(jnp.array([1.0, jnp.nan, 1.0])), state, jnp.asarray(3))
    good = kicked(stepper, model(jnp.array([1.0, 1.0, 1.0])), state, jnp.asarray(3))
    assert bool(jnp.all(jnp.isnan(bad.omega[1]))) and bool(jnp.all(jnp.isnan(bad.q[1])))
    np.testing.assert_array_equal(bad.q[::2], good.q[::2])
    np.testing.assert_array_equal(bad.omega[::2], good.omega[::2])

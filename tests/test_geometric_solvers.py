"""The geometric, symplectic and splitting solvers beyond the battery (issue 4, items 2-5).

Known identities first (dexp⁻¹), then oracles (the exact free and damped motion, jax-md's
NO_SQUISH, a tight Dopri8), then structure (no energy drift, conserved angular momentum,
reversibility, stability under stiff damping), then gradients through diffeqsolve.
"""

import sys

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax import lax
from test_solver_battery import STATE0, make_body, reference, run

import spinax
from spinax import quaternion, solvers
from spinax.models import ComponentState
from spinax.solvers._lie import dexpinv

MOMENTS = (1.0, 2.0, 3.0)
COMPONENTS0 = ComponentState.from_state(STATE0)
FREE = make_body(MOMENTS, 0.0)
HEAVY_TOP = make_body(MOMENTS, 1.0)
DRIVEN = make_body(MOMENTS, 1.0, amplitude=0.5)
JAX_MD_MISSING = "jax-md is not installed (pip install -e '.[jaxmd]') or does not import with jax"


# Orientation-dependent, linear-damping and proportional-damping parts (DampedSplitting takes the
# last two exactly); isotropic, so covariant under a change of body frame.
SPLIT_TORQUE = (
    spinax.GlobalTorque(jnp.array([0.2, -0.1, 0.3]))
    + spinax.Damping(0.3)
    + spinax.ProportionalDamping(0.4)
)


def angular_momentum_global(body, y):
    return quaternion.rotate(y.q, body.inertia.apply(y.omega))


def energy(body, y):
    """``½ ω·Iω − m g·(R r)``: kinetic plus gravitational energy of the heavy top."""
    gravity = body.torque.torques[0]
    kinetic = 0.5 * jnp.sum(y.omega * body.inertia.apply(y.omega), axis=-1)
    height = quaternion.rotate(y.q, gravity.offset) @ gravity.g
    return kinetic - gravity.mass * height


# --- dexp⁻¹ -----------------------------------------------------------------------------


@pytest.mark.parametrize("scale", [0.0, 1e-3, 0.03, 0.99, 1.0, 3.0])
def test_dexpinv_inverts_the_derivative_of_exp(scale):
    """If ``q(t) = Exp(σ + t v)`` then its body angular velocity ``ω = 2 vec(q* q̇)`` maps back to
    ``v`` (the Taylor and closed-form branches of ``c(α)``, either side of its switch at α² = 1)."""
    sigma = scale * jnp.array([0.6, -0.8, 0.1])
    v = jnp.array([0.3, 0.5, -1.1])
    q, q_dot = jax.jvp(quaternion.from_rotvec, (sigma,), (v,))
    omega = 2 * quaternion.multiply(quaternion.conjugate(q), q_dot)[1:]
    np.testing.assert_allclose(dexpinv(sigma, omega), v, rtol=0, atol=2e-15)


# --- dense output ------------------------------------------------------------------------------


def test_dense_output_is_the_lie_euler_arc():
    """Lie–Euler moves q along ``q_n ⊗ Exp(s h ω_n)``, exactly the slerp arc of the dense output:
    ``SaveAt(ts)`` inside a step gives it to round-off, and ω interpolates linearly."""
    dt = jnp.asarray(0.1)
    ts = jnp.array([0.05, 0.1, 0.37])
    ys = dfx.diffeqsolve(
        spinax.RigidBodyTerm(DRIVEN),
        solvers.LieEuler(),
        0.0,
        0.5,
        dt,
        COMPONENTS0,
        saveat=dfx.SaveAt(ts=ts),
    ).ys.to_state()
    y1, y3, y4 = (run(solvers.LieEuler(), DRIVEN, STATE0, dt, jnp.asarray(n)) for n in (1, 3, 4))
    np.testing.assert_allclose(
        ys.q[0],
        quaternion.multiply(STATE0.q, quaternion.from_rotvec(0.05 * STATE0.omega)),
        atol=1e-15,
    )
    np.testing.assert_allclose(ys.q[1], y1.q, atol=1e-15)
    np.testing.assert_allclose(ys.omega[1], y1.omega, atol=1e-15)
    np.testing.assert_allclose(
        ys.q[2], quaternion.multiply(y3.q, quaternion.from_rotvec(0.07 * y3.omega)), atol=1e-14
    )
    np.testing.assert_allclose(ys.omega[2], y3.omega + 0.7 * (y4.omega - y3.omega), atol=1e-14)


# --- ExactFreeSplitting, jax-md, angular momentum -----------------------------------------------


@pytest.mark.parametrize("dt", [0.1, 1.0])
def test_exact_free_splitting_is_exact_for_a_free_body(dt):
    span = 10.0
    y = run(
        solvers.ExactFreeSplitting(), FREE, STATE0, jnp.asarray(dt), jnp.asarray(round(span / dt))
    )
    exact = reference("free", span)
    assert float(quaternion.angle_between(y.q, exact.q)) < 1e-11
    np.testing.assert_allclose(y.omega, exact.omega, rtol=0, atol=1e-11)


@pytest.mark.parametrize(
    "solver", [solvers.NoSquish(), solvers.NoSquish4(), solvers.ExactFreeSplitting()], ids=repr
)
def test_global_angular_momentum_conserved_torque_free(solver):
    """Every sub-step turns q and I ω together, so ``L^G = R I ω`` (not only its norm) stays put."""
    y = run(solver, FREE, STATE0, jnp.asarray(0.1), jnp.asarray(10_000))
    L0, L1 = angular_momentum_global(FREE, STATE0), angular_momentum_global(FREE, y)
    np.testing.assert_allclose(L1, L0, rtol=0, atol=1e-12)
    assert abs(float(jnp.linalg.norm(L1) - jnp.linalg.norm(L0))) < 1e-12


def test_jax_md_cross_check_skips_with_a_reason_when_jax_md_is_absent(monkeypatch):
    monkeypatch.setitem(sys.modules, "jax_md", None)  # what `import jax_md` sees uninstalled
    with pytest.raises(pytest.skip.Exception, match=r"\[jaxmd\]"):
        test_no_squish_matches_jax_md_nve_step()


@pytest.mark.slow  # ~20 s on 2 cores; NoSquish is also checked against the exact free flow
def test_no_squish_matches_jax_md_nve_step():
    """jax-md's rigid-body NVE (velocity Verlet + the same free rotor) on the same free bodies.

    jax-md casts dt to float32, so dt = 1/16 is exactly representable in both codes."""
    # jax-md computes at import time and inside its steps with implicit promotions.
    with jax.numpy_dtype_promotion("standard"), jax.numpy_rank_promotion("allow"):
        pytest.importorskip("jax_md", reason=JAX_MD_MISSING)
        from jax_md import rigid_body, simulate, space

    moments = jnp.array([[1.0, 2.0, 3.0], [0.5, 0.7, 1.1]])
    q0 = quaternion.from_rotvec(jnp.array([[0.3, -0.2, 0.5], [2.0, 1.0, -0.5]]))
    omega0 = jnp.array([[0.2, 1.0, 0.3], [-3.0, 0.4, 2.0]])
    dt, steps = 0.0625, 200

    def no_energy(body, **kwargs):
        return 0.0 * jnp.sum(body.center)

    with jax.numpy_dtype_promotion("standard"), jax.numpy_rank_promotion("allow"):
        _, shift = space.free()
        init, step = simulate.nve(no_energy, shift, dt)
        position = rigid_body.RigidBody(jnp.zeros((2, 3)), rigid_body.Quaternion(q0))
        momentum = rigid_body.RigidBody(
            jnp.zeros((2, 3)),
            rigid_body.angular_momentum_to_conjugate_momentum(
                rigid_body.Quaternion(q0), moments * omega0
            ),
        )
        mass = rigid_body.RigidBody(jnp.ones(2), moments)
        state = init(jax.random.PRNGKey(0), position, 0.0, mass=mass, momenta=momentum)
        state = lax.fori_loop(0, steps, lambda i, s: step(s), state)
        q_md = state.position.orientation.vec
        m_md = rigid_body.conjugate_momentum_to_angular_momentum(
            state.position.orientation, state.momentum.orientation
        )
    body = spinax.RigidBody(spinax.PrincipalMoments(moments))
    y = run(solvers.NoSquish(), body, spinax.State(q0, omega0), jnp.asarray(dt), jnp.asarray(steps))
    np.testing.assert_allclose(y.q, q_md, rtol=0, atol=1e-12)
    np.testing.assert_allclose(moments * y.omega, m_md, rtol=0, atol=1e-12)


# --- symplectic: no energy drift over 1e5 steps -------------------------------------------------


# The heavy top (1, 2, 3) is chaotic: one trajectory's energy error wanders with its rounding
# (a change of one ulp in q0 moved RK4's last-tenth error from 4e-6 to 3e-5), so each solver runs
# an ensemble of starts a relative 1e-12 apart in ω0, whose trajectories part within the run.
ENSEMBLE = spinax.State(
    jnp.broadcast_to(STATE0.q, (16, 4)),
    STATE0.omega[None] * (1 + 1e-12 * jnp.arange(16.0))[:, None],
)


@eqx.filter_jit
def energy_errors(solver, body, state0, dt, steps: int):
    """Each body's ``max |E − E₀|`` over the first and the last tenth of ``steps`` fixed steps."""
    term = spinax.RigidBodyTerm(body)
    e0 = energy(body, state0)
    y0 = ComponentState.from_state(state0)

    def one_step(carry, i):
        y, s = carry
        ta = i.astype(dt.dtype) * dt
        y, _, _, s, _ = solver.step(term, ta, ta + dt, y, None, s, False)
        return (y, s), jnp.abs(energy(body, y.to_state()) - e0)

    init = (y0, solver.init(term, jnp.zeros_like(dt), dt, y0, None))
    _, errors = lax.scan(one_step, init, jnp.arange(steps))
    tenth = steps // 10
    return jnp.max(errors[:tenth], axis=0), jnp.max(errors[-tenth:], axis=0)


@pytest.mark.parametrize(
    "solver, drifts",
    [
        (solvers.NoSquish(), False),
        # 10-30 s each on 2 cores for 16 bodies over 1e5 steps; NoSquish stands for the splittings
        pytest.param(solvers.NoSquish4(), False, marks=pytest.mark.slow),
        pytest.param(solvers.ExactFreeSplitting(), False, marks=pytest.mark.slow),
        (spinax.Renormalise(solvers.RK4()), True),
    ],
    ids=repr,
)
def test_energy_drift_over_1e5_steps_heavy_top(solver, drifts):
    """Symplectic splittings keep every body's energy error bounded; RK4 (the control) drifts:
    its typical (median) body ends with more than twice its early error."""
    first, last = energy_errors(solver, HEAVY_TOP, ENSEMBLE, jnp.asarray(0.05), 100_000)
    if drifts:
        assert jnp.median(last / first) > 2
    else:
        assert jnp.all(last <= 2 * first)
        assert jnp.all(first < 1e-2)


def test_no_squish_is_time_reversible_through_integrate():
    """Forward over [0, 1] then backward over [1, 0] (diffrax negates and wraps time) returns to
    the start for a symmetric method, with a time- and orientation-dependent torque."""
    forward = spinax.integrate(DRIVEN, STATE0, 0.0, 1.0, 0.05, solver=solvers.NoSquish())
    end = spinax.State(forward.ys.q[-1], forward.ys.omega[-1])
    back = spinax.integrate(DRIVEN, end, 1.0, 0.0, -0.05, solver=solvers.NoSquish())
    np.testing.assert_allclose(back.ys.q[-1], STATE0.q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(back.ys.omega[-1], STATE0.omega, rtol=0, atol=1e-13)
    assert float(quaternion.angle_between(end.q, reference("driven", 1.0).q)) < 1e-3


# --- stiff damping -------------------------------------------------------------------------


def _damped_body(gamma):
    return spinax.RigidBody(
        spinax.PrincipalMoments(jnp.array(MOMENTS)), spinax.ProportionalDamping(gamma)
    )


GAMMA_H = (0.5, 1.9, 2.1, 2.6, 2.9, 3.9, 4.1, 10.0, 100.0)


@pytest.mark.parametrize(
    "solver, limit",
    [(solvers.LieEuler(), 2.0), (solvers.RK4(), 2.785), (solvers.DampedSplitting(), np.inf)],
    ids=repr,
)
def test_stiff_damping_stability_limit(solver, limit):
    """200 steps of ``T = −γ I ω`` (γ = 50): stable iff ``γ h`` is inside the method's interval
    (forward Euler's 2, RK4's real-axis 2.785); the exact damping sub-flow has none."""
    gamma = 50.0
    body = _damped_body(jnp.asarray(gamma))
    state = spinax.State(STATE0.q, jnp.array([2.0, -1.0, 3.0]))
    for gamma_h in GAMMA_H:
        y = run(solver, body, state, jnp.asarray(gamma_h / gamma), jnp.asarray(200))
        size = float(jnp.max(jnp.abs(y.omega)))
        blown_up = not np.isfinite(size) or size > 1e6
        assert blown_up == (gamma_h > limit), (
            f"{type(solver).__name__} at γh = {gamma_h}: |ω| = {size}"
        )


@pytest.mark.parametrize("gamma, dt, steps", [(1.0, 100.0, 2), (50.0, 0.01, 100), (50.0, 0.2, 30)])
def test_damped_splitting_is_exact_for_proportional_damping(gamma, dt, steps):
    """Against ``spinax.exact.damped_motion`` at γh = 100 (ω down by e⁻²⁰⁰), 0.5 and 10."""
    body = _damped_body(jnp.asarray(gamma))
    y = run(solvers.DampedSplitting(), body, STATE0, jnp.asarray(dt), jnp.asarray(steps))
    exact = spinax.exact.damped_motion(
        body.inertia, jnp.asarray(gamma), STATE0, jnp.asarray(dt * steps)
    )
    assert float(quaternion.angle_between(y.q, exact.q)) < 1e-12
    scale = float(jnp.linalg.norm(exact.omega))
    np.testing.assert_allclose(y.omega / scale, exact.omega / scale, rtol=0, atol=1e-12)


def test_damped_splitting_linear_damping_and_kicks():
    """Linear ``Damping`` (exact sub-flows around the rotor; it does not commute with the free
    flow of an asymmetric body) plus proportional damping and a kicked global torque: second
    order in q and ω against Dopri8."""
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array(MOMENTS)), SPLIT_TORQUE)
    ref = dfx.diffeqsolve(
        spinax.RigidBodyTerm(body),
        dfx.Dopri8(),
        0.0,
        2.0,
        0.01,
        STATE0,
        stepsize_controller=dfx.PIDController(rtol=1e-13, atol=1e-13),
        max_steps=100_000,
    ).ys
    dts = (0.02, 0.01, 0.005)
    errors = []
    for dt in dts:
        y = run(
            solvers.DampedSplitting(), body, STATE0, jnp.asarray(dt), jnp.asarray(round(2 / dt))
        )
        errors.append(
            (
                float(quaternion.angle_between(y.q, ref.q[-1])),
                float(jnp.linalg.norm(y.omega - ref.omega[-1])),
            )
        )
    slopes = np.polyfit(np.log(dts), np.log(np.array(errors)), 1)[0]
    np.testing.assert_allclose(slopes, 2.0, atol=0.2)


def test_damped_splitting_rejects_per_axis_damping_in_a_non_principal_frame():
    tensor = spinax.InertiaTensor(jnp.array([[2.0, 0.1, 0.0], [0.1, 2.5, 0.0], [0.0, 0.0, 3.0]]))
    body = spinax.RigidBody(tensor, spinax.Damping(jnp.array([0.3, 0.1, 0.2])))
    with pytest.raises(ValueError, match="principal body frame"):
        run(solvers.DampedSplitting(), body, STATE0, jnp.asarray(0.1), jnp.asarray(1))


# --- non-principal body frames --------------------------------------------------------------


@pytest.mark.parametrize("solver", [solvers.NoSquish(), solvers.DampedSplitting()], ids=repr)
def test_full_inertia_tensor_equals_the_principal_frame(solver):
    """A body frame turned by ``q_bp`` from the principal one: the same motion, in other
    components (``q^GP = q^GB q_bp``, ``ω^P = q_bp* ω^B q_bp``)."""
    q_bp = quaternion.from_rotvec(jnp.array([0.4, -0.3, 0.9]))
    R = quaternion.to_matrix(q_bp)
    moments = jnp.array(MOMENTS)
    tensor = spinax.InertiaTensor(R @ jnp.diag(moments) @ R.T)
    body_b = spinax.RigidBody(tensor, SPLIT_TORQUE)
    body_p = spinax.RigidBody(spinax.PrincipalMoments(moments), SPLIT_TORQUE)
    state_b = STATE0
    state_p = spinax.State(
        quaternion.multiply(STATE0.q, q_bp),
        quaternion.rotate(quaternion.conjugate(q_bp), STATE0.omega),
    )
    dt, steps = jnp.asarray(0.05), jnp.asarray(40)
    y_b, y_p = run(solver, body_b, state_b, dt, steps), run(solver, body_p, state_p, dt, steps)
    assert float(quaternion.angle_between(quaternion.multiply(y_b.q, q_bp), y_p.q)) < 1e-12
    np.testing.assert_allclose(
        quaternion.rotate(quaternion.conjugate(q_bp), y_b.omega), y_p.omega, rtol=0, atol=1e-12
    )


# --- adaptive RKMK3(2) -------------------------------------------------------------------------


def test_rkmk32_error_estimate_is_third_order_in_the_tangent_space():
    """The embedded gap shrinks by 2³ when h halves (local error of the second-order member)."""
    term = spinax.RigidBodyTerm(DRIVEN)

    @jax.jit
    def gap(h):
        _, y_error, *_ = solvers.RKMK32().step(term, 0.0, h, COMPONENTS0, None, None, False)
        gap = y_error.to_state()
        return jnp.sqrt(jnp.sum(gap.q**2) + jnp.sum(gap.omega**2)), gap.q[0]

    (g1, slot0), (g2, _) = gap(0.02), gap(0.01)
    assert float(slot0) == 0.0
    assert 7.0 < float(g1 / g2) < 9.0


def test_rkmk32_with_pid_controller():
    sol = dfx.diffeqsolve(
        spinax.RigidBodyTerm(DRIVEN),
        solvers.RKMK32(),
        0.0,
        2.0,
        None,
        COMPONENTS0,
        stepsize_controller=dfx.PIDController(rtol=1e-9, atol=1e-9),
        max_steps=10_000,
    )
    ys = sol.ys.to_state()
    ref = reference("driven", 2.0)
    assert float(quaternion.angle_between(ys.q[-1], ref.q)) < 1e-7
    np.testing.assert_allclose(ys.omega[-1], ref.omega, rtol=0, atol=1e-7)
    assert abs(float(quaternion.norm(ys.q[-1])) - 1) < 1e-14
    assert 20 < int(sol.stats["num_accepted_steps"]) < 2000


# --- dense output and gradients through diffeqsolve --------------------------------------------


@pytest.mark.parametrize(
    "solver",
    [
        # ~30 s of compilation each on 2 cores; the gradient battery covers NoSquish (vmap(grad)
        # and jit(grad) with this adjoint) and CF4's family by default (tests/test_gradients.py)
        pytest.param(solvers.NoSquish(), marks=pytest.mark.slow),
        pytest.param(solvers.CommutatorFree4(), marks=pytest.mark.slow),
        # The reverse pass through the exact elliptic-function flow takes ~25 s of CPU to compile.
        pytest.param(solvers.DampedSplitting(), marks=pytest.mark.slow),
    ],
    ids=repr,
)
def test_gradients_through_recursive_checkpoint_adjoint(solver):
    """Reverse-mode gradients of a loss on dense output (slerp between steps) with respect to the
    moments, ω(0), the top's mass and a damping rate, against central differences."""
    ts = jnp.array([0.37, 0.61, 1.0])
    target = quaternion.from_rotvec(jnp.array([0.5, -0.1, 0.9]))

    def solve(params):
        moments, omega0, mass, gamma = params[:3], params[3:6], params[6], params[7]
        body = make_body(moments, mass, amplitude=0.3)
        body = spinax.RigidBody(body.inertia, body.torque + spinax.ProportionalDamping(gamma))
        return dfx.diffeqsolve(
            spinax.RigidBodyTerm(body),
            solver,
            0.0,
            1.0,
            0.1,
            ComponentState.from_state(spinax.State(STATE0.q, omega0)),
            saveat=dfx.SaveAt(ts=ts),
            adjoint=dfx.RecursiveCheckpointAdjoint(),
            max_steps=16,
        ).ys.to_state()

    def loss_of(ys):
        overlap = jnp.sum(ys.q * jnp.broadcast_to(target, ys.q.shape), axis=-1)
        return jnp.sum(1 - overlap**2, axis=-1) + jnp.sum(ys.omega[..., -1, :] ** 2, axis=-1) / 10

    params = jnp.array([1.5, 2.0, 2.5, 0.2, 1.0, 0.3, 1.0, 0.2])
    grad = jax.jit(jax.grad(lambda p: loss_of(solve(p))))(params)
    eps = 1e-6
    shifts = eps * jnp.eye(params.size)
    ys = jax.jit(jax.vmap(solve))(jnp.concatenate([params[None] + shifts, params[None] - shifts]))
    losses = loss_of(ys)
    central = (losses[: params.size] - losses[params.size :]) / (2 * eps)
    np.testing.assert_allclose(grad, central, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(quaternion.norm(ys.q), 1.0, rtol=0, atol=1e-14)

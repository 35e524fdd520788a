"""spinax.integrate: closed forms, Dzhanibekov flip, batches, gradients, failures, compilation."""

import logging
from typing import ClassVar

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import spinax
from spinax import analysis

TIGHT = dfx.PIDController(rtol=1e-12, atol=1e-12)
STEPPER = spinax.Renormalise(dfx.Tsit5())

# --- item 2: torque-free symmetric tops with closed forms ---

# I = (3, 3, 5), L^B(0) = (0, 5, 7): L^B = (5 sin Ωt, 5 cos Ωt, 7), Ω = −14/15.
# I = (3, 9, 9), L^B(0) = (7, 0, 5): L^B = (7, 5 sin Ωt, 5 cos Ωt), Ω = +14/9.
_TOPS = spinax.PrincipalMoments(jnp.array([[3.0, 3.0, 5.0], [3.0, 9.0, 9.0]]))
_L0 = np.array([[0.0, 5.0, 7.0], [7.0, 0.0, 5.0]])
_TS = np.linspace(0.0, 20.0, 41)


def _closed_form_L(ts):
    a, b = -14 / 15 * ts, 14 / 9 * ts
    first = np.stack([5 * np.sin(a), 5 * np.cos(a), np.full_like(ts, 7.0)], axis=-1)
    second = np.stack([np.full_like(ts, 7.0), 5 * np.sin(b), 5 * np.cos(b)], axis=-1)
    return np.stack([first, second], axis=1)


def _tops_state0():
    q0 = jnp.array([[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5]])
    return spinax.State(q0, jnp.asarray(_L0) / _TOPS.moments)


def _check_tops(sol, tol):
    L_body = np.asarray(analysis.angular_momentum(sol.ys, _TOPS))
    np.testing.assert_allclose(L_body, _closed_form_L(_TS), rtol=0, atol=tol)
    L_global = np.asarray(analysis.angular_momentum_global(sol.ys, _TOPS))
    np.testing.assert_allclose(
        L_global, np.broadcast_to(L_global[0], L_global.shape), rtol=0, atol=tol
    )


def test_symmetric_tops_tsit5_matches_closed_forms():
    body = spinax.RigidBody(_TOPS)
    sol = spinax.integrate(
        body,
        _tops_state0(),
        0.0,
        20.0,
        solver=STEPPER,
        stepsize_controller=TIGHT,
        saveat=dfx.SaveAt(ts=_TS),
    )
    assert sol.stats["method"] == "Renormalise(Tsit5)"
    _check_tops(sol, 1e-9)


def _tops_exact(moments, t1, ts):
    body = spinax.RigidBody(spinax.PrincipalMoments(moments))
    return spinax.integrate(body, _tops_state0(), 0.0, t1, saveat=dfx.SaveAt(ts=ts, dense=True))


def test_symmetric_tops_exact_path_matches_closed_forms():
    sol = _tops_exact(_TOPS.moments, 20.0, _TS)
    assert sol.stats["method"] == "exact free motion"
    assert int(sol.stats["num_steps"]) == 0
    _check_tops(sol, 1e-12)
    # Dense output is the closed form too (a scalar time against the saved (T,) times).
    np.testing.assert_allclose(sol.evaluate(_TS[7]).q, sol.ys.q[7], rtol=0, atol=1e-14)


# --- item 3: the Dzhanibekov flip ---

_DZH_INERTIA = spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0]))
_DZH_STATE0 = spinax.State(
    jnp.array([1.0, 0, 0, 0]), jnp.array([0.0, 2.0, 0.01]) / _DZH_INERTIA.moments
)


def _crossings(L_y, grid, values):
    """Zeros of ``L_y`` bracketed by sign changes of ``values`` on ``grid``, then bisected."""
    k = np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]
    return _bisect(L_y, grid[k], grid[k + 1])


def _bisect(L_y, lo, hi):
    """60 bisections of the sign change of ``L_y`` in each bracket ``[lo, hi]``."""
    lo, hi = jnp.asarray(lo), jnp.asarray(hi)
    sign_lo = jnp.sign(L_y(lo))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        same = jnp.sign(L_y(mid)) == sign_lo
        lo, hi = jnp.where(same, mid, lo), jnp.where(same, hi, mid)
    return np.asarray(0.5 * (lo + hi))


def test_dzhanibekov_flip_times_match_the_exact_solution():
    grid = np.linspace(0.0, 100.0, 2001)
    body = spinax.RigidBody(_DZH_INERTIA)
    sol = spinax.integrate(
        body,
        _DZH_STATE0,
        0.0,
        100.0,
        solver=STEPPER,
        stepsize_controller=TIGHT,
        saveat=dfx.SaveAt(ts=grid, dense=True),
        max_steps=100_000,
    )
    stepped = eqx.filter_jit(lambda sol, t: 2.0 * jax.vmap(sol.evaluate)(t).omega[:, 1])
    values = 2.0 * np.asarray(sol.ys.omega[:, 1])
    flips = _crossings(lambda t: stepped(sol, t), grid, values)
    assert len(flips) == 4
    assert values.max() > 1.99 and values.min() < -1.99  # L_y alternates near ±2
    exact = jax.jit(
        lambda t: 2.0 * spinax.exact.free_motion(_DZH_INERTIA, _DZH_STATE0, t).omega[:, 1]
    )
    exact_flips = _bisect(exact, flips - 0.05, flips + 0.05)
    np.testing.assert_allclose(flips, exact_flips, rtol=1e-6)

    # Independent oracle: scipy's DOP853 with event location.
    def euler(t, w):
        I1, I2, I3 = 1.0, 2.0, 3.0
        return [
            w[1] * w[2] * (I2 - I3) / I1,
            w[2] * w[0] * (I3 - I1) / I2,
            w[0] * w[1] * (I1 - I2) / I3,
        ]

    ref = solve_ivp(
        euler,
        (0, 100),
        np.asarray(_DZH_STATE0.omega),
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        events=lambda t, w: w[1],
    )
    np.testing.assert_allclose(exact_flips, ref.t_events[0], rtol=1e-7)


# --- items 4 and 5: batches ---


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    return spinax.State(
        jnp.asarray(q / np.linalg.norm(q, axis=-1, keepdims=True)),
        jnp.asarray(rng.normal(size=(n, 3))),
    )


@eqx.filter_jit
def _fixed_step_run(body, state0, dt0):
    return spinax.integrate(body, state0, 0.0, 0.5, dt0, solver=STEPPER).ys


def test_one_poisoned_body_leaves_the_others_bitwise_unchanged():
    n = 1024
    state0 = _random_states(n, 1)
    offsets = jnp.asarray(np.random.default_rng(2).normal(size=(n, 3)) * 0.1)
    body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), spinax.Gravity(1.0, offsets)
    )
    clean = _fixed_step_run(body, state0, 0.01)
    poisoned_body = eqx.tree_at(lambda b: b.torque.offset, body, offsets.at[700].set(jnp.nan))
    poisoned_state = eqx.tree_at(lambda s: s.q, state0, state0.q.at[3].set(0.0))
    poisoned = _fixed_step_run(poisoned_body, poisoned_state, 0.01)
    keep = np.ones(n, bool)
    keep[[3, 700]] = False
    np.testing.assert_array_equal(np.asarray(poisoned.q)[:, keep], np.asarray(clean.q)[:, keep])
    np.testing.assert_array_equal(
        np.asarray(poisoned.omega)[:, keep], np.asarray(clean.omega)[:, keep]
    )
    assert np.all(np.isnan(np.asarray(poisoned.omega)[-1, 700]))


def test_adaptive_batch_ignores_a_nan_body():
    state0 = _random_states(8, 3)
    body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), spinax.BodyTorque(jnp.zeros(3))
    )
    poisoned = eqx.tree_at(lambda s: s.omega, state0, state0.omega.at[5].set(jnp.nan))
    # traced, so the bad body is NaN (a concrete one raises: tests/test_bad_input.py)
    sol = eqx.filter_jit(spinax.integrate)(body, poisoned, 0.0, 2.0, solver=STEPPER, throw=False)
    assert sol.result == dfx.RESULTS.successful
    clean = spinax.integrate(body, state0, 0.0, 2.0, solver=STEPPER)
    keep = np.arange(8) != 5
    np.testing.assert_allclose(
        np.asarray(sol.ys.q)[:, keep], np.asarray(clean.ys.q)[:, keep], atol=1e-7
    )


def test_batched_run_equals_a_loop_over_bodies():
    state0 = _random_states(4, 4)
    moments = jnp.array([[1.0, 2.0, 3.0], [2.0, 2.0, 3.0], [1.0, 1.5, 2.0], [3.0, 3.0, 3.0]])
    torques = jnp.asarray(np.random.default_rng(5).normal(size=(4, 3)))
    batched = _fixed_step_run(
        spinax.RigidBody(spinax.PrincipalMoments(moments), spinax.BodyTorque(torques)), state0, 0.02
    )
    for i in range(4):
        single = _fixed_step_run(
            spinax.RigidBody(spinax.PrincipalMoments(moments[i]), spinax.BodyTorque(torques[i])),
            spinax.State(state0.q[i], state0.omega[i]),
            0.02,
        )
        np.testing.assert_allclose(batched.q[:, i], single.q, rtol=0, atol=1e-15)
        np.testing.assert_allclose(batched.omega[:, i], single.omega, rtol=0, atol=1e-15)


# --- items 5 and 7: gradients ---

_Q_TARGET = jnp.array([0.6, 0.0, 0.8, 0.0])
_Q0 = jnp.array([1.0, 0.0, 0.0, 0.0])


def _loss(params, adjoint):
    """Geodesic angle between q(1) and a target, as a function of moments, ω(0) and torque."""
    moments, omega0, torque = params[:3], params[3:6], params[6:]
    body = spinax.RigidBody(spinax.PrincipalMoments(moments), spinax.BodyTorque(torque))
    sol = spinax.integrate(
        body,
        spinax.State(_Q0, omega0),
        0.0,
        1.0,
        0.05,
        solver=STEPPER,
        adjoint=adjoint,
        max_steps=20,
    )
    return analysis.orientation_error(sol.ys.q[-1], _Q_TARGET)


_PARAMS = jnp.array([1.0, 1.5, 2.0, 0.4, 1.2, -0.3, 0.2, -0.1, 0.5])


_RECURSIVE = dfx.RecursiveCheckpointAdjoint()
_grad_recursive = jax.jit(jax.grad(lambda p: _loss(p, _RECURSIVE)))


@pytest.mark.parametrize(
    "adjoint",
    # integrate's default adjoint by default; diffrax's DirectAdjoint (~10 s of compilation)
    # with -m slow
    [_RECURSIVE, pytest.param(dfx.DirectAdjoint(), marks=pytest.mark.slow)],
    ids=["recursive", "direct"],
)
def test_gradients_match_central_differences(adjoint):
    loss = jax.jit(lambda p: _loss(p, adjoint))
    grad_fn = (
        _grad_recursive if adjoint is _RECURSIVE else jax.jit(jax.grad(lambda p: _loss(p, adjoint)))
    )
    grad = np.asarray(grad_fn(_PARAMS))
    h = 1e-5
    basis = np.eye(9) * h
    central = np.array([(loss(_PARAMS + e) - loss(_PARAMS - e)) / (2 * h) for e in basis])
    np.testing.assert_allclose(grad, central, rtol=1e-5, atol=1e-9)
    assert np.all(np.abs(grad) > 1e-4)  # every parameter matters, so the check is not vacuous


def test_vmapped_gradients_equal_per_body_gradients():
    batch = jnp.stack([_PARAMS, _PARAMS * 1.1, _PARAMS.at[3:6].set(jnp.array([0.0, 0.0, 1.0]))])
    vmapped = np.asarray(jax.jit(jax.vmap(jax.grad(lambda p: _loss(p, _RECURSIVE))))(batch))
    for i in range(3):
        np.testing.assert_allclose(vmapped[i], _grad_recursive(batch[i]), rtol=1e-12, atol=1e-14)


# --- item 6: norm drift ---


def _max_norm_drift(steps):
    state0 = _random_states(16, 6)
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    sol = spinax.integrate(
        body,
        state0,
        0.0,
        steps * 1e-3,
        1e-3,
        solver=STEPPER,
        max_steps=steps + 1,
        saveat=dfx.SaveAt(steps=True, fn=lambda t, y, args: analysis.quaternion_norm_error(y)),
    )
    assert int(sol.stats["num_steps"]) == steps
    return float(jnp.max(sol.ys[:steps]))  # rows after the last step are diffrax's inf padding


@pytest.mark.parametrize(
    "steps",
    [
        10_000,
        pytest.param(100_000, marks=pytest.mark.slow),
        pytest.param(1_000_000, marks=pytest.mark.slow),
    ],
)
def test_renormalised_tsit5_norm_drift(steps):
    """Renormalise(Tsit5) keeps |q| within 1e-14 of 1 at every one of the steps (1e5 and 1e6
    steps in the slow tier)."""
    assert _max_norm_drift(steps) <= 1e-14


# --- item 8: failures are reported, not crashes ---


def test_max_steps_is_reported_through_the_result():
    body = spinax.RigidBody(
        spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])), spinax.Damping(0.1)
    )
    sol = spinax.integrate(body, _DZH_STATE0, 0.0, 100.0, max_steps=8, throw=False)
    assert sol.result == dfx.RESULTS.max_steps_reached
    assert int(sol.stats["num_steps"]) == 8


def test_bad_arguments_raise_value_errors():
    body = spinax.RigidBody(spinax.Sphere(1.0))
    with pytest.raises(ValueError, match="RigidBody"):
        spinax.integrate(spinax.Sphere(1.0), _DZH_STATE0, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"spinax\.State"):
        spinax.integrate(body, (_DZH_STATE0.q, _DZH_STATE0.omega), 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown representation"):
        spinax.integrate(body, _DZH_STATE0, 0.0, 1.0, representation="rotvec")
    with pytest.raises(ValueError, match="scalars"):
        spinax.integrate(body, _DZH_STATE0, 0.0, jnp.ones(2))


# --- compilation: new numbers, same program ---


class _CountingTorque(eqx.Module):
    """A constant body torque that counts how often it is traced."""

    value: jax.Array
    traces: ClassVar[list[int]] = [0]

    def __call__(self, t, state, args):
        self.traces[0] += 1
        return jnp.broadcast_to(self.value, state.omega.shape)


def test_new_numeric_values_do_not_recompile():
    def run(moments, torque, t1, dt0, omega0):
        body = spinax.RigidBody(
            spinax.PrincipalMoments(moments), spinax.TorqueFunction(_CountingTorque(torque))
        )
        state = spinax.State(jnp.array([1.0, 0, 0, 0]), omega0)
        return spinax.integrate(body, state, 0.0, t1, dt0, solver=STEPPER, max_steps=64).ys.q

    first = run(
        jnp.array([1.0, 2.0, 3.0]), jnp.array([0.0, 0.0, 1.0]), 1.0, 0.1, jnp.array([1.0, 0.0, 0.0])
    )
    traces = _CountingTorque.traces[0]
    assert traces > 0
    second = run(
        jnp.array([2.0, 2.0, 3.0]),
        jnp.array([1.0, 0.0, 0.0]),
        2.0,
        0.05,
        jnp.array([0.0, 1.0, 0.0]),
    )
    assert _CountingTorque.traces[0] == traces
    assert not np.allclose(first, second)


class _Messages(logging.Handler):
    def __init__(self):
        super().__init__()
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def test_exact_path_does_not_recompile():
    recorder = _Messages()
    logger = logging.getLogger("jax")
    logger.addHandler(recorder)
    try:
        with jax.log_compiles():
            _tops_exact(_TOPS.moments, 20.0, _TS)
            before = len(recorder.messages)
            sol = _tops_exact(_TOPS.moments * 1.5, 25.0, _TS * 1.25)
    finally:
        logger.removeHandler(recorder)
    new = [m for m in recorder.messages[before:] if m.startswith("Compiling") and "_exact" in m]
    assert new == []
    assert sol.stats["method"] == "exact free motion"
    np.testing.assert_allclose(sol.ts, _TS * 1.25)


def test_backwards_in_time_returns_to_the_start():
    body = spinax.RigidBody(_DZH_INERTIA, spinax.Damping(0.2))
    forward = spinax.integrate(
        body, _DZH_STATE0, 0.0, 3.0, solver=STEPPER, stepsize_controller=TIGHT
    )
    end = spinax.State(forward.ys.q[-1], forward.ys.omega[-1])
    back = spinax.integrate(body, end, 3.0, 0.0, solver=STEPPER, stepsize_controller=TIGHT)
    np.testing.assert_allclose(back.ys.q[-1], _DZH_STATE0.q, atol=1e-9)
    np.testing.assert_allclose(back.ys.omega[-1], _DZH_STATE0.omega, atol=1e-9)


def test_damped_exact_path_matches_the_reparametrised_closed_forms():
    """T = −γ I ω: L^B(t) = e^{−γt} L^B_free(s) with s = (1 − e^{−γt}) / γ; L^G = e^{−γt} L^G(0)."""
    gamma = np.array([0.3, 0.05])
    body = spinax.RigidBody(_TOPS, spinax.ProportionalDamping(jnp.asarray(gamma)))
    sol = spinax.integrate(body, _tops_state0(), 0.0, 20.0, saveat=dfx.SaveAt(ts=_TS))
    assert sol.stats["method"] == "exact damped motion"
    decay = np.exp(-np.outer(_TS, gamma))  # (T, 2)
    s = (1 - decay) / gamma
    free = np.stack([_closed_form_L(s[:, 0])[:, 0], _closed_form_L(s[:, 1])[:, 1]], axis=1)
    L_body = np.asarray(analysis.angular_momentum(sol.ys, _TOPS))
    np.testing.assert_allclose(L_body, decay[..., None] * free, rtol=0, atol=1e-12)
    L_global = np.asarray(analysis.angular_momentum_global(sol.ys, _TOPS))
    np.testing.assert_allclose(L_global, decay[..., None] * L_global[:1], rtol=0, atol=1e-12)

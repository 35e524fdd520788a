"""Scheme-specific tests of the DEM rotation solvers (issue 4).

The shared battery (tests/test_solver_battery.py with tests/_solver_cases_dem.py) checks orders,
norms, vmap and recompilation; here: closed-form single-axis rotations of a free sphere, frame
independence with a non-principal inertia tensor, a batched state, unequal and backward steps
through ``diffeqsolve``, bounded energy of the reversible leapfrogs over 1e5 steps, and reverse-mode
gradients through ``RecursiveCheckpointAdjoint``.
"""

import functools
import math

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax import (
    Gravity,
    InertiaTensor,
    PrincipalMoments,
    RigidBody,
    RigidBodyTerm,
    Sphere,
    State,
    quaternion,
    solvers,
)
from spinax.models import ComponentState
from spinax.scenes.del_valle import run_fixed_steps

ALL = {
    name: getattr(solvers, name)
    for name in [
        "DirectEuler",
        "Fincham",
        "FinchamYade",
        "Omelyan",
        "Buss",
        "Johnson",
        "ZhaoVanWachem",
        "Seelen",
        "Spiral",
        "SpiralLeapfrog",
        "Richardson",
    ]
}
LEAPFROGS = ["Fincham", "FinchamYade", "Omelyan", "Seelen", "SpiralLeapfrog"]


def tiered(names, default):
    """``names`` as pytest params, those not in ``default`` marked ``slow`` (compilation of
    each scheme costs seconds; the default tier keeps representatives of each structure)."""
    return [n if n in default else pytest.param(n, marks=pytest.mark.slow) for n in names]


MOMENTS = jnp.array([1.0, 2.0, 3.0])
OFFSET = jnp.array([0.1, 0.2, 0.5])
G = jnp.array([0.0, 0.0, -1.0])
Q0 = quaternion.from_rotvec(jnp.array([0.3, -0.2, 0.5]))
OMEGA0 = jnp.array([0.2, 1.0, 0.3])


def heavy_top(inertia=None, offset=OFFSET):
    return RigidBody(inertia or PrincipalMoments(MOMENTS), Gravity(1.0, offset, G))


def energy(q, omega, inertia=MOMENTS, offset=OFFSET):
    """Kinetic plus potential energy ``½ ω·Iω − m g·(R r)`` of the heavy top (m = 1)."""
    return 0.5 * jnp.sum(inertia * omega**2, -1) - jnp.sum(G * quaternion.rotate(q, offset), -1)


# --- closed forms: a torque-free sphere turns about the fixed ω by a known angle per step ---

H, STEPS, SPIN = 0.1, 50, jnp.array([0.3, -0.4, 1.2])


def _per_step_angle(name: str, spin) -> float:
    """The rotation angle per step about ω̂ for a free sphere (ω, L constant), from each
    scheme's formulas with ω̇ = 0 (exact for the exponential-map schemes)."""
    w = float(jnp.linalg.norm(spin)) * H
    if name == "Omelyan":  # Cayley: 4 arctan(h|ω|/4)
        return 4 * math.atan(w / 4)
    if name == "DirectEuler":  # normalize(1 + (h/2) ω): 2 arctan(h|ω|/2)
        return 2 * math.atan(w / 2)
    if name == "Richardson":  # normalize(2 u(h/2)² − u(h)), u(δ) half-angle arctan(δ|ω|/2)
        a, b = 2 * math.atan(w / 4), math.atan(w / 2)
        return 2 * math.atan2(2 * math.sin(a) - math.sin(b), 2 * math.cos(a) - math.cos(b))
    return w


@pytest.mark.parametrize(
    "name",
    [
        "Omelyan",
        "DirectEuler",
        "Richardson",
        "Spiral",
        "SpiralLeapfrog",
        "Seelen",
        "ZhaoVanWachem",
        "Buss",
    ],
)
def test_free_sphere_closed_form_in_a_batch(name):
    # a batched state (leading axis N = 2) of spheres with their own moments and spins
    spins = jnp.stack([SPIN, -2 * SPIN[::-1]])
    body = RigidBody(Sphere(jnp.array([2.0, 0.5])))
    q0 = jnp.stack([Q0, quaternion.identity()])
    y, _ = jax.jit(lambda: run_fixed_steps(ALL[name](), body, State(q0, spins), H, STEPS))()
    for k in range(2):
        angle = STEPS * _per_step_angle(name, spins[k])
        axis = spins[k] / jnp.linalg.norm(spins[k])
        expected = quaternion.multiply(q0[k], quaternion.from_rotvec(angle * axis))
        np.testing.assert_allclose(y.q[k], expected, atol=1e-13)
    np.testing.assert_allclose(y.omega, spins, atol=1e-13)


# --- frame independence: a non-principal body frame gives the same motion ---

P = quaternion.from_rotvec(jnp.array([0.4, 0.9, -0.3]))


@pytest.mark.parametrize("name", tiered(ALL, {"Omelyan", "Johnson", "Seelen", "Buss"}))
def test_frame_independence_with_a_full_inertia_tensor(name):
    # bodies 0, 1 in principal frames (diagonal tensors); bodies 2, 3 the same bodies described
    # in the frame B' = B rotated by P: I' = R_Pᵀ I R_P, r' = R_Pᵀ r, q' = q ⊗ P, ω' = R_Pᵀ ω
    rp = quaternion.to_matrix(P)
    moments = jnp.stack([MOMENTS, jnp.array([2.0, 2.0, 3.0])])
    diagonal = jax.vmap(jnp.diag)(moments)
    tensors = jnp.concatenate([diagonal, rp.T @ diagonal @ rp])
    offsets = jnp.stack([OFFSET, OFFSET, rp.T @ OFFSET, rp.T @ OFFSET])
    q0 = jnp.stack([Q0, quaternion.from_rotvec(jnp.array([1.0, 2.0, 0.5]))])
    omega0 = jnp.stack([OMEGA0, jnp.array([3.0, 0.1, -0.5])])
    conj_p = quaternion.conjugate(P)
    start = State(
        jnp.concatenate([q0, quaternion.multiply(q0, P)]),
        jnp.concatenate([omega0, quaternion.rotate(conj_p, omega0)]),
    )
    body = RigidBody(InertiaTensor(tensors), Gravity(jnp.ones(4), offsets, G))
    y, _ = jax.jit(lambda: run_fixed_steps(ALL[name](), body, start, 0.05, 20))()
    np.testing.assert_allclose(y.q[2:], quaternion.multiply(y.q[:2], P), atol=1e-12)
    np.testing.assert_allclose(y.omega[2:], quaternion.rotate(conj_p, y.omega[:2]), atol=1e-12)


# --- diffeqsolve with unequal steps, then backwards in time ---


# 100 steps whose length varies smoothly between 0.01 and 0.02 (leapfrogs stay second order)
UNEQUAL_TS = np.concatenate([[0.0], np.cumsum(0.015 + 0.005 * np.sin(np.arange(100) / 8))])


@functools.cache
def _unequal_reference():
    solution = dfx.diffeqsolve(
        RigidBodyTerm(heavy_top()),
        dfx.Dopri8(),
        0.0,
        float(UNEQUAL_TS[-1]),
        0.01,
        State(Q0, OMEGA0),
        stepsize_controller=dfx.PIDController(rtol=1e-12, atol=1e-12),
    )
    return jax.tree_util.tree_map(lambda x: x[-1], solution.ys)


@pytest.mark.parametrize(
    "name", tiered([*LEAPFROGS, "Richardson"], {"Omelyan", "Seelen", "Richardson"})
)
def test_unequal_steps_and_backward_time(name):
    solver = ALL[name]()
    term = RigidBodyTerm(heavy_top())
    y0 = State(Q0, OMEGA0)
    ts = jnp.asarray(UNEQUAL_TS)

    @jax.jit
    def there_and_back():
        start = ComponentState.from_state(y0)
        forward = dfx.diffeqsolve(
            term, solver, ts[0], ts[-1], None, start, stepsize_controller=dfx.StepTo(ts)
        )
        y1 = jax.tree_util.tree_map(lambda x: x[-1], forward.ys)
        back = dfx.diffeqsolve(term, solver, ts[-1], 0.0, -0.01, y1, max_steps=1000)
        return y1.to_state(), jax.tree_util.tree_map(lambda x: x[-1], back.ys).to_state()

    reference = _unequal_reference()
    y1, y_back = there_and_back()
    order = solver.order(term)
    tolerance = 0.02**order  # the largest step to the scheme's order, times O(1) constants
    np.testing.assert_allclose(y1.q, reference.q, atol=tolerance)
    np.testing.assert_allclose(y1.omega, reference.omega, atol=tolerance)
    np.testing.assert_allclose(y_back.q, y0.q, atol=2 * tolerance)
    np.testing.assert_allclose(y_back.omega, y0.omega, atol=2 * tolerance)


def test_integrate_saves_synchronous_states():
    # spinax.integrate with SaveAt(ts) on the step grid: the saved (q, ω) are the synchronous
    # states of manual stepping (the leapfrog's half-step ω stays inside solver_state)
    body, solver = heavy_top(), ALL["Omelyan"]()
    y0 = State(Q0, OMEGA0)
    ts = jnp.array([0.0, 0.25, 0.5, 1.0])
    saved = spinax.integrate(body, y0, 0.0, 1.0, 0.05, solver=solver, saveat=dfx.SaveAt(ts=ts))
    stepped = jax.jit(lambda n: run_fixed_steps(solver, body, y0, 0.05, n)[0])
    for t, q, omega in zip(ts, saved.ys.q, saved.ys.omega, strict=True):
        manual = stepped(jnp.asarray(round(float(t) / 0.05)))
        np.testing.assert_allclose(q, manual.q, atol=1e-13)
        np.testing.assert_allclose(omega, manual.omega, atol=1e-13)


# --- long-time energy: bounded for the reversible leapfrogs, drifting for synchronous SPIRAL ---


def _energy_errors(solver, steps=100_000, h=0.01):
    body = heavy_top()
    terms = RigidBodyTerm(body)
    y0 = ComponentState.from_state(State(Q0, OMEGA0))
    e0 = energy(Q0, OMEGA0)

    @jax.jit
    def run():
        def advance(carry, i):
            y, s = carry
            y, _, _, s, _ = solver.step(terms, i * h, (i + 1) * h, y, None, s, False)
            state = y.to_state()
            return (y, s), jnp.abs(energy(state.q, state.omega) - e0)

        start = (y0, solver.init(terms, 0.0, h, y0, None))
        return jax.lax.scan(advance, start, jnp.arange(steps, dtype=jnp.float64))[1]

    errors = np.asarray(run())
    tenth = steps // 10
    return errors[:tenth].max(), errors[-tenth:].max()


@pytest.mark.parametrize("name", ["Omelyan", "SpiralLeapfrog"])
def test_reversible_leapfrogs_have_no_energy_drift(name):
    # h = 0.01 (T = 1000). Both schemes are reversible but not symplectic; on this chaotic
    # asymmetric top at h = 0.05 over 1e5 steps (T = 5000) their error does grow 4-13x, and
    # Omelyan's three fixed-point sweeps add a drift of their own, while NoSquish stays flat.
    first, last = _energy_errors(ALL[name]())
    assert last <= 2 * first, (first, last)
    assert first < 0.1


def test_synchronous_spiral_energy_drifts():
    # the control: with an orientation-dependent torque synchronous SPIRAL is first order
    # and not reversible, and its energy error grows (del Valle et al. 2024 use a constant torque)
    first, last = _energy_errors(ALL["Spiral"](), steps=20_000)
    assert last > 2 * first, (first, last)


# --- reverse-mode gradients through RecursiveCheckpointAdjoint ---


WEIGHTS_Q = jnp.array([0.3, -1.0, 0.5, 0.7])
WEIGHTS_OMEGA = jnp.array([1.0, 0.2, -0.4])
PARAMS = jnp.concatenate([OMEGA0, jnp.array([1.3])])  # ω(0) and the top's mass


def _check_gradient(loss):
    """``jax.grad`` of ``loss`` at ``PARAMS`` against central differences (one vmapped call)."""
    gradient = jax.jit(jax.grad(loss))(PARAMS)
    eps = 1e-6
    shifts = eps * jnp.eye(PARAMS.size)
    values = jax.jit(jax.vmap(loss))(
        jnp.concatenate([PARAMS[None] + shifts, PARAMS[None] - shifts])
    )
    central = (values[: PARAMS.size] - values[PARAMS.size :]) / (2 * eps)
    np.testing.assert_allclose(gradient, central, rtol=1e-6, atol=1e-8)


def _objective(y: State):
    return jnp.sum(WEIGHTS_Q * y.q) + jnp.sum(WEIGHTS_OMEGA * y.omega)


def _top(mass):
    return RigidBody(PrincipalMoments(MOMENTS), Gravity(mass, OFFSET, G))


@pytest.mark.parametrize("name", tiered(ALL, {"Seelen"}))
def test_reverse_mode_gradient_of_the_step(name):
    # reverse mode through ten steps (the step, fixed-point sweeps and solver state included)
    solver = ALL[name]()
    _check_gradient(
        lambda p: _objective(run_fixed_steps(solver, _top(p[3]), State(Q0, p[:3]), 0.05, 10)[0])
    )


@pytest.mark.parametrize("name", tiered(ALL, {"Omelyan"}))
def test_reverse_mode_gradient_through_diffeqsolve(name):
    # RecursiveCheckpointAdjoint; its compilation is the slowest here, so one in the default tier
    solver = ALL[name]()

    def loss(p):
        solution = dfx.diffeqsolve(
            RigidBodyTerm(_top(p[3])),
            solver,
            0.0,
            0.5,
            0.05,
            ComponentState.from_state(State(Q0, p[:3])),
            saveat=dfx.SaveAt(t1=True),
            adjoint=dfx.RecursiveCheckpointAdjoint(),
        )
        return _objective(jax.tree_util.tree_map(lambda x: x[-1], solution.ys).to_state())

    _check_gradient(loss)

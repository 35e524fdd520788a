"""spinax.integrate sends fixed-step RK4 / NO_SQUISH runs to spinax.fast: same numbers (1e-13),
the general path's gradients, and the general path whenever the run needs diffrax."""

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax._integrate._fast_path import fast_method
from spinax._integrate._representations import parse_representation
from spinax.fast import integrate_fixed
from spinax.solvers import RK4, NoSquish

N = 4
DT = 0.01
SOLVERS = {"rk4": spinax.Renormalise(RK4()), "no_squish": NoSquish()}


def _state():
    rng = np.random.default_rng(11)
    q = rng.normal(size=(N, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return spinax.State(jnp.asarray(q), jnp.asarray(rng.uniform(-3, 3, (N, 3))))


def _body(moments=(1.0, 2.0, 3.0)):
    torque = spinax.BodyTorque(jnp.asarray([0.1, -0.2, 0.3])) + spinax.Gravity(
        jnp.asarray(1.0), jnp.asarray([0.1, 0.0, 0.5])
    )
    return spinax.RigidBody(spinax.PrincipalMoments(jnp.asarray(moments)), torque)


SAVEATS = {
    "t1": dfx.SaveAt(t1=True),
    "t0 and t1": dfx.SaveAt(t0=True, t1=True),
    "ts": dfx.SaveAt(ts=jnp.linspace(0.0, 0.2, 5)),
}


@pytest.mark.parametrize("method", ["rk4", "no_squish"])
@pytest.mark.parametrize("save", list(SAVEATS))
def test_fast_path_taken_with_the_general_paths_numbers(method, save):
    body, state = _body(), _state()
    run = lambda fast: spinax.integrate(
        body, state, 0.0, 0.2, DT, solver=SOLVERS[method], saveat=SAVEATS[save], fast=fast
    )
    fast, general = run(True), run(False)
    assert fast.stats["method"] == f"spinax.fast ({method})"
    assert general.stats["method"] != fast.stats["method"]
    assert int(fast.stats["num_steps"]) == int(general.stats["num_steps"]) == 20
    np.testing.assert_array_equal(fast.ts, general.ts)
    assert fast.ys.q.shape == general.ys.q.shape
    np.testing.assert_allclose(fast.ys.q, general.ys.q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fast.ys.omega, general.ys.omega, rtol=0, atol=1e-13)
    assert fast.result == dfx.RESULTS.successful


def _taken(body=None, t1=0.2, **kwargs) -> bool:
    """Whether ``integrate(body, ·, 0, t1, DT, **kwargs)`` would take the fast path."""
    run = dict(
        solver=SOLVERS["rk4"], saveat=dfx.SaveAt(t1=True),
        stepsize_controller=dfx.ConstantStepSize(), adjoint=dfx.RecursiveCheckpointAdjoint(),
        max_steps=4096, progress_meter=dfx.NoProgressMeter(),
        rep=parse_representation("quaternion"),
    )  # fmt: skip
    run.update(kwargs)
    body = _body() if body is None else body
    return fast_method(body, jnp.asarray(0.0), jnp.asarray(t1), jnp.asarray(DT), **run) is not None


def test_runs_that_need_diffrax_take_the_general_path():
    assert _taken() and _taken(solver=SOLVERS["no_squish"])
    assert _taken(saveat=dfx.SaveAt(ts=jnp.asarray([0.05, 0.1, 0.15])))
    tensor = spinax.RigidBody(spinax.InertiaTensor(jnp.diag(jnp.asarray([1.0, 2.0, 3.0]))))
    general = {
        "adaptive": dict(stepsize_controller=dfx.PIDController(rtol=1e-6, atol=1e-6)),
        "other solver": dict(solver=spinax.Renormalise(dfx.Tsit5())),
        "unwrapped RK4": dict(solver=RK4()),
        "rotor sub-cycles": dict(solver=NoSquish(substeps=2)),
        "dense": dict(saveat=dfx.SaveAt(t1=True, dense=True)),
        "steps": dict(saveat=dfx.SaveAt(steps=True)),
        "fn": dict(saveat=dfx.SaveAt(t1=True, fn=lambda t, y, a: y.q)),
        "off-grid ts": dict(saveat=dfx.SaveAt(ts=jnp.asarray([0.05, 0.105, 0.2]))),
        "unequal ts": dict(saveat=dfx.SaveAt(ts=jnp.asarray([0.05, 0.1, 0.2]))),
        "matrix": dict(rep=parse_representation("matrix")),
        "adjoint": dict(adjoint=dfx.DirectAdjoint()),
        "progress meter": dict(progress_meter=dfx.TextProgressMeter()),
        "max_steps": dict(max_steps=10),
        "span not a whole number of steps": dict(t1=0.205),
        "inertia tensor": dict(body=tensor),
    }
    for name, kwargs in general.items():
        assert not _taken(**kwargs), name


def test_general_path_when_opted_out_traced_or_short_of_max_steps():
    body, state = _body(), _state()
    rk4 = SOLVERS["rk4"]
    assert spinax.integrate(body, state, 0, 0.2, DT, solver=rk4, fast=False).stats["method"] == (
        "Renormalise(RK4)"
    )
    # too few max_steps: the general path reports it, as it would without the fast path
    with pytest.raises(Exception, match="max_steps"):
        spinax.integrate(body, state, 0.0, 0.2, DT, solver=rk4, max_steps=10)
    # traced times: the step count is not known, so the general path runs, with its numbers
    traced = eqx.filter_jit(lambda t1: spinax.integrate(body, state, 0.0, t1, DT, solver=rk4))
    direct = spinax.integrate(body, state, 0.0, 0.2, DT, solver=rk4)
    assert direct.stats["method"] == "spinax.fast (rk4)"
    np.testing.assert_allclose(traced(0.2).ys.q, direct.ys.q, rtol=0, atol=1e-13)


@pytest.mark.parametrize("method", ["rk4", pytest.param("no_squish", marks=pytest.mark.slow)])
def test_gradients_are_the_general_paths(method):
    state = _state()

    def loss(moments, fast):
        sol = spinax.integrate(
            _body(moments), state, 0.0, 0.2, DT, solver=SOLVERS[method], fast=fast
        )
        # uses ω only: q's cotangent is zero
        return jnp.sum(sol.ys.omega**2)

    moments = jnp.asarray([1.0, 2.0, 3.0])
    fast, general = jax.grad(loss)(moments, True), jax.grad(loss)(moments, False)
    assert float(jnp.max(jnp.abs(general))) > 0.1
    assert bool(jnp.all(jnp.isfinite(fast)))
    np.testing.assert_allclose(fast, general, rtol=1e-12, atol=0)


def test_inside_jit_and_vmap():
    body, state = _body(), _state()
    solver = SOLVERS["rk4"]
    reference = spinax.integrate(body, state, 0.0, 0.2, DT, solver=solver, fast=False).ys

    @jax.jit
    def both(s):
        ys = spinax.integrate(body, s, 0.0, 0.2, DT, solver=solver).ys
        return ys, integrate_fixed(body, s, 0.0, 0.2, DT, method="rk4")[1]

    # Python-float times stay concrete under the caller's jit: the fast path runs there
    ys, fast = both(state)
    np.testing.assert_array_equal(ys.q, fast.q)
    np.testing.assert_allclose(ys.q, reference.q, rtol=0, atol=1e-13)
    # vmap over the batch: each body alone, the same numbers
    single = lambda s: spinax.integrate(body, s, 0.0, 0.2, DT, solver=solver).ys
    mapped = jax.vmap(single)(spinax.State(state.q[:, None], state.omega[:, None]))
    np.testing.assert_allclose(mapped.q[:, 0, 0], reference.q[0], rtol=0, atol=1e-13)

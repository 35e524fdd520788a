"""Renormalise: unit quaternions at steps and in dense output, adaptivity and order kept."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax import analysis

_BODY = spinax.RigidBody(
    spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])),
    spinax.Gravity(1.0, jnp.array([0.0, 0.2, 0.3])),
)
_STATE0 = spinax.State(
    jnp.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]]),
    jnp.array([[0.5, 3.0, -1.0], [2.0, 0.0, 1.0]]),
)
_T1 = 4.0
_TS = jnp.linspace(0.0, _T1, 97)  # mostly between steps


def _run(solver, rtol):
    # Tolerances as arrays: the tight reference reuses the compiled wrapped solve.
    rtol = jnp.asarray(rtol)
    return dfx.diffeqsolve(
        spinax.RigidBodyTerm(_BODY),
        solver,
        0.0,
        _T1,
        None,
        _STATE0,
        saveat=dfx.SaveAt(ts=_TS, dense=True),
        stepsize_controller=dfx.PIDController(rtol=rtol, atol=rtol),
        max_steps=4096,
    )


@pytest.fixture(scope="module")
def runs():
    """A tight reference (Renormalise(Tsit5) at 1e-12), plain Tsit5 and the wrapped one at 1e-7."""
    reference = _run(spinax.Renormalise(dfx.Tsit5()), 1e-12)
    plain = _run(dfx.Tsit5(), 1e-7)
    wrapped = _run(spinax.Renormalise(dfx.Tsit5()), 1e-7)
    return reference, plain, wrapped


def test_unit_norm_at_saved_times_and_in_evaluate(runs):
    _, plain, wrapped = runs
    assert float(jnp.max(analysis.quaternion_norm_error(wrapped.ys))) <= 4e-16
    off_grid = jax.vmap(wrapped.evaluate)(jnp.linspace(0.01, _T1 - 0.01, 50))
    assert float(jnp.max(analysis.quaternion_norm_error(off_grid))) <= 4e-16
    # Without the projection the same solver's dense output leaves the sphere.
    assert float(jnp.max(analysis.quaternion_norm_error(plain.ys))) > 1e-9


def test_adaptivity_and_accuracy_of_the_inner_solver_are_kept(runs):
    reference, plain, wrapped = runs
    steps_plain, steps_wrapped = int(plain.stats["num_steps"]), int(wrapped.stats["num_steps"])
    assert abs(steps_wrapped - steps_plain) <= 0.1 * steps_plain
    err_plain = float(jnp.max(analysis.orientation_error(plain.ys, reference.ys)))
    err_wrapped = float(jnp.max(analysis.orientation_error(wrapped.ys, reference.ys)))
    assert err_wrapped < 1e-5
    assert err_wrapped <= 2 * err_plain  # projection does not cost accuracy
    # Dense output keeps the inner interpolation's order: between steps as accurate as at them.
    np.testing.assert_allclose(wrapped.ys.omega, reference.ys.omega, atol=1e-5)


def test_solver_properties_are_forwarded():
    wrapped = spinax.Renormalise(dfx.Kvaerno5())
    assert isinstance(wrapped, dfx.AbstractImplicitSolver)
    term = spinax.RigidBodyTerm(_BODY)
    assert wrapped.order(term) == 5
    assert wrapped.error_order(term) == dfx.Kvaerno5().error_order(term)
    assert wrapped.term_structure is dfx.Kvaerno5().term_structure


def test_a_state_without_an_orientation_is_rejected():
    term = dfx.ODETerm(lambda t, y, args: -y)
    with pytest.raises(ValueError, match="orientation to project"):
        dfx.diffeqsolve(term, spinax.Renormalise(dfx.Tsit5()), 0.0, 1.0, 0.1, jnp.ones(3))


def test_float32_norm_stays_at_round_off():
    state32 = jax.tree_util.tree_map(lambda x: x.astype(jnp.float32), _STATE0)
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0], dtype=jnp.float32)))
    sol = spinax.integrate(
        body,
        state32,
        0.0,
        20.0,
        0.01,
        solver=spinax.Renormalise(dfx.Tsit5()),
        max_steps=2001,
        saveat=dfx.SaveAt(ts=jnp.linspace(0, 20, 11, dtype=jnp.float32)),
    )
    assert sol.ys.q.dtype == jnp.float32
    assert float(jnp.max(analysis.quaternion_norm_error(sol.ys))) <= 4 * float(
        jnp.finfo(jnp.float32).eps
    )


@pytest.mark.slow
def test_implicit_inner_solver(runs):
    """diffrax sets the inner root finder's tolerances through the wrapper (root_finder)."""
    reference, _, _ = runs
    sol = _run(spinax.Renormalise(dfx.Kvaerno5()), 1e-8)
    assert float(jnp.max(analysis.quaternion_norm_error(sol.ys))) <= 4e-16
    assert float(jnp.max(analysis.orientation_error(sol.ys, reference.ys))) < 1e-6

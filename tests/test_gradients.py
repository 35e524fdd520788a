"""The gradient battery: every public path users differentiate, under ``grad``, ``jit(grad)``,
``vmap(grad)``, ``jacfwd`` and ``jvp``, against central differences of an independent reference
(``spinax.bench._gradients``; ``docs/gradients.md`` tabulates the same checks)."""

import diffrax as dfx
import jax
import jax.numpy as jnp
import pytest

import spinax
from spinax.bench._gradient_check import check
from spinax.bench._gradients import all_cases

# Each dynamics row compiles a gradient program of its own: 10-60 s on 2 cores (the closed
# form's the longest). The default tier runs one row of every kind of path and transformation
# (the closed form's at every special motion at once); every row runs with -m slow, and
# docs/gradients.md tabulates them all. The algebra rows are cheap and all run by default.
DEFAULT_TIER = {
    ("integrate, exact (PrincipalMoments)", "jit(grad)"),
    ("integrate, exact (PrincipalMoments)", "jvp"),
    ("integrate, no solver, with a torque (adaptive default)", "jit(grad)"),
    ("integrate, Renormalise(Tsit5) adaptive, ForwardMode", "jacfwd"),
    *(
        (f"integrate, {name}", "jit(grad)")
        for name in ("LieEuler", "DirectEuler", "NoSquish", "Spiral", "Renormalise(RK4)")
    ),
    ("integrate, NoSquish (every transformation)", "vmap(grad)"),
    ("integrate, NoSquish, adjoint=ForwardMode()", "jvp"),
    ("Stepper.step in lax.scan (RKMK4)", "jit(grad)"),
    ("Stepper kick–drift–kick in lax.scan (NoSquish)", "jvp"),
    ("fit: Loss(predict(Model(PositiveMoments))), Dopri8, ForwardMode", "jacfwd"),
}
_DYNAMICS = ("integrate", "sol.evaluate", "Stepper", "fit")


def _tier(case, transform):
    slow = case.path.startswith(_DYNAMICS) and (case.path, transform) not in DEFAULT_TIER
    return [pytest.mark.slow] if slow else []


CHECKS = [
    pytest.param(case, transform, marks=_tier(case, transform), id=f"{case.path} | {transform}")
    for case in all_cases()
    for transform in case.transforms
]


@pytest.mark.parametrize(("case", "transform"), CHECKS)
def test_gradient_matches_the_reference(case, transform):
    result = check(case, transform)
    above = {label: e for label, e in result.errors.items() if not e <= result.bound}
    assert not above, f"relative errors above {result.bound:.1e} at {above}"


def test_forward_mode_through_a_stepping_run_names_the_adjoint():
    body = spinax.RigidBody(spinax.PrincipalMoments(jnp.array([1.0, 2.0, 3.0])))
    state0 = spinax.State(spinax.quaternion.identity(), jnp.array([1.0, 0.3, 0.2]))

    def final_q(omega0, adjoint=None):
        adjoint = dfx.RecursiveCheckpointAdjoint() if adjoint is None else adjoint
        state = spinax.State(state0.q, omega0)
        solver = spinax.solvers.DirectEuler()
        return spinax.integrate(body, state, 0.0, 0.1, 0.05, solver=solver, adjoint=adjoint).ys.q

    with pytest.raises(TypeError, match=r"needs adjoint=diffrax\.ForwardMode\(\)"):
        jax.jvp(final_q, (state0.omega,), (jnp.ones(3),))
    forward = jax.jvp(lambda w: final_q(w, dfx.ForwardMode()), (state0.omega,), (jnp.ones(3),))
    reverse = jax.jacrev(final_q)(state0.omega) @ jnp.ones(3)
    assert jnp.allclose(forward[1], reverse, rtol=1e-12, atol=1e-14)

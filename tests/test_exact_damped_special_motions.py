"""spinax.exact.damped_motion at special motions (issue 12): the damping torque −γ I ω at the
special motions of the torque-free tests (steady spins along and 1e-16 … 1e-6 off each axis,
the separatrix and either side, tops and nearly equal moments, bodies next to a sphere).
Values against DOP853 on the damped equations at rtol = atol = 1e-13; jax.jacfwd against
central differences of that reference, in the moments, ω0 and γ."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from test_exact import _diag, _integrate, _orientation_error
from test_exact_special_motions import Q0, _special_motions

import spinax
from spinax.exact import damped_motion

GAMMA = 0.4
T_VALUES = np.array([0.0, 1.0, 2.5])


def _damped(moments, q0, w0, gamma, t):
    state = spinax.State(q0, w0)
    return damped_motion(spinax.PrincipalMoments(moments, physical=False), gamma, state, t)


damped = jax.jit(_damped)


def test_values_at_special_motions():
    """Every special motion of the torque-free tests, damped with γ = 0.4 (e^{−γt} = 0.37 at
    t = 2.5): angle and ω within 1e-12 of DOP853 on ``I ω̇ = I ω × ω − γ I ω``."""
    moments, q0, w0 = _special_motions()
    gamma = np.full(len(w0), GAMMA)
    state = damped(moments, q0, w0, gamma, T_VALUES)
    q_ref, w_ref = _integrate(_diag(moments), q0, w0, T_VALUES, gamma=GAMMA)
    angle = 2 * _orientation_error(state.q, q_ref)
    assert angle.max() < 1e-12, np.unravel_index(angle.argmax(), angle.shape)
    np.testing.assert_allclose(state.omega, w_ref, rtol=0, atol=1e-12)


DAMPED_GRADIENT_CASES = [  # (moments, ω0, γ, t)
    ((1.0, 2.0, 3.0), (0.0, 0.0, 2.0), 0.4, 6.0),  # exactly about the major axis
    ((1.0, 2.0, 3.0), (1e-12, 2.0, -1e-12), 0.4, 2.0),  # next to the intermediate axis
    ((1.0, 1.0, 2.0), (0.3, -1.0, 0.0), 0.4, 3.0),  # a top in its plane of equal moments
    ((1.0, 1.0, 2.0), (0.3, -1.0, 1e-12), 0.4, 2.0),  # 1e-12 off it
    ((1.0, 2.5, 3.0), (1.0, 0.3, 1.0), 0.4, 4.0),  # exactly on the separatrix
    ((1.0, 2.5, 3.0), (1.0 - 1e-9, 0.3, 1.0), 0.4, 4.0),  # just inside it
    ((2.0, 2.0, 2.0 + 1e-12), (0.3, -1.0, 0.7), 0.4, 2.0),  # 1e-12 from a sphere
    ((2.5, 0.8, 1.7), (0.6, 1e-16, -0.9), 0.4, 2.5),  # an asymmetric body, ω2 = 1e-16
    ((2.5, 0.8, 1.7), (0.6, -0.4, -0.9), 0.0, 2.5),  # γ = 0: the free motion's derivatives
]


def _state(moments, w0, gamma, t):
    s = _damped(moments, jnp.asarray(Q0), w0, gamma, t)
    return jnp.concatenate([s.q, s.omega])


_jacobian = jax.jit(jax.vmap(jax.jacfwd(_state, argnums=(0, 1, 2))))


@pytest.mark.slow  # ~40 s of compilation on 2 cores
def test_jacfwd_matches_central_differences_of_the_damped_reference():
    """∂(q, ω)/∂(I, ω0, γ) within 1e-6 of each Jacobian's largest entry, against central
    differences (h = 1e-5) of DOP853 on the damped equations."""
    moments, w0, gamma, t = (
        np.array(c, dtype=float) for c in zip(*DAMPED_GRADIENT_CASES, strict=True)
    )
    h = 1e-5
    steps = np.concatenate([h * np.eye(6), -h * np.eye(6)])  # ±h along I and ω0
    fd = np.zeros((len(t), 7, 7))
    for k, (body, w, g, span) in enumerate(zip(moments, w0, gamma, t, strict=True)):
        times = np.array([0, span])
        q, om = _integrate(
            _diag(body + steps[:, :3]),
            np.broadcast_to(Q0, (12, 4)),
            w + steps[:, 3:],
            times,
            gamma=g,
        )
        ends = np.concatenate([q[-1], om[-1]], axis=-1)
        fd[k, :, :6] = ((ends[:6] - ends[6:]) / (2 * h)).T
        (q_up, om_up), (q_down, om_down) = (
            _integrate(_diag(body[None]), Q0[None], w[None], times, gamma=g + side * h)
            for side in (1, -1)
        )
        up, down = (
            np.concatenate([q_up[-1, 0], om_up[-1, 0]]),
            np.concatenate([q_down[-1, 0], om_down[-1, 0]]),
        )
        fd[k, :, 6] = (up - down) / (2 * h)
    dI, dw, dg = _jacobian(moments, w0, gamma, t)
    jacobian = np.concatenate([np.asarray(dI), np.asarray(dw), np.asarray(dg)[..., None]], -1)
    scale = np.abs(fd).max(axis=(1, 2), keepdims=True)
    error = np.abs(jacobian - fd) / scale
    assert np.all(error <= 1e-6), error.max(axis=(1, 2))

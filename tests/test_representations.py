"""integrate(representation=...): rotation matrices and Euler angles against the closed form.

The scene is a torque-free sphere, whose motion is known exactly, q(t) = q0 ⊗ exp(ω^B t / 2),
so every representation is judged against the same truth with the same fixed-step Tsit5.
"""

import diffrax as dfx
import jax.numpy as jnp
import numpy as np
import pytest

import spinax
from spinax import analysis
from spinax._integrate._representations import MatrixState, parse_representation

_BODY = spinax.RigidBody(spinax.Sphere(1.0))
_TS = jnp.linspace(0.0, 3.0, 31)
_DT = 0.01


def _closed_form(state0):
    q0 = jnp.broadcast_to(state0.q, (_TS.shape[0], 4))
    rotvec = _TS[:, None] * jnp.broadcast_to(state0.omega, (_TS.shape[0], 3))
    return spinax.quaternion.multiply(q0, spinax.quaternion.from_rotvec(rotvec))


def _run(state0, representation, solver=None, saveat=None):
    return spinax.integrate(
        _BODY,
        state0,
        0.0,
        3.0,
        _DT,
        solver=solver or dfx.Tsit5(),
        saveat=saveat or dfx.SaveAt(ts=_TS),
        representation=representation,
        throw=False,
    )


def test_euler_angles_fail_through_gimbal_lock_while_quaternions_stay_accurate():
    """XYZ Tait-Bryan angles: ω^B ≈ body y, so the middle angle sweeps through 90° at t ≈ π/2.

    The side rates ∝ 1/cos θ2 grow to ~1/|ω_x| there, far faster than a 0.01 step resolves.
    """
    state0 = spinax.State(jnp.array([1.0, 0.0, 0.0, 0.0]), jnp.array([0.002, 1.0, 0.0]))
    truth = _closed_form(state0)
    lock = spinax.euler.gimbal_lock_distance(spinax.euler.from_quaternion(truth, "XYZ"), "XYZ")
    assert float(jnp.min(lock)) < 0.05  # the run really passes (close to) the lock
    euler = np.asarray(analysis.orientation_error(_run(state0, "euler:XYZ").ys, truth))
    quat = np.asarray(
        analysis.orientation_error(
            _run(state0, "quaternion", spinax.Renormalise(dfx.Tsit5())).ys, truth
        )
    )
    before, after = np.asarray(_TS) <= 1.2, np.asarray(_TS) >= 1.8
    assert euler[before].max() < 1e-10  # away from the lock the Euler run is accurate
    assert euler[after].min() > 1e-3  # past it, the orientation is wrong
    assert quat.max() < 1e-12


@pytest.mark.parametrize("sequence", ["zyx", "ZXZ"])
def test_euler_angles_away_from_gimbal_lock(sequence):
    """An extrinsic Tait-Bryan and an intrinsic proper sequence, both far from their locks."""
    q0 = spinax.euler.to_quaternion(jnp.array([0.3, 0.9, -0.4]), sequence)
    state0 = spinax.State(
        q0, spinax.quaternion.rotate(spinax.quaternion.conjugate(q0), jnp.array([0.0, 0.0, 0.5]))
    )
    sol = _run(state0, f"euler:{sequence}")
    assert sol.result == dfx.RESULTS.successful
    error = analysis.orientation_error(sol.ys, _closed_form(state0))
    assert float(jnp.max(error)) < 1e-10
    np.testing.assert_allclose(
        sol.ys.omega, jnp.broadcast_to(state0.omega, sol.ys.omega.shape), atol=1e-14
    )


def test_rotation_matrix_representation_and_reorthonormalisation():
    state0 = spinax.State(jnp.array([0.5, 0.5, 0.5, 0.5]), jnp.array([0.7, -1.3, 2.1]))
    truth = _closed_form(state0)
    saveat = dfx.SaveAt(ts=_TS, dense=True)
    plain = _run(state0, "matrix", saveat=saveat)
    fixed = _run(state0, "matrix", spinax.Renormalise(dfx.Tsit5()), saveat=saveat)
    for sol in (plain, fixed):
        assert float(jnp.max(analysis.orientation_error(sol.ys, truth))) < 1e-9
    assert isinstance(plain.evaluate(3.0), spinax.State)  # dense output is decoded ...
    # ... from the raw representation's interpolation
    raw_plain = plain.interpolation.interpolation.evaluate(3.0)
    raw_fixed = fixed.interpolation.interpolation.evaluate(3.0)
    assert isinstance(raw_plain, MatrixState)
    drift = float(spinax.matrix.orthonormality_error(raw_plain.R))
    assert drift > 1e-12  # the nine entries drift off SO(3) ...
    assert (
        float(spinax.matrix.orthonormality_error(raw_fixed.R)) < 0.01 * drift
    )  # ... unless projected


def test_all_24_sequences_parse_and_unknown_names_fail():
    names = [f"euler:{s}" for s in spinax.euler.SEQUENCES] + [
        f"euler:{s.lower()}" for s in spinax.euler.SEQUENCES
    ]
    assert len(set(names)) == 24
    for name in names:
        assert parse_representation(name).seq == name.removeprefix("euler:")
    for bad in ["euler:XXY", "euler:", "quat", 3]:
        with pytest.raises(ValueError):
            parse_representation(bad)
    with pytest.raises(ValueError, match="IMEX"):
        spinax.integrate(
            _BODY,
            spinax.State(jnp.array([1.0, 0, 0, 0]), jnp.ones(3)),
            0.0,
            1.0,
            solver=dfx.KenCarp3(),
            representation="matrix",
        )

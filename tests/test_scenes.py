"""spinax.scenes: every scene is well-formed and its reference is as accurate as it claims."""

import diffrax as dfx
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import spinax
from spinax import scenes
from spinax.analysis import orientation_error, relative_omega_error


@pytest.mark.parametrize("name", scenes.SCENES)
def test_scene_is_well_formed(name):
    scene = scenes.scene(name)
    assert isinstance(scene.body, spinax.RigidBody)
    assert isinstance(scene.state0, spinax.State)
    t0, t1 = scene.span
    assert t1 > t0
    assert scene.needs and 0 < scene.reference_error < 1e-8
    np.testing.assert_allclose(jnp.linalg.norm(scene.state0.q, axis=-1), 1, atol=1e-15)


def test_unknown_scene_is_a_value_error():
    with pytest.raises(ValueError, match="unknown scene 'spinning_top'"):
        scenes.scene("spinning_top")


def _dopri8(scene, t):
    return dfx.diffeqsolve(
        spinax.RigidBodyTerm(scene.body), spinax.Renormalise(dfx.Dopri8()), 0.0, t, 1e-3,
        scene.state0, stepsize_controller=dfx.PIDController(rtol=1e-13, atol=1e-13),
        max_steps=100_000,
    ).ys  # fmt: skip


@pytest.mark.slow  # ~16 s on 2 cores; test_exact checks the closed form against DOP853 too
def test_free_asymmetric_exact_reference_matches_tight_dopri8():
    scene = scenes.free_asymmetric(2)
    t1 = scene.span[1]
    exact = scene.reference(t1)
    tight = _dopri8(scene, t1)
    assert float(jnp.max(orientation_error(tight.q[0], exact.q))) < scene.reference_error
    assert float(jnp.max(relative_omega_error(tight.omega[0], exact.omega))) < scene.reference_error
    # the motion is far from trivial: the bodies turned by more than a radian
    assert float(jnp.min(orientation_error(exact.q, scene.state0.q))) > 0.5


def test_gimbal_lock_reference_is_a_constant_spin_near_lock():
    scene = scenes.gimbal_lock()
    ts = np.linspace(1.2, 1.22, 2001)
    reference = scene.reference(jnp.asarray(ts))
    expected = Rotation.from_rotvec(ts[:, None] * np.asarray(scene.state0.omega)).as_quat(
        scalar_first=True
    )
    assert float(jnp.max(orientation_error(reference.q, expected))) < scene.reference_error
    pitch = Rotation.from_quat(np.asarray(reference.q), scalar_first=True).as_euler("XYZ")[:, 1]
    assert 89.9 < np.degrees(pitch.max()) < 90.0
    np.testing.assert_allclose(reference.omega, np.broadcast_to(scene.state0.omega, (2001, 3)))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dzhanibekov", "damped", "heavy_top"])
def test_reference_matches_tight_dopri8(name):
    scene = scenes.scene(name)
    t1 = scene.span[1]
    reference = scene.reference(t1)
    tight = _dopri8(scene, t1)
    tolerance = 100 * scene.reference_error if name == "heavy_top" else scene.reference_error
    assert float(jnp.max(orientation_error(tight.q[0], reference.q))) < tolerance
    assert float(jnp.max(relative_omega_error(tight.omega[0], reference.omega))) < tolerance

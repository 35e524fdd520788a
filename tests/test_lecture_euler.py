"""The lecture's Euler-angle examples (docs/lecture.md, examples 2, 3 and 4), with its numbers.

The lecture writes frame transformations: ``R^30 = R^32 R^21 R^10`` takes frame-0 (global)
components to frame-3 (body) components, so it is the transpose of spinax's active ``R^GB``.
"""

import numpy as np
import pytest

from spinax import euler

DEG = np.pi / 180


def stack(rows):
    """A (..., 3, 3) array from nested rows of (...)-shaped entries."""
    return np.stack([np.stack(np.broadcast_arrays(*row), -1) for row in rows], -2)


def lecture_r30(eta, xi, lam):
    """The lecture's ``R^30`` for the 1-2-3 sequence, typed in from the slide."""
    ce, se, cx, sx, cl, sl = (
        np.cos(eta),
        np.sin(eta),
        np.cos(xi),
        np.sin(xi),
        np.cos(lam),
        np.sin(lam),
    )
    return stack(
        [
            [cx * cl, ce * sl + se * sx * cl, se * sl - ce * sx * cl],
            [-cx * sl, ce * cl - se * sx * sl, se * cl + ce * sx * sl],
            [sx, -se * cx, ce * cx],
        ]
    )


def lecture_rate_matrix(xi, lam):
    """The lecture's ``ω^3 = E (η̇, ξ̇, λ̇)`` for the 1-2-3 sequence."""
    cx, sx, cl, sl = np.cos(xi), np.sin(xi), np.cos(lam), np.sin(lam)
    return stack([[cx * cl, sl, 0], [-cx * sl, cl, 0], [sx, 0, 1]])


def lecture_inverse_rate_matrix(xi, lam):
    """The lecture's ``(η̇, ξ̇, λ̇) = E⁻¹ ω^3``."""
    cx, tx, cl, sl = np.cos(xi), np.tan(xi), np.cos(lam), np.sin(lam)
    return stack([[cl / cx, -sl / cx, 0], [sl, cl, 0], [-tx * cl, tx * sl, 1]])


@pytest.mark.parametrize("seq", ["1-2-3", "123", "XYZ"])
def test_lecture_r30_is_the_transpose_of_the_active_matrix(seq, rng):
    angles = rng.uniform(-np.pi, np.pi, (1000, 3))
    expected = np.swapaxes(lecture_r30(*angles.T), -1, -2)
    np.testing.assert_allclose(euler.to_matrix(angles, seq), expected, rtol=0, atol=1e-15)


def test_example_2_euler_angles_are_not_unique():
    """(135°, 135°, 135°) and (−45°, 45°, −45°) give the same 1-2-3 matrix."""
    first = np.asarray(euler.to_matrix(np.array([135.0, 135.0, 135.0]) * DEG, "1-2-3"))
    second = np.asarray(euler.to_matrix(np.array([-45.0, 45.0, -45.0]) * DEG, "1-2-3"))
    np.testing.assert_allclose(first, second, rtol=0, atol=1e-15)
    # The common matrix, from the lecture's formula, is not the identity: the test has teeth.
    np.testing.assert_allclose(
        second, lecture_r30(*np.array([-45.0, 45.0, -45.0]) * DEG).T, atol=1e-15
    )
    assert np.abs(second - np.eye(3)).max() > 0.5
    # Converting back picks the representative with the middle angle in [−90°, 90°].
    np.testing.assert_allclose(
        np.asarray(euler.from_matrix(first, "1-2-3")) / DEG, [-45.0, 45.0, -45.0], atol=1e-12
    )


def test_example_3_euler_angles_from_a_to_b():
    """(η, ξ, λ)^BA = (90°, 90°, 0°): R^BA = [[0,1,0],[0,0,1],[1,0,0]].

    ``v^B = (0, 1, 0)`` is ``v^A = (0, 0, 1)``.
    """
    R_ab = np.asarray(euler.to_matrix(np.array([90.0, 90.0, 0.0]) * DEG, "1-2-3"))
    np.testing.assert_allclose(R_ab.T, [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(R_ab @ np.array([0.0, 1.0, 0.0]), [0, 0, 1], atol=1e-15)
    # And back: this is exactly gimbal lock (ξ = 90°), where the third angle is set to 0.
    np.testing.assert_allclose(
        np.asarray(euler.from_matrix(R_ab, "1-2-3")) / DEG, [90.0, 90.0, 0.0], atol=1e-12
    )
    assert bool(euler.gimbal_lock(np.array([90.0, 90.0, 0.0]) * DEG, "1-2-3", tol=1e-12))


def test_example_4_euler_rates(rng):
    """ω^B = [[cξcλ, sλ, 0], [−cξsλ, cλ, 0], [sξ, 0, 1]] (η̇, ξ̇, λ̇), and the lecture's inverse."""
    angles = rng.uniform(-1.4, 1.4, (1000, 3))
    rates = rng.normal(size=(1000, 3))
    expected = np.einsum("nij,nj->ni", lecture_rate_matrix(angles[:, 1], angles[:, 2]), rates)
    omega = np.asarray(euler.rates_to_omega(angles, rates, "1-2-3"))
    np.testing.assert_allclose(omega, expected, rtol=0, atol=1e-14)
    inverse = lecture_inverse_rate_matrix(angles[:, 1], angles[:, 2])
    np.testing.assert_allclose(
        euler.omega_to_rates(angles, omega, "1-2-3"),
        np.einsum("nij,nj->ni", inverse, omega),
        rtol=1e-12,
        atol=1e-13,
    )


def test_example_4_gimbal_lock_at_xi_plus_minus_90_degrees():
    """The inverse is singular at ξ = ±π/2: det E = cos ξ vanishes, η̇ and λ̇ blow up."""
    np.testing.assert_allclose(
        euler.gimbal_lock_distance(np.array([0.3, 0.5, 0.2]), "1-2-3"), np.cos(0.5)
    )
    for xi in (np.pi / 2, -np.pi / 2):
        at_lock = np.array([0.3, xi, 0.2])
        assert float(euler.gimbal_lock_distance(at_lock, "1-2-3")) < 1e-16
        assert bool(euler.gimbal_lock(at_lock, "1-2-3"))
        rates = np.asarray(euler.omega_to_rates(at_lock, np.array([1.0, 0.0, 0.0]), "1-2-3"))
        assert np.all(np.abs(rates[[0, 2]]) > 1e15)
        # ξ̇ = sλ ω_x + cλ ω_y stays finite (the lecture's middle row has no 1/cξ).
        np.testing.assert_allclose(rates[1], np.sin(0.2), rtol=1e-15)

"""spinax.fit.Observations takes integrate's time-first layout, (T, N, 4), and never silently
misreads the bodies-first layout it took before, (N, T, 4)."""

import types

import numpy as np
import pytest

import spinax
from spinax.fit import Observations

T = np.linspace(0.0, 1.0, 5)


def _batch(n_bodies, n_times=5):
    """``q (T, N, 4)``: body n turned by n·t rad about z at time t, distinct in both axes."""
    t = np.linspace(0.0, 1.0, n_times)
    angle = t[:, None] * np.arange(n_bodies)[None, :]
    q = np.zeros((n_times, n_bodies, 4))
    q[..., 0], q[..., 3] = np.cos(angle / 2), np.sin(angle / 2)
    return t, q


def test_time_first_batch_keeps_its_layout_and_broadcasts_shared_inputs():
    t, q = _batch(3)
    omega = np.zeros((5, 3, 3))
    omega[..., 2] = np.arange(3)
    data = Observations(t, q, omega, weights=np.arange(1.0, 6.0))
    assert data.batch_shape == (3,) and data.q.shape == (5, 3, 4) and data.t.shape == (5, 3)
    np.testing.assert_allclose(data.q, q, rtol=1e-15)
    np.testing.assert_array_equal(data.t[:, 2], t)
    np.testing.assert_array_equal(data.weights[:, 1], np.arange(1.0, 6.0))
    np.testing.assert_array_equal(np.asarray(data.count), [5, 5, 5])


def test_the_old_bodies_first_layout_is_refused_with_the_fix():
    t, q = _batch(3)
    with pytest.raises(ValueError, match=r"looks bodies first .*np\.moveaxis\(q, 0, 1\)"):
        Observations(t, np.moveaxis(q, 0, 1))


def test_as_many_bodies_as_times_needs_bodies_to_confirm():
    t, q = _batch(5)
    with pytest.raises(ValueError, match=r"cannot be told from the shapes.*bodies=5"):
        Observations(t, q)
    data = Observations(t, q, bodies=5)
    np.testing.assert_allclose(data.q, q, rtol=1e-15)
    with pytest.raises(ValueError, match="bodies=4"):
        Observations(t, q, bodies=4)


def test_from_solution_reads_ts_and_ys_time_first():
    t, q = _batch(5)  # as many bodies as times: the solution's layout is known
    omega = np.ones((5, 5, 3))
    sol = types.SimpleNamespace(ts=t, ys=spinax.State(q, omega))
    data = Observations.from_solution(sol)
    np.testing.assert_allclose(data.q, q, rtol=1e-15)
    np.testing.assert_array_equal(data.omega, omega)
    assert Observations.from_solution(sol, omega=False).omega is None
    single = types.SimpleNamespace(ts=t, ys=spinax.State(q[:, 0], omega[:, 0]))
    assert Observations.from_solution(single).batch_shape == ()

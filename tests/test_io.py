"""Trajectory files: round trips, conventions in the file, viewer exports, bad input."""

import numpy as np
import pytest

import spinax
from spinax import io


def _trajectory(rng, n_bodies=None):
    """Times (7,) and a random q, ω, time first: (7, 4) or (7, N, 4)."""
    t = np.linspace(0.0, 1.0, 7)
    shape = (7,) if n_bodies is None else (7, n_bodies)
    q = rng.normal(size=(*shape, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return t, q, rng.normal(size=(*shape, 3))


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
@pytest.mark.parametrize("n_bodies", [None, 3])
@pytest.mark.parametrize("with_omega", [True, False])
def test_round_trip(tmp_path, rng, suffix, n_bodies, with_omega):
    t, q, omega = _trajectory(rng, n_bodies)
    path = io.save_trajectory(tmp_path / f"traj{suffix}", t, q, omega if with_omega else None)
    data = io.load_trajectory(path)
    np.testing.assert_array_equal(data["t"], t)
    np.testing.assert_array_equal(data["q"], q)  # %.17g / binary: bit-exact
    if with_omega:
        np.testing.assert_array_equal(data["omega"], omega)
    else:
        assert "omega" not in data


def test_files_state_the_conventions(tmp_path, rng):
    t, q, omega = _trajectory(rng)
    text = io.save_trajectory(tmp_path / "a.csv", t, q, omega).read_text()
    assert text.startswith("# spinax trajectory v2; arrays time first") and "scalar-first" in text
    assert text.splitlines()[1] == "t,q0,q1,q2,q3,omega_x,omega_y,omega_z"
    with np.load(io.save_trajectory(tmp_path / "a.npz", t, q)) as data:
        assert "q^GB" in str(data["conventions"])


def test_scalar_last_csv_is_converted(tmp_path):
    (tmp_path / "ros.csv").write_text("t,qx,qy,qz,qw\n0.0,0.1,0.2,0.3,0.9\n")
    data = io.load_trajectory(tmp_path / "ros.csv")
    np.testing.assert_array_equal(data["q"], [[0.9, 0.1, 0.2, 0.3]])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,w,x,y,z\n0,1,0,0,0\n", "quaternion columns must be named"),
        ("q0,q1,q2,q3\n1,0,0,0\n", "no column 't'"),
        ("t,q0,q1,q2,q3\n", "no data rows"),
        ("t,q0,q1,q2,q3,t\n0,1,0,0,0,0\n", "repeated column names"),
        ("t,q0,q1,q2,q3\n0,1,0,0\n", "5 column names but 4 values"),
        ("t,q0,q1,q2,q3\n0,1,0,zero,0\n", "non-numeric"),
        ("body,t,q0,q1,q2,q3\n0,0,1,0,0,0\n0,1,1,0,0,0\n1,0,1,0,0,0\n", "different numbers"),
    ],
)
def test_bad_csv_names_the_problem(tmp_path, text, message):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(ValueError, match=message):
        io.load_trajectory(tmp_path / "bad.csv")


def test_bad_shapes_and_formats(tmp_path, rng):
    t, q, omega = _trajectory(rng)
    with pytest.raises(ValueError, match=r"q must have shape .*time first"):
        io.save_trajectory(tmp_path / "a.npz", t, q[:-1])
    with pytest.raises(ValueError, match="omega must have shape"):
        io.save_trajectory(tmp_path / "a.npz", t, q, omega[:, :2])
    with pytest.raises(ValueError, match="unknown trajectory format"):
        io.save_trajectory(tmp_path / "a.txt", t, q)
    np.savez(tmp_path / "foreign.npz", t=t, q=q)
    with pytest.raises(ValueError, match="not a spinax trajectory"):
        io.load_trajectory(tmp_path / "foreign.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["foreign.npz"]


def test_failed_write_leaves_nothing(tmp_path, rng):
    t, q, _ = _trajectory(rng)
    target = io.save_trajectory(tmp_path / "keep.csv", t, q)
    before = target.read_bytes()
    with pytest.raises(ValueError), spinax._atomic.atomic_open(target) as f:
        f.write("half")
        raise ValueError("boom")
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv"]


def _read_vtk_block(lines, header, n):
    start = lines.index(header) + 1
    return np.array([[float(v) for v in ln.split()] for ln in lines[start : start + n]])


def test_vtk_frames_carry_quaternions_and_axes(tmp_path, rng):
    _, q_frames, omega = _trajectory(rng, n_bodies=4)  # (T, N, 4)
    paths = io.write_vtk(tmp_path, q_frames, omega=omega)
    assert [p.name for p in paths] == [f"spinax_{k:05d}.vtk" for k in range(7)]
    lines = paths[2].read_text().splitlines()
    assert lines[0] == "# vtk DataFile Version 3.0" and "POINTS 4 double" in lines
    np.testing.assert_array_equal(_read_vtk_block(lines, "quaternion 4 4 double", 4), q_frames[2])
    r = np.asarray(spinax.quaternion.to_matrix(q_frames[2]))
    axis_y = _read_vtk_block(lines, "VECTORS axis_y double", 4)
    np.testing.assert_allclose(axis_y, r[:, :, 1], rtol=0, atol=1e-15)


def test_extxyz_is_scalar_last_for_ovito(tmp_path, rng):
    _, frames, _ = _trajectory(rng, n_bodies=2)
    text = io.write_extxyz(tmp_path / "t.xyz", frames, times=np.arange(7) * 0.5).read_text()
    lines = text.splitlines()
    assert len(lines) == 7 * (2 + 2) and lines[0] == "2"
    assert "orientation:R:4" in lines[1] and "Time=0.0" in lines[1]
    first = [float(v) for v in lines[2].split()[1:]]
    np.testing.assert_array_equal(first[3:7], frames[0, 0, [1, 2, 3, 0]])

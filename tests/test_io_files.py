"""``spinax.io`` on bad files and on the file system: the time-first layout, refused values, one
clear line for every unreadable file, the umask's mode, no temporary left behind, all or none."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _bad_trajectory_files import BAD_FILES, good_npz

from spinax import io
from spinax._atomic import all_or_none


def _unit(rng, shape):
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_time_first_layout_is_not_transposed_when_times_equal_bodies(tmp_path, rng, suffix):
    t = np.array([0.0, 0.5, 2.0])
    q = _unit(rng, (3, 3))  # T = N = 3: a bodies-first reading would swap them silently
    path = io.save_trajectory(tmp_path / f"square{suffix}", t, q, rng.normal(size=(3, 3, 3)))
    np.testing.assert_array_equal(io.load_trajectory(path)["q"], q)
    if suffix == ".csv":  # rows are (body, t, q): body 1 at t = 2.0 is q[2, 1]
        rows = np.loadtxt(path, delimiter=",", skiprows=2)
        row = rows[(rows[:, 0] == 1) & (rows[:, 1] == 2.0)][0]
        np.testing.assert_array_equal(row[2:6], q[2, 1])


def test_version_1_files_are_read_time_first(tmp_path, rng):
    t, q = np.linspace(0, 1, 5), _unit(rng, (2, 5))  # v1: bodies first (N, T, 4)
    conventions = np.array("spinax trajectory v1; quaternion scalar-first ...")
    np.savez(tmp_path / "old.npz", t=t, q=q, conventions=conventions)
    np.testing.assert_array_equal(io.load_trajectory(tmp_path / "old.npz")["q"], q.swapaxes(0, 1))


@pytest.mark.parametrize(
    ("name", "index", "factor", "message"),
    [
        ("q", (4, 1), np.nan, r"q is NaN or infinite at index \(4, 1\)"),
        ("q", (2, 0), 1.01, r"q is not a unit quaternion at index \(2, 0\) \(norm 1\.01,"),
        ("q", (0, 2), 0.5, r"at index \(0, 2\) \(norm 0\.5,"),
        ("t", 3, np.nan, "t is NaN or infinite at index 3"),
        ("omega", (5, 2), np.inf, r"omega is NaN or infinite at index \(5, 2\)"),
    ],
)
def test_bad_values_are_refused_and_nothing_is_written(tmp_path, rng, name, index, factor, message):
    values = {
        "t": np.linspace(0, 1, 6),
        "q": _unit(rng, (6, 3)),
        "omega": rng.normal(size=(6, 3, 3)),
    }
    values[name][index] *= factor
    for suffix in (".npz", ".csv"):
        with pytest.raises(ValueError, match=message):
            io.save_trajectory(tmp_path / f"x{suffix}", **values)
    assert list(tmp_path.iterdir()) == []


def test_unit_tolerance_is_an_argument(tmp_path, rng):
    t, q = np.linspace(0, 1, 4), _unit(rng, (4,)) * (1 + 1e-4)
    with pytest.raises(ValueError, match="tolerance 1e-06"):
        io.save_trajectory(tmp_path / "a.npz", t, q)
    io.save_trajectory(tmp_path / "a.npz", t, q, unit_tolerance=1e-3)
    np.testing.assert_array_equal(io.load_trajectory(tmp_path / "a.npz")["q"], q)


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_unreadable_files_raise_one_line_naming_file_and_problem(tmp_path, rng, name):
    path, problem = BAD_FILES[name](tmp_path, rng)
    with pytest.raises(ValueError) as caught:
        io.load_trajectory(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and problem in message, message
    assert "\n" not in message and "allow_pickle" not in message


def test_npy_saved_by_numpy_and_renamed(tmp_path):
    np.save(tmp_path / "a.npy", np.ones((3, 4)))
    os.rename(tmp_path / "a.npy", tmp_path / "a.npz")
    with pytest.raises(ValueError, match=r"a\.npz: a \.npy array, not an NPZ archive"):
        io.load_trajectory(tmp_path / "a.npz")


def test_truncated_member_is_reported(tmp_path, rng):
    data = bytearray(good_npz(tmp_path, rng))
    offset = data.find(b"\x93NUMPY", data.find(b"q.npy"))  # flip a byte inside q's data
    data[offset + 200] ^= 0xFF
    (tmp_path / "bitflip.npz").write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"bitflip\.npz: array 'q' is truncated or corrupt"):
        io.load_trajectory(tmp_path / "bitflip.npz")


def test_csv_with_a_byte_order_mark_is_read(tmp_path, rng):
    t, q = np.linspace(0, 1, 4), _unit(rng, (4,))
    plain = io.save_trajectory(tmp_path / "plain.csv", t, q)
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    (tmp_path / "bare.csv").write_bytes(b"\xef\xbb\xbf" + plain.read_bytes().split(b"\n", 1)[1])
    for name in ("bom.csv", "bare.csv"):  # with and without our '#' header line
        np.testing.assert_array_equal(io.load_trajectory(tmp_path / name)["q"], q)


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_files_get_the_umask_mode_even_when_replacing(tmp_path, rng, umask):
    t, q = np.linspace(0, 1, 4), _unit(rng, (4,))
    old = os.umask(umask)
    try:
        fresh = io.save_trajectory(tmp_path / "fresh.npz", t, q)
        existing = tmp_path / "existing.csv"
        existing.write_text("old")
        existing.chmod(0o644)
        io.save_trajectory(existing, t, q)
    finally:
        os.umask(old)
    assert fresh.stat().st_mode & 0o777 == 0o666 & ~umask
    assert existing.stat().st_mode & 0o777 == 0o666 & ~umask


def test_temporaries_of_killed_writers_are_removed_by_the_next_write(tmp_path, rng):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    stale = tmp_path / f".traj.npz.{int(dead.stdout)}-0a1b2c3d.spinax-tmp"
    live = tmp_path / f".traj.npz.{os.getpid()}-0a1b2c3d.spinax-tmp"  # a writer still running
    other = tmp_path / f".other.npz.{int(dead.stdout)}-0a1b2c3d.spinax-tmp"
    for path in (stale, live, other):
        path.write_bytes(b"half")
    io.save_trajectory(tmp_path / "traj.npz", np.linspace(0, 1, 3), _unit(rng, (3,)))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["traj.npz", live.name, other.name])


def test_all_or_none(tmp_path, rng):
    t, q = np.linspace(0, 1, 5), _unit(rng, (5, 2))
    a, b = io.save_trajectory(tmp_path / "a.npz", t, q), tmp_path / "b.xyz"
    b.write_text("old xyz")
    before = a.read_bytes()
    with pytest.raises(RuntimeError, match="disk full"), all_or_none():
        io.save_trajectory(a, t, _unit(rng, (5, 2)))
        io.write_extxyz(b, q)
        raise RuntimeError("disk full")
    assert a.read_bytes() == before and b.read_text() == "old xyz"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.xyz"]
    new_q = _unit(rng, (5, 2))
    with all_or_none():
        io.save_trajectory(a, t, new_q)
        with all_or_none():  # a nested block joins the outer one
            io.write_extxyz(b, q)
        assert a.read_bytes() == before  # nothing replaced before the block ends
    np.testing.assert_array_equal(io.load_trajectory(a)["q"], new_q)
    assert b.read_text().startswith("2\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.xyz"]


def test_npz_members_in_any_layout_numpy_writes_are_read_as_numpy_reads_them(tmp_path, rng):
    """The reader checks each header itself; Fortran order and big-endian data still load."""
    t, q = np.linspace(0, 1, 7), _unit(rng, (7, 3))
    path = tmp_path / "layouts.npz"
    conventions = np.array(io.CONVENTIONS)
    np.savez(path, t=t.astype(">f8"), q=np.asfortranarray(q), conventions=conventions)
    loaded = io.load_trajectory(path)
    np.testing.assert_array_equal(loaded["q"], q)
    np.testing.assert_array_equal(loaded["t"], t)
    loaded["q"][0, 0, 0] = 2.0  # writable, as np.load's arrays are


def test_a_sigint_during_the_renames_of_all_or_none_waits_for_the_last(tmp_path, monkeypatch):
    t, q = np.linspace(0, 1, 3), _unit(np.random.default_rng(3), (3,))
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    for path in (a, b):
        path.write_bytes(b"old")
    replace = os.replace

    def interrupted_replace(source, destination):
        replace(source, destination)
        if Path(destination) == a:  # Ctrl-C between the two renames
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(os, "replace", interrupted_replace)
    # SIGINT raises, as in a terminal, even where the shell that started the suite ignored it
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt), all_or_none():
            io.save_trajectory(a, t, q)
            io.save_trajectory(b, t, q)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert a.read_bytes()[:2] == b.read_bytes()[:2] == b"PK"  # both replaced, none split
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz", "b.npz"]

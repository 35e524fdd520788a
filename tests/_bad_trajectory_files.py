"""Unreadable trajectory files, each with the problem its one-line error must name
(``tests/test_io_files.py`` and ``tests/test_cli_files.py``)."""

import numpy as np

import spinax.io


def _npz_bytes(tmp_path, **arrays) -> bytes:
    path = tmp_path / "src.npz"
    np.savez(path, **arrays)
    data = path.read_bytes()
    path.unlink()
    return data


def good_npz(tmp_path, rng) -> bytes:
    """The bytes of a valid two-body trajectory of 50 times."""
    q = rng.normal(size=(50, 2, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    path = spinax.io.save_trajectory(tmp_path / "good.npz", np.linspace(0, 1, 50), q)
    data = path.read_bytes()
    path.unlink()
    return data


_V2 = np.array("spinax trajectory v2")
_CONTENTS = {
    "omega_x only.csv": (b"t,q0,q1,q2,q3,omega_x\n0,1,0,0,0,0.5\n", "omega needs all three"),
    "latin-1.csv": ("t,q0,q1,q2,q3\n0,1,0,0,0 # é\n".encode("latin-1"), "not UTF-8 text"),
    "no q.npz": (lambda d, r: _npz_bytes(d, t=np.ones(3), conventions=_V2), "no array 'q'"),
    "truncated.npz": (lambda d, r: good_npz(d, r)[:300], "truncated or corrupt"),
    "array.npz": (b"\x93NUMPY\x01\x00" + b"x" * 100, "a .npy array"),
    "junk.npz": (lambda d, r: r.bytes(500), "not an NPZ archive"),
    "objects.npz": (
        lambda d, r: _npz_bytes(d, t=np.ones(2), q=np.array([{}, 1], object), conventions=_V2),
        "holds Python objects",
    ),
    "text q.npz": (
        lambda d, r: _npz_bytes(d, t=np.ones(2), q=np.array(["a", "b"]), conventions=_V2),
        "holds <U1, not numbers",
    ),
    "empty.npz": (b"", "not an NPZ archive"),
}


def _maker(name):
    def make(tmp_path, rng):
        content, problem = _CONTENTS[name]
        path = tmp_path / name
        path.write_bytes(content(tmp_path, rng) if callable(content) else content)
        return path, problem

    return make


BAD_FILES = {name: _maker(name) for name in _CONTENTS}  # name -> make(tmp_path, rng)

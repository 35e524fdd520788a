"""Unreadable trajectory files, each with the problem its one-line error must name
(``tests/test_io_files.py`` and ``tests/test_cli_files.py``)."""

import io
import zipfile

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


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def _header_only(header: dict, data: bytes) -> bytes:
    """A ``.npy`` member whose header is ``header`` (any shape it likes) over ``data``."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue() + data


def _zip(**members: bytes) -> bytes:
    """An NPZ archive of raw ``.npy`` members (so their headers can be forged)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return buffer.getvalue()


def _forged(header: dict | None = None, q: bytes | None = None) -> bytes:
    """A spinax NPZ with ``t`` of 6 times and a forged ``q`` member."""
    if q is None:
        q = _header_only(header, bytes(6 * 4 * 8))  # the bytes of a (6, 4) array
    conventions = _npy(np.array("spinax trajectory v2"))
    return _zip(conventions=conventions, t=_npy(np.linspace(0, 1, 6)), q=q)


_REAL_Q = _npy(np.tile([1.0, 0.0, 0.0, 0.0], (6, 1)))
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
    "huge shape.npz": (  # 32 TB declared: refused before any allocation
        lambda d, r: _forged({"descr": "<f8", "fortran_order": False, "shape": (10**12, 4)}),
        "array 'q' has a corrupt header: it declares shape (1000000000000, 4)",
    ),
    "shape too small.npz": (
        lambda d, r: _forged({"descr": "<f8", "fortran_order": False, "shape": (2, 4)}),
        "array 'q' has a corrupt header: it declares shape (2, 4)",
    ),
    "unparsable header.npz": (
        lambda d, r: _forged(q=_REAL_Q.replace(b"{'descr'", b"[[[descr")),
        "array 'q' has a corrupt header (",
    ),
    "wrong header keys.npz": (
        lambda d, r: _forged(q=_REAL_Q.replace(b"'descr'", b"'dexcr'")),
        "array 'q' has a corrupt header (",
    ),
    "no npy signature.npz": (
        lambda d, r: _forged(q=b"\x00NUMPX" + _REAL_Q[6:]),
        "array 'q' is not a .npy array",
    ),
    "truncated early.npz": (lambda d, r: good_npz(d, r)[:40], "truncated or corrupt"),
    "truncated late.npz": (lambda d, r: good_npz(d, r)[:-30], "truncated or corrupt"),
    "long column name.csv": (
        b"t,q0,q1,q2,q3,omega_x" + b"x" * 140_000 + b"\n0,1,0,0,0,1\n",
        "unreadable header row (field larger than field limit",
    ),
    "nan body.csv": (
        b"body,t,q0,q1,q2,q3\n0,0,1,0,0,0\nnan,0,1,0,0,0\n",
        "column 'body' is NaN or infinite in data row 2",
    ),
}


def _maker(name):
    def make(tmp_path, rng):
        content, problem = _CONTENTS[name]
        path = tmp_path / name
        path.write_bytes(content(tmp_path, rng) if callable(content) else content)
        return path, problem

    return make


BAD_FILES = {name: _maker(name) for name in _CONTENTS}  # name -> make(tmp_path, rng)

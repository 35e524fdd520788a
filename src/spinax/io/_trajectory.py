"""Trajectories as NPZ or CSV files that state their conventions.

A trajectory is times ``t (T,)``, orientations ``q (T, 4)`` and optionally body-frame angular
velocities ``omega (T, 3)``; a batch of N bodies has ``q (N, T, 4)`` and ``omega (N, T, 3)``
(body axis first). Quaternions are written scalar first, ``q = q^GB`` (body → global), and every
file says so: NPZ files carry a ``conventions`` entry, CSV files a ``#`` header and the column
names ``q0..q3`` (scalar first). Reading a CSV without our header works when its column names
leave no doubt: ``q0 q1 q2 q3`` (scalar first) or ``qx qy qz qw`` (scalar last, converted).
"""

import csv
import io
import os
from pathlib import Path

import numpy as np

from ._atomic import atomic_open

CONVENTIONS = (
    "spinax trajectory v1; quaternion scalar-first (q0, q1, q2, q3), Hamilton product, "
    "q = q^GB takes body components to global; omega is the body-frame angular velocity in rad/s"
)
_Q_COLUMNS = ("q0", "q1", "q2", "q3")
_Q_XYZW_COLUMNS = ("qx", "qy", "qz", "qw")
_OMEGA_COLUMNS = ("omega_x", "omega_y", "omega_z")


def _validated(t, q, omega):
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"t must have shape (T,); got {t.shape}")
    if q.ndim not in (2, 3) or q.shape[-2:] != (t.shape[0], 4):
        raise ValueError(
            f"q must have shape (T, 4) or (N, T, 4) with T = {t.shape[0]}; got {q.shape}"
        )
    if omega is not None:
        omega = np.asarray(omega, dtype=float)
        expected = (*q.shape[:-1], 3)
        if omega.shape != expected:
            raise ValueError(f"omega must have shape {expected}; got {omega.shape}")
    return t, q, omega


def save_trajectory(path: str | os.PathLike, t, q, omega=None) -> Path:
    """Write a trajectory to ``path`` (``.npz`` or ``.csv``), atomically.

    Args:
        path: destination; the suffix picks the format.
        t: times, shape ``(T,)``.
        q: unit quaternions ``q^GB``, scalar first, shape ``(T, 4)`` or ``(N, T, 4)``.
        omega: body-frame angular velocities, shape ``q.shape[:-1] + (3,)``, optional.

    Returns:
        The path written.
    """
    path = Path(path)
    t, q, omega = _validated(t, q, omega)
    if path.suffix == ".npz":
        arrays = {"t": t, "q": q, "conventions": np.array(CONVENTIONS)}
        if omega is not None:
            arrays["omega"] = omega
        with atomic_open(path, "wb") as f:
            np.savez(f, **arrays)
    elif path.suffix == ".csv":
        batched = q.ndim == 3
        qb = q if batched else q[None]
        wb = None if omega is None else (omega if batched else omega[None])
        header = (("body",) if batched else ()) + ("t", *_Q_COLUMNS)
        header += _OMEGA_COLUMNS if omega is not None else ()
        with atomic_open(path, "w") as f:
            f.write(f"# {CONVENTIONS}\n")
            writer = csv.writer(f)
            writer.writerow(header)
            for body in range(qb.shape[0]):
                cols = [np.broadcast_to(float(body), t.shape)] if batched else []
                cols += [t, *qb[body].T] + ([] if wb is None else [*wb[body].T])
                writer.writerows(np.stack(cols, axis=-1).tolist())
    else:
        raise ValueError(f"unknown trajectory format {path.suffix!r}: use .npz or .csv")
    return path


def load_trajectory(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a trajectory written by :func:`save_trajectory` (or a CSV with clear column names).

    Returns:
        ``{"t": (T,), "q": (T, 4) or (N, T, 4), "omega": same with 3}`` (``omega`` only if
        present), quaternions scalar first.

    Raises:
        ValueError: unknown format, missing or ambiguous quaternion columns, ragged bodies.
    """
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path) as data:
            if "conventions" not in data or not str(data["conventions"]).startswith(
                "spinax trajectory v1"
            ):
                raise ValueError(f"{path}: not a spinax trajectory (no 'conventions' entry)")
            out = {k: np.asarray(data[k]) for k in ("t", "q", "omega") if k in data}
        _validated(out["t"], out["q"], out.get("omega"))
        return out
    if path.suffix != ".csv":
        raise ValueError(f"unknown trajectory format {path.suffix!r}: use .npz or .csv")
    return _load_csv(path)


def _load_csv(path: Path) -> dict[str, np.ndarray]:
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no header row")
    names = [n.strip() for n in next(csv.reader([lines[0]]))]
    try:
        values = np.loadtxt(io.StringIO("\n".join(lines[1:])), delimiter=",", ndmin=2)
    except ValueError as e:
        raise ValueError(f"{path}: non-numeric data ({e})") from None
    if values.shape[1] != len(names):
        raise ValueError(f"{path}: {len(names)} column names but {values.shape[1]} values per row")
    col = {n: values[:, i] for i, n in enumerate(names)}
    if "t" not in col:
        raise ValueError(f"{path}: no column 't'")
    if all(c in col for c in _Q_COLUMNS):
        q = np.stack([col[c] for c in _Q_COLUMNS], axis=-1)
    elif all(c in col for c in _Q_XYZW_COLUMNS):
        q = np.stack([col[c] for c in ("qw", "qx", "qy", "qz")], axis=-1)
    else:
        raise ValueError(
            f"{path}: quaternion columns must be named q0,q1,q2,q3 (scalar first) "
            f"or qx,qy,qz,qw (scalar last); got {names}"
        )
    omega = (
        np.stack([col[c] for c in _OMEGA_COLUMNS], axis=-1) if _OMEGA_COLUMNS[0] in col else None
    )
    t = col["t"]
    if "body" in col:
        bodies = np.unique(col["body"])
        counts = {b: int(np.sum(col["body"] == b)) for b in bodies}
        if len(set(counts.values())) != 1:
            raise ValueError(f"{path}: bodies have different numbers of rows: {counts}")
        order = np.lexsort((t, col["body"]))
        n, steps = len(bodies), counts[bodies[0]]
        t_all = t[order].reshape(n, steps)
        if not np.all(t_all == t_all[0]):
            raise ValueError(f"{path}: bodies are sampled at different times")
        t = t_all[0]
        q = q[order].reshape(n, steps, 4)
        omega = None if omega is None else omega[order].reshape(n, steps, 3)
    out = {"t": t, "q": q}
    if omega is not None:
        out["omega"] = omega
    return out

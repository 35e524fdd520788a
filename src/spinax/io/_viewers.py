"""Export orientations for particle viewers: legacy VTK for ParaView, extended XYZ for OVITO.

Both take one frame's or many frames' positions ``(N, 3)`` / ``(T, N, 3)`` (default: the bodies
on a line, 1 apart) and orientations ``q^GB`` ``(T, N, 4)``, scalar first, and write the body axes
(the columns of ``R^GB``) so a viewer can draw glyphs without knowing any quaternion convention.
"""

import os
from pathlib import Path

import numpy as np

from .. import quaternion
from .._atomic import atomic_open


def _frames(q, positions, omega):
    q = np.asarray(q, dtype=float)
    if q.ndim == 2:
        q = q[None]
    if q.ndim != 3 or q.shape[-1] != 4:
        raise ValueError(f"q must have shape (N, 4) or (T, N, 4); got {q.shape}")
    n_t, n = q.shape[:2]
    if positions is None:
        positions = np.zeros((n, 3))
        positions[:, 0] = np.arange(n)
    positions = np.broadcast_to(np.asarray(positions, dtype=float), (n_t, n, 3))
    if omega is not None:
        omega = np.broadcast_to(np.asarray(omega, dtype=float), (n_t, n, 3))
    axes = np.asarray(quaternion.to_matrix(q))  # (T, N, 3, 3); column k is body axis k in G
    return q, positions, omega, axes


def write_vtk(
    directory: str | os.PathLike,
    q,
    *,
    positions=None,
    omega=None,
    times=None,
    prefix: str = "spinax",
) -> list[Path]:
    """Write one legacy-VTK polydata file per frame, ``{prefix}_{k:05d}.vtk``, for ParaView.

    Point data: ``quaternion`` (4 components, scalar first, q^GB), vectors ``axis_x``,
    ``axis_y``, ``axis_z`` (body axes in the global frame) and, if given, ``omega_global``
    (ω^G = R ω^B). Open the series in ParaView and add Glyph filters on the axis vectors.

    Returns:
        The paths written, in frame order.
    """
    q, positions, omega, axes = _frames(q, positions, omega)
    n_t, n = q.shape[:2]
    times = np.arange(n_t, dtype=float) if times is None else np.asarray(times, dtype=float)
    paths = []
    for k in range(n_t):
        path = Path(directory) / f"{prefix}_{k:05d}.vtk"
        with atomic_open(path, "w") as f:
            f.write(
                f"# vtk DataFile Version 3.0\nspinax t={float(times[k])!r} q scalar-first q^GB\n"
            )
            f.write(f"ASCII\nDATASET POLYDATA\nPOINTS {n} double\n")
            np.savetxt(f, positions[k], fmt="%.17g")
            f.write(f"VERTICES {n} {2 * n}\n")
            np.savetxt(f, np.stack([np.ones(n), np.arange(n)], axis=-1), fmt="%d")
            f.write(f"POINT_DATA {n}\n")
            for j, name in enumerate("xyz"):
                f.write(f"VECTORS axis_{name} double\n")
                np.savetxt(f, axes[k, :, :, j], fmt="%.17g")
            if omega is not None:
                f.write("VECTORS omega_global double\n")
                np.savetxt(f, np.einsum("nij,nj->ni", axes[k], omega[k]), fmt="%.17g")
            f.write(f"FIELD FieldData 1\nquaternion 4 {n} double\n")
            np.savetxt(f, q[k], fmt="%.17g")
        paths.append(path)
    return paths


def write_extxyz(
    path: str | os.PathLike, q, *, positions=None, times=None, species: str = "B"
) -> Path:
    """Write all frames to one extended-XYZ file that OVITO reads.

    Columns: species, ``pos`` (3), ``orientation`` (4, in OVITO's ``Orientation.X, .Y, .Z, .W``
    order, i.e. **scalar last**, as OVITO expects), ``axis_x``, ``axis_y``, ``axis_z`` (3 each,
    body axes in the global frame). Each frame's comment line has ``Time=`` and states the
    quaternion order.
    """
    q, positions, _, axes = _frames(q, positions, None)
    n_t, n = q.shape[:2]
    times = np.arange(n_t, dtype=float) if times is None else np.asarray(times, dtype=float)
    props = "species:S:1:pos:R:3:orientation:R:4:axis_x:R:3:axis_y:R:3:axis_z:R:3"
    with atomic_open(path, "w") as f:
        for k in range(n_t):
            f.write(
                f"{n}\nProperties={props} Time={float(times[k])!r} "
                f'spinax_note="orientation is q^GB scalar-last (x y z w)"\n'
            )
            xyzw = q[k][:, [1, 2, 3, 0]]
            rows = np.concatenate(
                [positions[k], xyzw, *(axes[k, :, :, j] for j in range(3))], axis=-1
            )
            for row in rows:
                f.write(species + " " + " ".join(f"{v:.17g}" for v in row) + "\n")
    return Path(path)

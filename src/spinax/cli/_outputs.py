"""The files ``spinax simulate`` writes: chosen and checked before any work, written all or none.

Each output (the trajectory, an extended-XYZ file, a directory of VTK frames) comes from the
command line (``--out``, ``--extxyz``, ``--vtk``: written wherever it says) or from the scene
(``output.path``, ``output.extxyz``, ``output.vtk``, the default ``NAME.npz``): a scene file
may only write inside its own directory or the working directory, so running someone else's
scene cannot overwrite files elsewhere. Relative paths are relative to the working directory.
Parent directories must exist (none are created; a VTK directory itself is).
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._scene import SimulationSpec, suffix_problem

_FLAGS = {"path": "--out", "extxyz": "--extxyz", "vtk": "--vtk"}


class OutputError(ValueError):
    """An output path that cannot be written; the message names the flag and the path."""


@dataclass(frozen=True)
class Outputs:
    """Checked destinations: the trajectory file, and optionally extended XYZ and VTK."""

    trajectory: Path
    extxyz: Path | None
    vtk: Path | None

    def paths(self) -> list[Path]:
        return [p for p in (self.trajectory, self.extxyz, self.vtk) if p is not None]


def _problem(path: Path, key: str, from_scene: bool, roots: tuple[Path, ...]) -> str | None:
    """Why ``path`` cannot be the output ``key``, or ``None``."""
    shown = repr(str(path))
    if problem := suffix_problem(str(path), key):
        return problem
    if "\0" in str(path):
        return f"{shown} contains a NUL character"
    if from_scene and not any(path.resolve().is_relative_to(root) for root in roots):
        return (
            f"{shown} is outside the scene file's directory and the working directory (give "
            f"{_FLAGS[key]} on the command line to write there)"
        )
    if key == "vtk" and path.exists() and not path.is_dir():
        return f"{shown} exists and is not a directory"
    if key != "vtk" and path.is_dir():
        return f"{shown} is a directory"
    directory = path if key == "vtk" and path.is_dir() else path.parent
    if not directory.is_dir():
        return f"directory {str(directory)!r} does not exist"
    if not os.access(directory, os.W_OK | os.X_OK):
        return f"cannot write in directory {str(directory)!r}"
    return None


def plan_outputs(scene: SimulationSpec, scene_file: Path | None, **flags: str | None) -> Outputs:
    """Every output of ``scene`` with the command line's ``path``/``extxyz``/``vtk`` flags,
    checked (suffix, directory, confinement) before any work; raises ``OutputError``."""
    roots = (Path.cwd().resolve(),)
    if scene_file is not None:
        roots += (scene_file.resolve().parent,)
    chosen = {}
    for key in ("path", "extxyz", "vtk"):
        flag, field = flags.get(key), scene.output.get(key)
        if key == "path" and flag is None and field is None:
            field = f"{scene.name}.npz"
        if flag is None and field is None:
            continue
        value, from_scene = (field, True) if flag is None else (flag, False)
        problem = "an empty path" if not value else _problem(Path(value), key, from_scene, roots)
        if problem is not None:
            where = f"scene field 'output.{key}'" if from_scene else _FLAGS[key]
            raise OutputError(f"{where}: {problem}")
        chosen[key] = Path(value)
    resolved = [p.resolve() for p in chosen.values()]
    if len(set(resolved)) != len(resolved):
        raise OutputError(f"two outputs are the same path: {sorted(map(str, chosen.values()))}")
    return Outputs(chosen["path"], chosen.get("extxyz"), chosen.get("vtk"))


def write_outputs(outputs: Outputs, t: np.ndarray, q: np.ndarray, omega: np.ndarray) -> None:
    """Write ``t (T,)``, ``q (T, *batch, 4)``, ``ω (T, *batch, 3)`` to every output, replacing
    old files only when all are written (``spinax.io``'s ``all_or_none``)."""
    from .._atomic import all_or_none
    from ..io import save_trajectory, write_extxyz, write_vtk

    frames = (q, omega) if q.ndim == 3 else (q[:, None], omega[:, None])  # (T, N, ...)
    new_directory = outputs.vtk is not None and not outputs.vtk.exists()
    try:
        with all_or_none():
            save_trajectory(outputs.trajectory, t, q, omega)
            if outputs.extxyz is not None:
                write_extxyz(outputs.extxyz, frames[0], times=t)
            if outputs.vtk is not None:
                write_vtk(outputs.vtk, frames[0], omega=frames[1], times=t)
    except BaseException:
        if new_directory and outputs.vtk.is_dir() and not any(outputs.vtk.iterdir()):
            outputs.vtk.rmdir()
        raise

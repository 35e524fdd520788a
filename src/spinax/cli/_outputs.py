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

from ._scene import Scene, suffix_problem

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


def _where(key: str, from_scene: bool) -> str:
    return f"scene field 'output.{key}'" if from_scene else _FLAGS[key]


def _checked(
    path: Path, key: str, from_scene: bool, roots: tuple[Path, ...], problem: str | None
) -> Path:
    where = _where(key, from_scene)
    if problem is None and "\0" in str(path):
        problem = f"{str(path)!r} contains a NUL character"
    if problem is None and from_scene:
        resolved = path.resolve()
        if not any(resolved.is_relative_to(root) for root in roots):
            problem = (
                f"{str(path)!r} is outside the scene file's directory and the working "
                f"directory (give {_FLAGS[key]} on the command line to write there)"
            )
    if problem is None:
        if key == "vtk":
            exists = path.is_dir()
            if path.exists() and not exists:
                problem = f"{str(path)!r} exists and is not a directory"
        else:
            exists = False
            if path.is_dir():
                problem = f"{str(path)!r} is a directory"
        parent = path if exists else path.parent
        if problem is None and not parent.is_dir():
            problem = f"directory {str(parent)!r} does not exist"
        elif problem is None and not os.access(parent, os.W_OK | os.X_OK):
            problem = f"cannot write in directory {str(parent)!r}"
    if problem is not None:
        raise OutputError(f"{where}: {problem}")
    return path


def plan_outputs(scene: Scene, scene_file: Path | None, **flags: str | None) -> Outputs:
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
        if not value:
            raise OutputError(f"{_where(key, from_scene)}: an empty path")
        chosen[key] = _checked(Path(value), key, from_scene, roots, suffix_problem(value, key))
    resolved = [p.resolve() for p in chosen.values()]
    if len(set(resolved)) != len(resolved):
        raise OutputError(f"two outputs are the same path: {sorted(map(str, chosen.values()))}")
    return Outputs(chosen["path"], chosen.get("extxyz"), chosen.get("vtk"))


def write_outputs(outputs: Outputs, t: np.ndarray, q: np.ndarray, omega: np.ndarray) -> None:
    """Write ``t (T,)``, ``q (T, *batch, 4)``, ``ω (T, *batch, 3)`` to every output, replacing
    old files only when all are written (``spinax.io``'s ``all_or_none``)."""
    from ..io import save_trajectory, write_extxyz, write_vtk
    from ..io._atomic import all_or_none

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

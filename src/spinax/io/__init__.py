"""Trajectory files: NPZ and CSV in and out, VTK (ParaView) and extended XYZ (OVITO) out."""

from ._trajectory import CONVENTIONS as CONVENTIONS
from ._trajectory import load_trajectory as load_trajectory
from ._trajectory import save_trajectory as save_trajectory
from ._viewers import write_extxyz as write_extxyz
from ._viewers import write_vtk as write_vtk

__all__ = [
    "CONVENTIONS",
    "load_trajectory",
    "save_trajectory",
    "write_extxyz",
    "write_vtk",
]

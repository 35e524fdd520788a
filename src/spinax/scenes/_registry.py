"""Every scene by name, as a ``Scene``."""

from ._damped import damped
from ._free import dzhanibekov, free_asymmetric
from ._gimbal_lock import gimbal_lock
from ._heavy_top import heavy_top
from ._scene import Scene
from .del_valle import del_valle_cylinder


def _cylinder() -> Scene:
    body, state0, span, reference = del_valle_cylinder()
    return Scene(
        body=body,
        state0=state0,
        span=span,
        reference=reference,
        needs="constant body torque on a symmetric top: analytic ω, q by a tight ODE solve",
        reference_error=1e-11,
    )


_BUILDERS = {
    "free_asymmetric": free_asymmetric,
    "dzhanibekov": dzhanibekov,
    "heavy_top": heavy_top,
    "del_valle_cylinder": _cylinder,
    "damped": damped,
    "gimbal_lock": gimbal_lock,
}
SCENES = tuple(_BUILDERS)
"""The names of the built-in scenes, in the order ``spinax.scenes.scene(name)`` knows them."""


def scene(name: str) -> Scene:
    """The scene called ``name`` (one of ``SCENES``) with its default parameters."""
    if name not in _BUILDERS:
        raise ValueError(f"unknown scene {name!r}; choose one of {SCENES}")
    return _BUILDERS[name]()

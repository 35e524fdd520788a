"""Exact solutions: torque-free and damped rigid-body motion, written in JAX.

``free_motion`` and ``damped_motion`` take an inertia model and a ``State``;
``free_motion_principal`` is the array core in a principal frame; ``free_flow`` and
``principal_free_flow`` are the same flow on components ``(q, L)``, what the splittings step.
"""

from ._free import free_motion_principal as free_motion_principal
from ._motion import damped_motion as damped_motion
from ._motion import free_flow as free_flow
from ._motion import free_motion as free_motion
from ._motion import principal_free_flow as principal_free_flow

__all__ = [
    "damped_motion",
    "free_flow",
    "free_motion",
    "free_motion_principal",
    "principal_free_flow",
]

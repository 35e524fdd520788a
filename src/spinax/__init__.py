"""spinax: batched, accurate, differentiable rigid-body rotation in JAX.

Names and subpackages are imported on first use (PEP 562), so ``import spinax`` and the
``spinax`` command's ``--help`` do not load JAX; ``spinax.integrate``, ``from spinax import
RigidBody`` and ``spinax.quaternion`` work as usual.
"""

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_SUBMODULES = (
    "analysis",
    "bench",
    "dynamics",
    "euler",
    "exact",
    "fit",
    "io",
    "matrix",
    "models",
    "plot",
    "quaternion",
    "scenes",
    "solvers",
    "special",
)
_NAMES = {
    "integrate": "._integrate",
    "valid_bodies": "._integrate",
    "Renormalise": ".solvers",
    "Rotation": "._algebra.rotation",
    "Slerp": "._algebra.rotation",
    "Stepper": "._stepper",
    "StepperState": "._stepper",
    "RigidBodyTerm": ".dynamics",
    "vector_field": ".dynamics",
    **dict.fromkeys(
        (
            "AbstractInertia",
            "AbstractTorque",
            "BodyTorque",
            "ComponentState",
            "Damping",
            "GlobalTorque",
            "Gravity",
            "InertiaTensor",
            "NoTorque",
            "PrincipalMoments",
            "ProportionalDamping",
            "RigidBody",
            "Sphere",
            "State",
            "SymmetricTop",
            "TorqueFunction",
            "TorqueSum",
            "euler_equations",
        ),
        ".models",
    ),
}
__all__ = ["__version__", *_SUBMODULES, *_NAMES]

if TYPE_CHECKING:  # the same names, for static tools (type checkers, the API docs)
    from . import analysis as analysis
    from . import bench as bench
    from . import dynamics as dynamics
    from . import euler as euler
    from . import exact as exact
    from . import fit as fit
    from . import io as io
    from . import matrix as matrix
    from . import models as models
    from . import plot as plot
    from . import quaternion as quaternion
    from . import scenes as scenes
    from . import solvers as solvers
    from . import special as special
    from ._algebra.rotation import Rotation as Rotation
    from ._algebra.rotation import Slerp as Slerp
    from ._integrate import integrate as integrate
    from ._integrate import valid_bodies as valid_bodies
    from ._stepper import Stepper as Stepper
    from ._stepper import StepperState as StepperState
    from .dynamics import RigidBodyTerm as RigidBodyTerm
    from .dynamics import vector_field as vector_field
    from .models import AbstractInertia as AbstractInertia
    from .models import AbstractTorque as AbstractTorque
    from .models import BodyTorque as BodyTorque
    from .models import ComponentState as ComponentState
    from .models import Damping as Damping
    from .models import GlobalTorque as GlobalTorque
    from .models import Gravity as Gravity
    from .models import InertiaTensor as InertiaTensor
    from .models import NoTorque as NoTorque
    from .models import PrincipalMoments as PrincipalMoments
    from .models import ProportionalDamping as ProportionalDamping
    from .models import RigidBody as RigidBody
    from .models import Sphere as Sphere
    from .models import State as State
    from .models import SymmetricTop as SymmetricTop
    from .models import TorqueFunction as TorqueFunction
    from .models import TorqueSum as TorqueSum
    from .models import euler_equations as euler_equations
    from .solvers import Renormalise as Renormalise


def __getattr__(name: str):
    if name in _NAMES:
        value = getattr(importlib.import_module(_NAMES[name], __name__), name)
    elif name.startswith("__"):
        raise AttributeError(f"module 'spinax' has no attribute {name!r}")
    else:  # any subpackage: the public ones above, spinax.bench, spinax.models ...
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{name}":
                raise  # a dependency of the module is missing: say which
            raise AttributeError(f"module 'spinax' has no attribute {name!r}") from None
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})

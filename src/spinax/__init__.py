"""spinax: batched, accurate, differentiable rigid-body rotation in JAX."""

from . import analysis as analysis
from . import dynamics as dynamics
from . import euler as euler
from . import exact as exact
from . import fast as fast
from . import fit as fit
from . import io as io
from . import matrix as matrix
from . import models as models
from . import quaternion as quaternion
from . import solvers as solvers
from . import special as special
from ._integrate import integrate as integrate
from ._renormalise import Renormalise as Renormalise
from .dynamics import RigidBodyTerm as RigidBodyTerm
from .dynamics import vector_field as vector_field
from .models import AbstractInertia as AbstractInertia
from .models import AbstractTorque as AbstractTorque
from .models import BodyTorque as BodyTorque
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

__version__ = "0.1.0"

# Imported on first use: plot needs matplotlib, and neither is needed to integrate.
_LAZY_MODULES = ("bench", "plot", "scenes")

__all__ = [
    "AbstractInertia",
    "AbstractTorque",
    "BodyTorque",
    "Damping",
    "GlobalTorque",
    "Gravity",
    "InertiaTensor",
    "NoTorque",
    "PrincipalMoments",
    "ProportionalDamping",
    "Renormalise",
    "RigidBody",
    "RigidBodyTerm",
    "Sphere",
    "State",
    "SymmetricTop",
    "TorqueFunction",
    "TorqueSum",
    "analysis",
    "bench",
    "dynamics",
    "euler",
    "euler_equations",
    "exact",
    "fast",
    "fit",
    "integrate",
    "io",
    "matrix",
    "models",
    "plot",
    "quaternion",
    "scenes",
    "solvers",
    "special",
    "vector_field",
]


def __getattr__(name: str):
    if name in _LAZY_MODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY_MODULES})

"""spinax: batched, accurate, differentiable rigid-body rotation in JAX."""

from . import analysis as analysis
from . import euler as euler
from . import exact as exact
from . import fit as fit
from . import io as io
from . import matrix as matrix
from . import quaternion as quaternion
from . import solvers as solvers
from . import special as special
from ._integrate import integrate as integrate
from ._stepper import Stepper as Stepper
from ._stepper import StepperState as StepperState
from .solvers import Renormalise as Renormalise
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

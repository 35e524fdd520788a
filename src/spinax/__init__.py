"""spinax: batched, accurate, differentiable rigid-body rotation in JAX."""

from . import euler as euler
from . import exact as exact
from . import matrix as matrix
from . import quaternion as quaternion
from . import solvers as solvers
from . import special as special

__version__ = "0.1.0"

"""spinax: batched, accurate, differentiable rigid-body rotation in JAX."""

from . import quaternion as quaternion

__version__ = "0.1.0"

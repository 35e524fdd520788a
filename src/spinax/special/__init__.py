"""Special functions in JAX: Jacobi elliptic functions and elliptic integrals.

Real arguments, scipy's conventions (parameter ``m = k²``), fixed iteration counts (jit, vmap
and grad work; no data-dependent loops), float32 and float64.
"""

from ._carlson import elliprc as elliprc
from ._carlson import elliprf as elliprf
from ._carlson import elliprj as elliprj
from ._jacobi import ellipj as ellipj
from ._jacobi import ellipk as ellipk
from ._legendre import ellipkinc as ellipkinc
from ._legendre import ellippi as ellippi
from ._legendre import ellippiinc as ellippiinc

__all__ = [
    "ellipj",
    "ellipk",
    "ellipkinc",
    "ellippi",
    "ellippiinc",
    "elliprc",
    "elliprf",
    "elliprj",
]

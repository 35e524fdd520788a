"""The ``integrate`` entry point, its state representations and its exact path (layer 5)."""

from ._checks import valid_bodies as valid_bodies
from ._integrate import integrate as integrate
from ._norms import PerBodyRMSNorm as PerBodyRMSNorm
from ._representations import EulerState as EulerState
from ._representations import MatrixState as MatrixState

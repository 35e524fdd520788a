"""The ``integrate`` entry point, its state representations and its exact path (layer 5)."""

from ._checks import check_body_dtypes as check_body_dtypes
from ._checks import check_stepped_batch as check_stepped_batch
from ._checks import check_times as check_times
from ._checks import checked_state as checked_state
from ._checks import valid_bodies as valid_bodies
from ._integrate import integrate as integrate
from ._norms import PerBodyRMSNorm as PerBodyRMSNorm
from ._representations import EulerState as EulerState
from ._representations import MatrixState as MatrixState

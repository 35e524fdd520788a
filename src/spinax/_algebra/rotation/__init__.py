"""scipy's ``Rotation`` and ``Slerp`` as equinox Modules over spinax's algebra."""

from .rotation import Rotation as Rotation
from .slerp import Slerp as Slerp

"""NO_SQUISH composed by Yoshida's triple jump: order 4."""

from typing import ClassVar

import equinox as eqx

from ..models import ComponentBody
from ._no_squish import no_squish_drift
from ._splitting import AbstractSplitting

_CBRT2 = 2 ** (1 / 3)
_OUTER = 1 / (2 - _CBRT2)
_INNER = 1 - 2 * _OUTER


class NoSquish4(AbstractSplitting):
    """Three NO_SQUISH steps of ``w₁ h, w₀ h, w₁ h`` with ``w₁ = 1/(2 − 2^{1/3})``,
    ``w₀ = 1 − 2 w₁`` (order 4; the middle step runs backwards).

    Yoshida's symmetric triple jump (Phys. Lett. A 150, 262 (1990)) of the second-order
    symmetric NO_SQUISH step: symplectic and reversible like it, three torque evaluations per
    step (at ``t₀ + w₁ h``, ``t₀ + (w₁ + w₀) h`` and ``t₁``), 15 planar rotations.

    Attributes:
        substeps: free-rotor sub-cycles per sub-step (see ``NoSquish``).
    """

    weights: ClassVar[tuple[float, ...]] = (_OUTER, _INNER, _OUTER)
    substeps: int = eqx.field(static=True, default=1)

    def order(self, terms):
        return 4

    def drift(self, body: ComponentBody, h, q, momentum):
        return no_squish_drift(body, h, q, momentum, self.substeps)

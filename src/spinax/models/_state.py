"""The state of a rigid body: orientation quaternion and body-frame angular velocity."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._math import safe_norm
from .._shapes import check_last_axis


class State(eqx.Module):
    """Orientation and angular velocity of one body or of a batch of bodies.

    Attributes:
        q: unit quaternion ``q = q^GB`` (scalar first), body → global, shape ``(*batch, 4)``.
        omega: angular velocity in the body frame ``ω^B``, shape ``(*batch, 3)``.

    A batch of N bodies has ``q`` of shape ``(N, 4)`` and ``omega`` of shape ``(N, 3)``.
    The same Module holds time derivatives (``State(q̇, ω̇)``) returned by vector fields.
    """

    q: Float[Array, "*batch 4"]
    omega: Float[Array, "*batch 3"]

    def __init__(self, q: Float[ArrayLike, "*batch 4"], omega: Float[ArrayLike, "*batch 3"]):
        q = check_last_axis(q, 4, "State.q")
        omega = check_last_axis(omega, 3, "State.omega")
        if q.shape[:-1] != omega.shape[:-1]:
            raise ValueError(
                "State.q and State.omega must have the same batch shape; got "
                f"q {q.shape} and omega {omega.shape}"
            )
        self.q = q
        self.omega = omega

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """The leading (batch) axes shared by ``q`` and ``omega``."""
        return self.omega.shape[:-1]

    def projected(self) -> "State":
        """``State(q / |q|, ω)``: the nearest state with a unit quaternion.

        A zero ``q`` (an invalid state) stays zero rather than becoming NaN, so that the
        projection never spreads a bad body's values.
        """
        norm = safe_norm(self.q)[..., None]
        return State(self.q / jnp.where(norm > 0, norm, 1), self.omega)

"""The state of a rigid body: orientation quaternion and body-frame angular velocity."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import _components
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


class ComponentState(eqx.Module):
    """A ``State`` as a structure of arrays: the solvers' layout inside ``diffeqsolve``.

    ``q = (q0, q1, q2, q3)`` and ``omega = (ω1, ω2, ω3)`` (body frame), each component an array
    of the batch's shape. Elementwise arithmetic on it runs with unit stride over the bodies,
    which XLA on CPU vectorises; ``(N, 4)`` and ``(N, 3)`` arrays need strided access for the
    same formulas (docs/benchmarks.md). ``spinax.integrate`` converts once at entry and when
    saving. The same Module holds time derivatives (``ComponentState(q̇, ω̇)``).

    Attributes:
        q: the four components of ``q = q^GB``, each ``(*batch,)``.
        omega: the three components of ``ω^B``, each ``(*batch,)``.
    """

    q: tuple[Array, Array, Array, Array]
    omega: tuple[Array, Array, Array]

    @staticmethod
    def from_state(state: State) -> "ComponentState":
        """The components of a ``State``."""
        return ComponentState(
            tuple(state.q[..., i] for i in range(4)), tuple(state.omega[..., i] for i in range(3))
        )

    def to_state(self) -> State:
        """The ``State`` of these components (any leading axes, e.g. saved times, kept)."""
        stack = lambda xs: jnp.stack(jnp.broadcast_arrays(*xs), axis=-1)
        return State(stack(self.q), stack(self.omega))

    def projected(self) -> "ComponentState":
        """``q ← q / |q|`` (``spinax.solvers.Renormalise``'s projection); a zero q becomes NaN."""
        return ComponentState(_components.normalize(self.q), self.omega)

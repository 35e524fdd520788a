"""``Scene``: what a benchmark needs to know about a test problem."""

from collections.abc import Callable
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..models import RigidBody, State


class Scene(NamedTuple):
    """A test problem: body, initial state, time span, reference solution, model it needs.

    Attributes:
        body: the rigid body (batch) to integrate.
        state0: the initial ``State`` at ``span[0]``.
        span: ``(t0, t1)``.
        reference: ``reference(t) -> State`` at a scalar time ``t`` (a leading time axis for
            ``t`` of shape ``(T,)``, where the scene says so), accurate to ``reference_error``.
        needs: which model the physics needs, e.g. "torque-free: exact solution, no ODE".
        reference_error: the accuracy the reference claims (geodesic angle and relative ω).
    """

    body: RigidBody
    state0: State
    span: tuple[float, float]
    reference: Callable[[Float[ArrayLike, "*times"]], State]
    needs: str
    reference_error: float


def random_state(n: int, seed: int, omega_max: float) -> State:
    """``n`` bodies with uniform random orientations and ``ω^B`` uniform in ``[−ω_max, ω_max]³``
    (numpy's generator: the same numbers on every machine and no compilation)."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    omega = rng.uniform(-omega_max, omega_max, size=(n, 3))
    return State(jnp.asarray(q), jnp.asarray(omega))


def moments_batch(moments: tuple[float, float, float], n: int) -> Float[Array, "n 3"]:
    """The same principal moments for each of ``n`` bodies, ``(n, 3)``."""
    return jnp.broadcast_to(jnp.asarray(moments), (n, 3))

"""Observed motion: times, orientations, optional angular velocities, weights and a mask.

Validation happens once, at construction, on concrete arrays (build ``Observations`` outside
``jit``). Every problem is a ``ValueError`` that names it and where it is:

* shapes that do not match (``t (T,)`` or ``(N, T)``; ``q (T, 4)`` or ``(N, T, 4)``; ``omega``
  like ``q`` with 3; ``weights`` and ``mask`` like ``t``), fewer than two observations;
* non-finite times, or times that are not strictly increasing (unsorted or duplicate);
* NaN or infinite ``q``, ``omega`` or weights at an observation that is not masked out, negative
  weights, a body with no observation left;
* quaternions whose norm differs from 1 by more than ``unit_tolerance``. Within the tolerance
  they are normalised (files written with a few decimals are not exactly unit).

Mask behaviour (documented): an observation with ``mask = False`` is missing; its values may be
anything, NaN included: they are replaced by the identity rotation and zero ω, and they carry
no weight, so they can never make the loss NaN.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float


def _where(bad: np.ndarray) -> str:
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    return f"at index {index[0] if len(index) == 1 else index}"


class Observations(eqx.Module):
    """Observations of one body (``q (T, 4)``) or of a batch of N bodies (``q (N, T, 4)``).

    The first time ``t[..., 0]`` is the time of the model's initial state.

    Attributes:
        t: observation times, strictly increasing, ``(T,)`` or ``(N, T)`` (a shared ``(T,)`` is
            broadcast to ``(N, T)`` for a batch).
        q: observed ``q^GB``, unit, ``(*batch, T, 4)``.
        omega: observed body-frame ``ω^B`` ``(*batch, T, 3)``, or ``None``.
        weights: per-observation weights ``>= 0`` ``(*batch, T)``, default 1.
        mask: ``True`` where observed ``(*batch, T)``, default all ``True``.
    """

    t: Float[Array, "*batch T"]
    q: Float[Array, "*batch T 4"]
    omega: Float[Array, "*batch T 3"] | None
    weights: Float[Array, "*batch T"]
    mask: Bool[Array, "*batch T"]

    def __init__(
        self,
        t: Float[ArrayLike, "*batch T"],
        q: Float[ArrayLike, "*batch T 4"],
        omega: Float[ArrayLike, "*batch T 3"] | None = None,
        *,
        weights: Float[ArrayLike, "*batch T"] | None = None,
        mask: Bool[ArrayLike, "*batch T"] | None = None,
        unit_tolerance: float = 1e-3,
    ):
        q = np.asarray(q, dtype=np.result_type(np.asarray(q).dtype, np.float32))
        if q.ndim not in (2, 3) or q.shape[-1] != 4:
            raise ValueError(f"Observations.q must have shape (T, 4) or (N, T, 4); got {q.shape}")
        batch, length = q.shape[:-2], q.shape[-2]
        if length < 2:
            raise ValueError(f"Observations need at least 2 times; got {length}")
        dtype = q.dtype

        def matched(x, name, trailing=()):
            x = np.asarray(x)
            wanted = (*batch, length, *trailing)
            if x.shape == (length, *trailing):
                return np.broadcast_to(x, wanted)
            if x.shape != wanted:
                raise ValueError(
                    f"Observations.{name} must have shape {wanted} to match q {q.shape}; "
                    f"got {x.shape}"
                )
            return x

        t = matched(t, "t").astype(dtype)
        mask = np.ones((*batch, length), bool) if mask is None else matched(mask, "mask")
        if mask.dtype != bool:
            raise ValueError(f"Observations.mask must be boolean; got dtype {mask.dtype}")
        weights = (
            np.ones((*batch, length), dtype) if weights is None else matched(weights, "weights")
        )
        weights = weights.astype(dtype)
        if omega is not None:
            omega = matched(np.asarray(omega, dtype), "omega", (3,))

        if not np.all(np.isfinite(t)):
            raise ValueError(f"Observations.t has a non-finite time {_where(~np.isfinite(t))}")
        step = np.diff(t, axis=-1)
        if np.any(step == 0):
            raise ValueError(f"Observations.t has a duplicate time {_where(step == 0)}")
        if np.any(step < 0):
            raise ValueError(
                f"Observations.t is not sorted (strictly increasing) {_where(step < 0)}"
            )
        for name, values in (("q", q), ("omega", omega), ("weights", weights)):
            if values is None:
                continue
            bad = ~np.isfinite(values)
            bad = bad.any(axis=-1) if values.ndim > mask.ndim else bad
            if np.any(bad & mask):
                raise ValueError(
                    f"Observations.{name} has NaN or infinite values {_where(bad & mask)} "
                    "(pass mask=False there for a missing observation)"
                )
        if np.any((weights < 0) & mask):
            raise ValueError(f"Observations.weights are negative {_where((weights < 0) & mask)}")
        if np.any(np.sum(np.where(mask, weights, 0), axis=-1) <= 0):
            raise ValueError("Observations: a body has no unmasked observation with weight > 0")

        identity = np.array([1, 0, 0, 0], dtype)
        norm = np.linalg.norm(np.where(mask[..., None], q, identity), axis=-1)
        off_unit = np.abs(norm - 1) > unit_tolerance
        if np.any(off_unit):
            raise ValueError(
                f"Observations.q is not a unit quaternion {_where(off_unit)} (norm "
                f"{norm[tuple(np.argwhere(off_unit)[0])]:.6g}, tolerance {unit_tolerance}); "
                "normalise the data or raise unit_tolerance"
            )
        self.q = jnp.asarray(np.where(mask[..., None], q / norm[..., None], identity))
        if omega is None:
            self.omega = None
        else:
            self.omega = jnp.asarray(np.where(mask[..., None], omega, 0))
        self.t = jnp.asarray(t)
        self.weights = jnp.asarray(np.where(mask, weights, 0))
        self.mask = jnp.asarray(mask)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one body, ``(N,)`` for a batch."""
        return self.t.shape[:-1]

    @property
    def count(self) -> Float[Array, "*batch"]:
        """Number of unmasked observations per body."""
        return jnp.sum(self.mask, axis=-1)

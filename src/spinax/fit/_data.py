"""Observed motion: times, orientations, optional angular velocities, weights and a mask.

Arrays are time first, as ``spinax.integrate`` returns them (``sol.ys``) and ``spinax.io``
reads and writes them: ``q (T, 4)`` for one body, ``(T, N, 4)`` for a batch of N, so
``Observations(sol.ts, sol.ys.q)`` (or ``Observations.from_solution(sol)``) needs no
transposition. Before, ``Observations`` took bodies first, ``(N, T, 4)``; old code then fails
with an error that says so, never silently: where ``q``'s first two axes differ, the shapes do
not match ``t``; where they are equal (as many bodies as times) the layout cannot be told from
the shapes, and ``bodies=N`` must confirm it.

Validation happens once, at construction, on concrete arrays (build ``Observations`` outside
``jit``). Every problem is a ``ValueError`` that names it and where it is:

* shapes that do not match (``t (T,)`` or ``(T, N)``; ``q (T, 4)`` or ``(T, N, 4)``; ``omega``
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
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float


def _where(bad: np.ndarray) -> str:
    """Where the first ``True`` of a ``(T, *batch)`` array is: its time index and body."""
    index = [int(i) for i in np.argwhere(bad)[0]]
    return f"at index {index[0]}" + (f" of body {index[1]}" if len(index) > 1 else "")


_LAYOUT = "(T, 4) or (T, N, 4) (time first, as spinax.integrate returns sol.ys)"


class Observations(eqx.Module):
    """Observations of one body (``q (T, 4)``) or of a batch of N bodies (``q (T, N, 4)``).

    Time first, the layout of ``spinax.integrate``'s ``sol.ys`` and of ``spinax.io``. The
    first time ``t[0]`` is the time of the model's initial state.

    Attributes:
        t: observation times, strictly increasing, ``(T,)`` or ``(T, N)`` (a shared ``(T,)``
            is broadcast to ``(T, N)`` for a batch).
        q: observed ``q^GB``, unit, ``(T, *batch, 4)``.
        omega: observed body-frame ``ω^B`` ``(T, *batch, 3)``, or ``None``.
        weights: per-observation weights ``>= 0`` ``(T, *batch)``, default 1.
        mask: ``True`` where observed ``(T, *batch)``, default all ``True``.
    """

    # "T *batch" (time, then the batch) parses as Python, so ruff reads names in it: noqa.
    t: Float[Array, "T *batch"]  # noqa: F821
    q: Float[Array, "T *batch 4"]
    omega: Float[Array, "T *batch 3"] | None
    weights: Float[Array, "T *batch"]  # noqa: F821
    mask: Bool[Array, "T *batch"]  # noqa: F821

    def __init__(
        self,
        t: Float[ArrayLike, "T *batch"],  # noqa: F821
        q: Float[ArrayLike, "T *batch 4"],
        omega: Float[ArrayLike, "T *batch 3"] | None = None,
        *,
        weights: Float[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        mask: Bool[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        unit_tolerance: float = 1e-3,
        bodies: int | None = None,
    ):
        """Args:
        t, q, omega, weights, mask: see the attributes; time first.
        unit_tolerance: the largest ``| |q| − 1 |`` that is normalised rather than refused.
        bodies: the number of bodies N of a batch, checked against ``q``'s second axis;
            needed only where ``q`` is ``(T, T, 4)`` (as many bodies as times), to confirm
            that the layout is time first.
        """
        q = np.asarray(q, dtype=np.result_type(np.asarray(q).dtype, np.float32))
        if q.ndim not in (2, 3) or q.shape[-1] != 4:
            raise ValueError(f"Observations.q must have shape {_LAYOUT}; got {q.shape}")
        length, batch = q.shape[0], q.shape[1:-1]
        if length < 2:
            raise ValueError(f"Observations need at least 2 times; got {length}")
        t_length = np.shape(t)[0] if np.ndim(t) else None
        if batch and t_length != length and t_length == batch[0]:
            raise ValueError(
                f"Observations.q {q.shape} does not match t's {t_length} times: q must be "
                f"{_LAYOUT}; it looks bodies first (N, T, 4), the layout Observations took "
                "before: np.moveaxis(q, 0, 1) converts it (omega, weights, mask likewise)"
            )
        if bodies is not None and batch != (bodies,):
            raise ValueError(
                f"Observations: bodies={bodies} but q {q.shape} holds {batch[0] if batch else 1}"
            )
        if batch and bodies is None and batch[0] == length:
            raise ValueError(
                f"Observations.q has shape {q.shape}, as many bodies as times, so its layout "
                f"cannot be told from the shapes: q must be {_LAYOUT} (not bodies first, the "
                f"layout Observations took before); pass bodies={length} to confirm"
            )
        dtype = q.dtype

        def matched(x, name, trailing=()):
            x = np.asarray(x)
            wanted = (length, *batch, *trailing)
            if batch and x.shape == (length, *trailing):  # shared by every body
                return np.broadcast_to(np.expand_dims(x, 1), wanted)
            if x.shape != wanted:
                raise ValueError(
                    f"Observations.{name} must have shape {wanted} to match q {q.shape} "
                    f"(time first); got {x.shape}"
                )
            return x

        t = matched(t, "t").astype(dtype)
        mask = np.ones((length, *batch), bool) if mask is None else matched(mask, "mask")
        if mask.dtype != bool:
            raise ValueError(f"Observations.mask must be boolean; got dtype {mask.dtype}")
        weights = (
            np.ones((length, *batch), dtype) if weights is None else matched(weights, "weights")
        )
        weights = weights.astype(dtype)
        if omega is not None:
            omega = matched(np.asarray(omega, dtype), "omega", (3,))

        if not np.all(np.isfinite(t)):
            raise ValueError(f"Observations.t has a non-finite time {_where(~np.isfinite(t))}")
        step = np.diff(t, axis=0)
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
        if np.any(np.sum(np.where(mask, weights, 0), axis=0) <= 0):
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

    @classmethod
    def from_solution(cls, sol, *, omega: bool = True, **kwargs) -> "Observations":
        """The saved states of a ``spinax.integrate`` solution as observations: ``sol.ts``,
        ``sol.ys.q`` and (with ``omega``) ``sol.ys.omega``, time first by construction.

        Args:
            sol: a ``diffrax.Solution`` whose ``ys`` is a ``State`` (``SaveAt(ts=...)``).
            omega: observe ω as well as q.
            **kwargs: ``weights``, ``mask``, ``unit_tolerance``, as for ``Observations``.
        """
        q = np.asarray(sol.ys.q)
        bodies = q.shape[1] if q.ndim == 3 else None
        w = sol.ys.omega if omega else None
        return cls(sol.ts, q, w, bodies=bodies, **kwargs)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one body, ``(N,)`` for a batch."""
        return self.t.shape[1:]

    @property
    def count(self) -> Float[Array, "*batch"]:
        """Number of unmasked observations per body."""
        return jnp.sum(self.mask, axis=0)


def bodies_leading(data: Observations) -> Observations:
    """``data`` with the body axis first, ``(N, T, ...)``: the input of a ``vmap`` over bodies,
    whose every slice is then one body's own ``(T, ...)`` observations (the layout ``Loss``
    and ``predict`` work in); ``data`` itself for one body."""
    if not data.batch_shape:
        return data
    return jax.tree.map(lambda x: jnp.moveaxis(x, 1, 0), data)

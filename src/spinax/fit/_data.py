"""Observed motion: times, orientations and/or angular velocities, weights and masks.

Arrays are time first, as ``spinax.integrate`` returns them (``sol.ys``) and ``spinax.io``
reads and writes them: ``q (T, 4)`` for one body, ``(T, N, 4)`` for a batch of N, so
``Observations(sol.ts, sol.ys.q)`` (or ``Observations.from_solution(sol)``) needs no
transposition. Before, ``Observations`` took bodies first, ``(N, T, 4)``; old code then fails
with an error that says so, never silently: where ``q``'s first two axes differ, the shapes do
not match ``t``; where they are equal (as many bodies as times) the layout cannot be told from
the shapes, and ``bodies=N`` must confirm it.

Either channel may be absent: ``Observations(t, omega=gyro)`` holds angular velocities alone
(a gyroscope, ``omega (T, 3)`` or ``(T, N, 3)``, whose layout then sets ``T`` and ``N``), and
the per-channel masks ``q_mask`` and ``omega_mask`` say which samples of each channel exist,
so orientations on some samples and angular velocities on others are one set of data.

Validation happens once, at construction, on concrete arrays (build ``Observations`` outside
``jit``). Every problem is a ``ValueError`` that names it and where it is:

* neither ``q`` nor ``omega``; shapes that do not match (``t (T,)`` or ``(T, N)``; ``q (T, 4)``
  or ``(T, N, 4)``; ``omega`` like ``q`` with 3; ``weights`` and the masks like ``t``), fewer
  than two observations; a channel mask without its channel;
* non-finite times, or times that are not strictly increasing (unsorted or duplicate);
* NaN or infinite ``q``, ``omega`` or weights at an observation that is not masked out, negative
  weights, a body with no observation left;
* quaternions whose norm differs from 1 by more than ``unit_tolerance``. Within the tolerance
  they are normalised (files written with a few decimals are not exactly unit).

Mask behaviour (documented): an observation with ``mask = False`` is missing in every channel,
one with ``q_mask = False`` (``omega_mask = False``) misses its orientation (angular velocity)
only; missing values may be anything, NaN included: they are replaced by the identity rotation
and zero ω, and they carry no weight, so they can never make the loss NaN.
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


def _layout(width: int) -> str:
    return f"(T, {width}) or (T, N, {width}) (time first, as spinax.integrate returns sol.ys)"


class Observations(eqx.Module):
    """Observations of one body (``(T, ...)``) or of a batch of N bodies (``(T, N, ...)``).

    Time first, the layout of ``spinax.integrate``'s ``sol.ys`` and of ``spinax.io``. The
    first time ``t[0]`` is the time of the model's initial state.

    Attributes:
        t: observation times, strictly increasing, ``(T,)`` or ``(T, N)`` (a shared ``(T,)``
            is broadcast to ``(T, N)`` for a batch).
        q: observed ``q^GB``, unit, ``(T, *batch, 4)``, or ``None`` (angular velocity only).
        omega: observed body-frame ``ω^B`` ``(T, *batch, 3)`` (e.g. a gyroscope), or ``None``.
        weights: per-observation weights ``>= 0`` ``(T, *batch)``, default 1, zero where
            nothing is observed.
        mask: ``True`` where some channel is observed ``(T, *batch)``.
        q_mask: ``True`` where the orientation is observed ``(T, *batch)``; ``None`` without q.
        omega_mask: ``True`` where ω is observed ``(T, *batch)``; ``None`` without ω.
    """

    # "T *batch" (time, then the batch) parses as Python, so ruff reads names in it: noqa.
    t: Float[Array, "T *batch"]  # noqa: F821
    q: Float[Array, "T *batch 4"] | None
    omega: Float[Array, "T *batch 3"] | None
    weights: Float[Array, "T *batch"]  # noqa: F821
    mask: Bool[Array, "T *batch"]  # noqa: F821
    q_mask: Bool[Array, "T *batch"] | None  # noqa: F821
    omega_mask: Bool[Array, "T *batch"] | None  # noqa: F821

    def __init__(
        self,
        t: Float[ArrayLike, "T *batch"],  # noqa: F821
        q: Float[ArrayLike, "T *batch 4"] | None = None,
        omega: Float[ArrayLike, "T *batch 3"] | None = None,
        *,
        weights: Float[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        mask: Bool[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        q_mask: Bool[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        omega_mask: Bool[ArrayLike, "T *batch"] | None = None,  # noqa: F821
        unit_tolerance: float = 1e-3,
        bodies: int | None = None,
    ):
        """Args:
        t, q, omega, weights, mask: see the attributes; time first; ``q``, ``omega`` or both.
        q_mask, omega_mask: which samples of each channel are observed (default: all that
            ``mask`` keeps); combined with ``mask``.
        unit_tolerance: the largest ``| |q| − 1 |`` that is normalised rather than refused.
        bodies: the number of bodies N of a batch, checked against the data's second axis;
            needed only where it is ``(T, T, ...)`` (as many bodies as times), to confirm
            that the layout is time first.
        """
        if q is None and omega is None:
            raise ValueError(
                "Observations need q (orientations), omega (angular velocities) or both"
            )
        # The first channel given sets the layout: T, the batch and the dtype.
        name, width = ("q", 4) if q is not None else ("omega", 3)
        lead = np.asarray(q if q is not None else omega)
        lead = lead.astype(np.result_type(lead.dtype, np.float32))
        if lead.ndim not in (2, 3) or lead.shape[-1] != width:
            raise ValueError(
                f"Observations.{name} must have shape {_layout(width)}; got {lead.shape}"
            )
        length, batch = lead.shape[0], lead.shape[1:-1]
        if length < 2:
            raise ValueError(f"Observations need at least 2 times; got {length}")
        t_length = np.shape(t)[0] if np.ndim(t) else None
        if batch and t_length != length and t_length == batch[0]:
            raise ValueError(
                f"Observations.{name} {lead.shape} does not match t's {t_length} times: {name} "
                f"must be {_layout(width)}; it looks bodies first (N, T, {width}), the layout "
                f"Observations took before: np.moveaxis({name}, 0, 1) converts it (q, omega, "
                "weights, mask likewise)"
            )
        if bodies is not None and batch != (bodies,):
            raise ValueError(
                f"Observations: bodies={bodies} but {name} {lead.shape} holds "
                f"{batch[0] if batch else 1}"
            )
        if batch and bodies is None and batch[0] == length:
            raise ValueError(
                f"Observations.{name} has shape {lead.shape}, as many bodies as times, so its "
                f"layout cannot be told from the shapes: {name} must be {_layout(width)} (not "
                f"bodies first, the layout Observations took before); pass bodies={length} to "
                "confirm"
            )
        dtype, lead_name = lead.dtype, name

        def matched(x, name, trailing=()):
            x = np.asarray(x)
            wanted = (length, *batch, *trailing)
            if batch and x.shape == (length, *trailing):  # shared by every body
                return np.broadcast_to(np.expand_dims(x, 1), wanted)
            if x.shape != wanted:
                raise ValueError(
                    f"Observations.{name} must have shape {wanted} to match {lead_name} "
                    f"{lead.shape} (time first); got {x.shape}"
                )
            return x

        def boolean(x, name):
            x = matched(x, name)
            if x.dtype != bool:
                raise ValueError(f"Observations.{name} must be boolean; got dtype {x.dtype}")
            return x

        t = matched(t, "t").astype(dtype)
        mask = np.ones((length, *batch), bool) if mask is None else boolean(mask, "mask")
        weights = (
            np.ones((length, *batch), dtype) if weights is None else matched(weights, "weights")
        )
        weights = weights.astype(dtype)

        def channel(values, given, name, trailing):
            if values is None:
                if given is not None:
                    raise ValueError(f"Observations.{name}_mask is given but {name} is not")
                return None, None
            values = matched(np.asarray(values, dtype), name, (trailing,))
            return values, mask if given is None else mask & boolean(given, f"{name}_mask")

        q, q_mask = channel(q, q_mask, "q", 4)
        omega, omega_mask = channel(omega, omega_mask, "omega", 3)
        observed = np.zeros_like(mask)
        for m in (q_mask, omega_mask):
            observed = observed if m is None else observed | m

        if not np.all(np.isfinite(t)):
            raise ValueError(f"Observations.t has a non-finite time {_where(~np.isfinite(t))}")
        step = np.diff(t, axis=0)
        if np.any(step == 0):
            raise ValueError(f"Observations.t has a duplicate time {_where(step == 0)}")
        if np.any(step < 0):
            raise ValueError(
                f"Observations.t is not sorted (strictly increasing) {_where(step < 0)}"
            )
        checks = (("q", q, q_mask), ("omega", omega, omega_mask), ("weights", weights, observed))
        for name, values, kept in checks:
            if values is None:
                continue
            bad = ~np.isfinite(values)
            bad = bad.any(axis=-1) if values.ndim > kept.ndim else bad
            if np.any(bad & kept):
                raise ValueError(
                    f"Observations.{name} has NaN or infinite values {_where(bad & kept)} "
                    f"(pass {'mask' if name == 'weights' else name + '_mask'}=False there for a "
                    "missing observation)"
                )
        if np.any((weights < 0) & observed):
            raise ValueError(
                f"Observations.weights are negative {_where((weights < 0) & observed)}"
            )
        if np.any(np.sum(np.where(observed, weights, 0), axis=0) <= 0):
            raise ValueError("Observations: a body has no unmasked observation with weight > 0")

        if q is None:
            self.q = self.q_mask = None
        else:
            identity = np.array([1, 0, 0, 0], dtype)
            norm = np.linalg.norm(np.where(q_mask[..., None], q, identity), axis=-1)
            off_unit = np.abs(norm - 1) > unit_tolerance
            if np.any(off_unit):
                raise ValueError(
                    f"Observations.q is not a unit quaternion {_where(off_unit)} (norm "
                    f"{norm[tuple(np.argwhere(off_unit)[0])]:.6g}, tolerance {unit_tolerance}); "
                    "normalise the data or raise unit_tolerance"
                )
            self.q = jnp.asarray(np.where(q_mask[..., None], q / norm[..., None], identity))
            self.q_mask = jnp.asarray(q_mask)
        if omega is None:
            self.omega = self.omega_mask = None
        else:
            self.omega = jnp.asarray(np.where(omega_mask[..., None], omega, 0))
            self.omega_mask = jnp.asarray(omega_mask)
        self.t = jnp.asarray(t)
        self.weights = jnp.asarray(np.where(observed, weights, 0))
        self.mask = jnp.asarray(observed)

    @classmethod
    def from_solution(cls, sol, *, q: bool = True, omega: bool = True, **kwargs) -> "Observations":
        """The saved states of a ``spinax.integrate`` solution as observations: ``sol.ts``,
        ``sol.ys.q`` (with ``q``) and ``sol.ys.omega`` (with ``omega``), time first by
        construction.

        Args:
            sol: a ``diffrax.Solution`` whose ``ys`` is a ``State`` (``SaveAt(ts=...)``).
            q: observe the orientation.
            omega: observe ω (``q=False, omega=True``: a gyroscope's data).
            **kwargs: ``weights``, the masks, ``unit_tolerance``, as for ``Observations``.
        """
        orientation = np.asarray(sol.ys.q)
        bodies = orientation.shape[1] if orientation.ndim == 3 else None
        w = sol.ys.omega if omega else None
        return cls(sol.ts, orientation if q else None, w, bodies=bodies, **kwargs)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one body, ``(N,)`` for a batch."""
        return self.t.shape[1:]

    @property
    def count(self) -> Float[Array, "*batch"]:
        """Number of unmasked observations per body (times where some channel is observed)."""
        return jnp.sum(self.mask, axis=0)

    @property
    def components(self) -> Float[Array, "*batch"]:
        """Number of observed scalar residuals per body: 3 per observed orientation (a
        rotation has three degrees of freedom) and 3 per observed ω."""
        masks = [m for m in (self.q_mask, self.omega_mask) if m is not None]
        return sum(3 * jnp.sum(m, axis=0) for m in masks)


def bodies_leading(data: Observations) -> Observations:
    """``data`` with the body axis first, ``(N, T, ...)``: the input of a ``vmap`` over bodies,
    whose every slice is then one body's own ``(T, ...)`` observations (the layout ``Loss``
    and ``predict`` work in); ``data`` itself for one body."""
    if not data.batch_shape:
        return data
    return jax.tree.map(lambda x: jnp.moveaxis(x, 1, 0), data)

"""Sign-invariant orientation losses, angular-velocity losses, and their residual vectors.

The error rotation between a predicted ``q̂`` and an observed ``q`` is ``δ = q̂* ⊗ q`` (the body
frame rotation taking the prediction onto the observation), ``δ = (w, v)`` with
``w = ⟨q̂, q⟩``. ``q`` and ``−q`` give ``±δ``; every quantity below uses ``s·δ`` with
``s = sign(w)`` (``+1`` at ``w = 0``), so it does not care about the sign of either quaternion.

Each loss is the squared norm of a residual vector (so Gauss-Newton and Levenberg-Marquardt can
use the residuals and the Fisher information is ``JᵀJ / σ²``):

* chordal: ``r = 2 s v``, ``|r|² = 4 (1 − ⟨q̂, q⟩²) = 4 sin²(θ/2)``;
* geodesic: ``r = θ n`` (the rotation vector of ``sδ``), ``|r|² = θ²``.

Both are ``θ n + O(θ³)``: for small errors they are the body-frame rotation-vector error, in
radians, which is what orientation noise of ``σ`` rad per axis perturbs.
"""

from typing import Literal

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import _components, quaternion
from .._shapes import check_last_axis

ORIENTATION_LOSSES = ("chordal", "geodesic")


def chordal_distance_squared(
    q: Float[ArrayLike, "*batch 4"], q_hat: Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch"]:
    """``1 − ⟨q, q̂⟩² = sin²(θ/2)`` for unit quaternions: smooth everywhere, 0 iff same rotation."""
    q = check_last_axis(q, 4, "q")
    q_hat = check_last_axis(q_hat, 4, "q_hat")
    return 1 - jnp.sum(q * q_hat, axis=-1) ** 2


def _signed_error(q, q_hat):
    delta = quaternion.multiply(quaternion.conjugate(q_hat), q)
    sign = jnp.where(delta[..., :1] < 0, -1, 1).astype(delta.dtype)
    return sign * delta


def orientation_residual(
    q: Float[ArrayLike, "*batch 4"],
    q_hat: Float[ArrayLike, "*batch 4"],
    kind: Literal["chordal", "geodesic"] = "chordal",
) -> Float[Array, "*batch 3"]:
    """Residual vector of ``q`` (observed) against ``q̂`` (predicted), in radians, body frame.

    Args:
        q, q_hat: unit quaternions ``(*batch, 4)``; either sign.
        kind: ``"chordal"`` (``r = 2 s vec(q̂* ⊗ q)``) or ``"geodesic"`` (``r = θ n``).

    Returns:
        ``r`` of shape ``(*batch, 3)``; ``|r|²`` is ``4(1 − ⟨q, q̂⟩²)`` or ``θ²``.
    """
    if kind not in ORIENTATION_LOSSES:
        raise ValueError(f"orientation loss must be one of {ORIENTATION_LOSSES}; got {kind!r}")
    delta = _signed_error(check_last_axis(q, 4, "q"), check_last_axis(q_hat, 4, "q_hat"))
    if kind == "chordal":
        return 2 * delta[..., 1:]
    return _components.stack(_components.log(_components.unstack(delta)))


def geodesic_angle_squared(
    q: Float[ArrayLike, "*batch 4"], q_hat: Float[ArrayLike, "*batch 4"]
) -> Float[Array, "*batch"]:
    """``θ²``, the squared angle of the rotation between ``q`` and ``q̂`` (``θ ∈ [0, π]``).

    Gradients are finite (zero) at ``θ = 0``; at ``θ = π`` the distance has a cusp (both signs
    of the axis are equally far).
    """
    r = orientation_residual(q, q_hat, "geodesic")
    return jnp.sum(r * r, axis=-1)


def omega_residual(
    omega: Float[ArrayLike, "*batch 3"], omega_hat: Float[ArrayLike, "*batch 3"]
) -> Float[Array, "*batch 3"]:
    """``ω^B − ω̂^B`` (observed minus predicted body-frame angular velocity)."""
    return check_last_axis(omega, 3, "omega") - check_last_axis(omega_hat, 3, "omega_hat")


class Loss(eqx.Module):
    """The fitting loss: a weighted mean of squared residuals over the observations.

    ``loss = Σ_i w_i (m^q_i |r_q,i|² + λ m^ω_i |ω_i − ω̂_i|²) / Σ_i m_i w_i``, with ``m^q``,
    ``m^ω`` the channel masks (``Observations.q_mask``, ``omega_mask``), ``m`` their union,
    ``w`` the per-observation weights (``Observations`` zeroes them where nothing is observed)
    and ``λ = omega_weight``; a channel that is not observed at all contributes no term, so
    angular-velocity data alone give the ω residual alone. For Gaussian noise of ``σ_q`` rad
    per axis on the orientation and ``σ_ω`` on ω, ``λ = (σ_q / σ_ω)²`` makes this the negative
    log-likelihood up to constants (for ω alone, ``λ = 1`` keeps the residuals in rad/s).

    Attributes:
        orientation: ``"chordal"`` or ``"geodesic"`` (``orientation_residual``).
        omega_weight: ``λ >= 0``, a concrete number (any Python, NumPy or JAX scalar).
    """

    orientation: str = eqx.field(static=True, default="chordal")
    # A Python float (a NumPy or JAX scalar is converted): static, hashable, no warning.
    omega_weight: float = eqx.field(static=True, default=1.0, converter=float)

    def __check_init__(self):
        if self.orientation not in ORIENTATION_LOSSES:
            raise ValueError(
                f"Loss.orientation must be one of {ORIENTATION_LOSSES}; got {self.orientation!r}"
            )
        if not self.omega_weight >= 0:
            raise ValueError(f"Loss.omega_weight must be >= 0; got {self.omega_weight}")

    def residuals(self, q_hat, omega_hat, data) -> Float[Array, "T k"]:
        """Weighted, masked residuals ``√(m w) r`` per observation: ``(T, 3)`` for one channel
        (orientation or ω), ``(T, 6)`` for both; ``ω̂`` is what the gyroscope should read."""
        parts = []
        if data.q is not None:
            r = orientation_residual(data.q, q_hat, self.orientation)
            parts.append(jnp.where(data.q_mask, jnp.sqrt(data.weights), 0)[..., None] * r)
        if data.omega is not None:
            r = jnp.sqrt(self.omega_weight) * omega_residual(data.omega, omega_hat)
            parts.append(jnp.where(data.omega_mask, jnp.sqrt(data.weights), 0)[..., None] * r)
        return jnp.concatenate(parts, axis=-1)

    def __call__(self, q_hat, omega_hat, data) -> Float[Array, ""]:
        """The scalar loss of predictions ``q̂ (T, 4)``, ``ω̂ (T, 3)`` against ``data``."""
        return self.reduce(self.residuals(q_hat, omega_hat, data), data)

    def reduce(self, residuals, data) -> Float[Array, ""]:
        """The scalar loss from the weighted residuals: ``Σ |r|² / Σ m w``."""
        return jnp.sum(residuals * residuals) / jnp.sum(data.weights)


def as_loss(loss) -> Loss:
    """``Loss`` from a ``Loss`` or the name of an orientation loss."""
    if isinstance(loss, Loss):
        return loss
    if isinstance(loss, str):
        return Loss(orientation=loss)
    raise ValueError(f"loss must be a spinax.fit.Loss or one of {ORIENTATION_LOSSES}; got {loss!r}")

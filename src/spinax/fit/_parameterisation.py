"""Unconstrained parameterisations of the inertia, physically valid for every parameter value.

Each parameterisation is itself an inertia model (``tensor``, ``apply``, ``solve``, ...), so a
``RigidBody`` takes it directly, and its only array field is the raw parameter vector that an
optimiser moves freely in ``R^k``. None of them uses an eigen-decomposition, whose gradient is
undefined at equal moments.

Source: P. M. Wensing, S. Kim, J.-J. E. Slotine, "Linear matrix inequalities for physically
consistent inertial parameter identification", IEEE RA-L 3(1) (2018), arXiv 1701.04395: a
body's inertia about its centre of mass is ``I = tr(Σ)·1 − Σ`` with ``Σ = ∫ x xᵀ dm ⪰ 0``; and
C. Rucker, P. M. Wensing, "Smooth parameterization of rigid-body inertia", IEEE RA-L 7(2)
(2022): the log-Cholesky factor ``Σ = L Lᵀ``. In principal axes ``I1 = s2 + s3``,
``I2 = s1 + s3``, ``I3 = s1 + s2`` with ``s_k > 0``, so ``I_i + I_j − I_k = 2 s_k > 0``:
positivity and the strict triangle inequalities hold by construction.
"""

import abc

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._math import cross
from .._shapes import check_last_axis
from ..models import (
    AbstractDiagonalInertia,
    AbstractInertia,
    InertiaTensor,
    PrincipalMoments,
    TensorInertiaComponents,
)


def _concrete_or_none(x: Array) -> np.ndarray | None:
    # A traced guess cannot raise; a bad one then gives NaN parameters instead.
    return None if isinstance(x, jax.core.Tracer) else np.asarray(x)


def _as_tensor(guess) -> Array:
    if isinstance(guess, AbstractInertia):
        return guess.tensor()
    guess = jnp.asarray(guess)
    if guess.ndim >= 2 and guess.shape[-2:] == (3, 3):
        return guess
    moments = check_last_axis(guess, 3, "inertia guess")
    return moments[..., None] * _eye_like(moments[..., None])


def _eye_like(x: Array) -> Array:
    """The 3×3 identity broadcast to ``x.shape[:-2] + (3, 3)`` (explicit: no rank promotion)."""
    return jnp.broadcast_to(jnp.eye(3, dtype=x.dtype), (*x.shape[:-2], 3, 3))


def _log_factor(factor: ArrayLike, like: Array) -> Array:
    """``log(factor)`` per body, shaped ``(*batch, 1)`` to broadcast against ``(*batch, 3)``."""
    log = jnp.log(jnp.asarray(factor, like.dtype))
    return jnp.broadcast_to(log[..., None], (*like.shape[:-1], 1))


def _as_moments(guess, name: str) -> Array:
    if isinstance(guess, AbstractInertia):
        return guess.diagonal()
    guess = jnp.asarray(guess)
    return check_last_axis(guess, 3, f"{name} guess (principal moments)")


def _require_positive(values: Array, name: str, what: str) -> None:
    concrete = _concrete_or_none(values)
    if concrete is not None and not np.all(np.isfinite(concrete) & (concrete > 0)):
        raise ValueError(f"{name}: the guess must have {what}; got {concrete}")


class AbstractInertiaParameterisation(AbstractInertia):
    """An inertia model whose one array field is an unconstrained raw parameter vector."""

    @abc.abstractmethod
    def scaled(self, factor: Float[ArrayLike, "*batch"]) -> "AbstractInertiaParameterisation":
        """The same parameterisation of ``factor · I`` (``factor > 0``, per body)."""

    @abc.abstractmethod
    def to_inertia(self) -> AbstractInertia:
        """The plain inertia model (``PrincipalMoments`` or ``InertiaTensor``) of these values."""

    def trace(self) -> Float[Array, "*batch"]:
        """``tr(I) = I1 + I2 + I3`` (invariant under a change of body axes)."""
        return jnp.trace(self.tensor(), axis1=-2, axis2=-1)


class PositiveMoments(AbstractDiagonalInertia, AbstractInertiaParameterisation):
    """Principal moments ``I_k = exp(θ_k)``: positive, triangle inequalities not enforced.

    Attributes:
        log_moments: ``θ = log I``, shape ``(*batch, 3)``. A common scale ``I → c I`` is the
            shift ``θ → θ + log c``.
    """

    log_moments: Float[Array, "*batch 3"]

    def __init__(self, log_moments: Float[ArrayLike, "*batch 3"]):
        self.log_moments = check_last_axis(log_moments, 3, "PositiveMoments.log_moments")

    @classmethod
    def from_inertia(cls, guess) -> "PositiveMoments":
        """From principal moments ``(*batch, 3)`` or a diagonal inertia model."""
        moments = _as_moments(guess, "PositiveMoments")
        _require_positive(moments, "PositiveMoments", "positive moments")
        return cls(jnp.log(moments))

    def diagonal(self) -> Float[Array, "*batch 3"]:
        return jnp.exp(self.log_moments)

    def scaled(self, factor: Float[ArrayLike, "*batch"]) -> "PositiveMoments":
        return PositiveMoments(self.log_moments + _log_factor(factor, self.log_moments))

    def to_inertia(self) -> PrincipalMoments:
        return PrincipalMoments(self.diagonal(), physical=False)


class PhysicalMoments(AbstractDiagonalInertia, AbstractInertiaParameterisation):
    """Principal moments from a positive second-moment diagonal ``s_k = exp(θ_k)``.

    ``I1 = s2 + s3``, ``I2 = s1 + s3``, ``I3 = s1 + s2``; conversely ``s_k = ½ tr(I) − I_k``, the
    second moments ``∫ x_k² dm`` of the mass distribution.

    Attributes:
        log_second_moments: ``θ = log s``, shape ``(*batch, 3)``; ``I → c I`` is
            ``θ → θ + log c``.
    """

    log_second_moments: Float[Array, "*batch 3"]

    def __init__(self, log_second_moments: Float[ArrayLike, "*batch 3"]):
        self.log_second_moments = check_last_axis(
            log_second_moments, 3, "PhysicalMoments.log_second_moments"
        )

    @classmethod
    def from_inertia(cls, guess) -> "PhysicalMoments":
        """From principal moments ``(*batch, 3)`` or a diagonal inertia model.

        Raises:
            ValueError: if the guess violates or meets a triangle inequality (a planar body,
                ``s_k = 0``, lies on the boundary that this parameterisation never reaches).
        """
        moments = _as_moments(guess, "PhysicalMoments")
        second = 0.5 * jnp.sum(moments, axis=-1, keepdims=True) - moments
        _require_positive(second, "PhysicalMoments", "strict triangle inequalities I_i + I_j > I_k")
        return cls(jnp.log(second))

    def second_moments(self) -> Float[Array, "*batch 3"]:
        """``s = (∫x²dm, ∫y²dm, ∫z²dm)`` in principal axes."""
        return jnp.exp(self.log_second_moments)

    def diagonal(self) -> Float[Array, "*batch 3"]:
        s = self.second_moments()
        return jnp.sum(s, axis=-1, keepdims=True) - s

    def scaled(self, factor: Float[ArrayLike, "*batch"]) -> "PhysicalMoments":
        return PhysicalMoments(
            self.log_second_moments + _log_factor(factor, self.log_second_moments)
        )

    def to_inertia(self) -> PrincipalMoments:
        return PrincipalMoments(self.diagonal())


def _broadcast(tensor: Array, v: Array) -> tuple[Array, Array]:
    """A tensor ``(*a, 3, 3)`` and vectors ``(*b, 3)`` broadcast to a common batch shape."""
    shape = jnp.broadcast_shapes(tensor.shape[:-2], v.shape[:-1])
    return jnp.broadcast_to(tensor, (*shape, 3, 3)), jnp.broadcast_to(v, (*shape, 3))


_ROWS, _COLS = (1, 2, 2), (0, 0, 1)  # strictly lower entries l21, l31, l32


class PhysicalTensor(AbstractInertiaParameterisation):
    """A full body-frame tensor ``I = tr(Σ)·1 − Σ`` with ``Σ = L Lᵀ`` (log-Cholesky).

    ``L`` is lower triangular with diagonal ``exp(d)`` and strictly lower part ``l``; every
    ``(d, l) ∈ R⁶`` gives a symmetric positive-definite ``Σ`` and so a physically valid ``I``
    (positive definite, strict triangle inequalities), and the map is a bijection.

    Attributes:
        log_diagonal: ``d``, shape ``(*batch, 3)``.
        lower: ``l = (l21, l31, l32)``, shape ``(*batch, 3)``. ``I → c I`` is
            ``d → d + ½ log c``, ``l → √c l``.
    """

    log_diagonal: Float[Array, "*batch 3"]
    lower: Float[Array, "*batch 3"]

    def __init__(
        self, log_diagonal: Float[ArrayLike, "*batch 3"], lower: Float[ArrayLike, "*batch 3"]
    ):
        self.log_diagonal = check_last_axis(log_diagonal, 3, "PhysicalTensor.log_diagonal")
        self.lower = check_last_axis(lower, 3, "PhysicalTensor.lower")

    @classmethod
    def from_inertia(cls, guess) -> "PhysicalTensor":
        """From a tensor ``(*batch, 3, 3)``, principal moments ``(*batch, 3)`` or any inertia model.

        The Cholesky factor of ``Σ = ½ tr(I)·1 − I`` is taken here, once, outside any loss.

        Raises:
            ValueError: if ``Σ`` is not positive definite (triangle inequality violated or met).
        """
        tensor = _as_tensor(guess)
        half_trace = 0.5 * jnp.trace(tensor, axis1=-2, axis2=-1)[..., None, None]
        sigma = half_trace * _eye_like(tensor) - tensor
        factor = jnp.linalg.cholesky(sigma)
        _require_positive(
            jnp.diagonal(factor, axis1=-2, axis2=-1),
            "PhysicalTensor",
            "a positive-definite second moment ½ tr(I)·1 − I (strict triangle inequalities)",
        )
        return cls(jnp.log(jnp.diagonal(factor, axis1=-2, axis2=-1)), factor[..., _ROWS, _COLS])

    def cholesky_factor(self) -> Float[Array, "*batch 3 3"]:
        """``L`` with ``Σ = L Lᵀ``."""
        diag = jnp.exp(self.log_diagonal)
        zero = jnp.zeros_like(diag[..., 0])
        l21, l31, l32 = self.lower[..., 0], self.lower[..., 1], self.lower[..., 2]
        rows = [
            [diag[..., 0], zero, zero],
            [l21, diag[..., 1], zero],
            [l31, l32, diag[..., 2]],
        ]
        return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)

    def second_moment(self) -> Float[Array, "*batch 3 3"]:
        """``Σ = L Lᵀ = ∫ x xᵀ dm`` in body components."""
        factor = self.cholesky_factor()
        return jnp.sum(factor[..., :, None, :] * factor[..., None, :, :], axis=-1)

    def tensor(self) -> Float[Array, "*batch 3 3"]:
        sigma = self.second_moment()
        trace = jnp.trace(sigma, axis1=-2, axis2=-1)
        return trace[..., None, None] * _eye_like(sigma) - sigma

    def apply(self, omega: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        tensor, omega = _broadcast(self.tensor(), check_last_axis(omega, 3, "omega"))
        return jnp.sum(tensor * omega[..., None, :], axis=-1)

    def solve(self, L: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        """``I⁻¹ L = adj(I) L / det(I)``; the rows of ``adj(I)`` of a symmetric ``I`` with
        columns ``c1, c2, c3`` are ``c2 × c3``, ``c3 × c1``, ``c1 × c2``. ``det I > 0`` always."""
        tensor, L = _broadcast(self.tensor(), check_last_axis(L, 3, "L"))
        c1, c2, c3 = tensor[..., :, 0], tensor[..., :, 1], tensor[..., :, 2]
        a1, a2, a3 = cross(c2, c3), cross(c3, c1), cross(c1, c2)
        det = jnp.sum(c1 * a1, axis=-1)
        adj_L = jnp.stack([jnp.sum(a * L, axis=-1) for a in (a1, a2, a3)], axis=-1)
        return adj_L / det[..., None]

    def components(self) -> TensorInertiaComponents:
        return TensorInertiaComponents(self.tensor())

    def diagonal(self) -> Float[Array, "*batch 3"]:
        raise ValueError(
            "PhysicalTensor.diagonal(): the body frame of a full tensor need not be principal; "
            "use principal() or tensor()"
        )

    def principal(self) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch 4"]]:
        """Delegates to ``InertiaTensor.principal`` (an eigen-decomposition: not for losses)."""
        return self.to_inertia().principal()

    def scaled(self, factor: Float[ArrayLike, "*batch"]) -> "PhysicalTensor":
        log_factor = _log_factor(factor, self.log_diagonal)
        return PhysicalTensor(
            self.log_diagonal + 0.5 * log_factor, self.lower * jnp.exp(0.5 * log_factor)
        )

    def to_inertia(self) -> InertiaTensor:
        return InertiaTensor(self.tensor())


def parameterised(inertia: AbstractInertia) -> AbstractInertiaParameterisation:
    """The parameterisation a fit moves in place of a plain inertia model.

    An optimiser that moved a ``PrincipalMoments``' moments directly could leave the valid set
    (negative moments, a broken triangle inequality); moving raw parameters cannot. So
    ``PrincipalMoments`` becomes ``PhysicalMoments`` (``physical=True``, the default) or
    ``PositiveMoments`` (``physical=False``), and a physical ``InertiaTensor`` becomes
    ``PhysicalTensor``, each at the same values. A parameterisation is returned unchanged.

    Raises:
        ValueError: for inertia models with no parameterisation of their own kind
            (``Sphere``, ``SymmetricTop``, a non-physical ``InertiaTensor``), or a physical
            one on the triangle-inequality boundary (a planar body), which the
            parameterisations never reach.
    """
    if isinstance(inertia, AbstractInertiaParameterisation):
        return inertia
    if isinstance(inertia, PrincipalMoments):
        kind = PhysicalMoments if inertia.physical else PositiveMoments
        return kind.from_inertia(inertia)
    if isinstance(inertia, InertiaTensor) and inertia.physical:
        return PhysicalTensor.from_inertia(inertia)
    raise ValueError(
        f"Model.inertia: a fitted {type(inertia).__name__} has no parameterisation that keeps "
        "it valid; pass PositiveMoments, PhysicalMoments or PhysicalTensor.from_inertia(guess), "
        "or fit_inertia=False"
    )

"""Inertia models in the body frame: sphere, symmetric top, principal moments, full tensor.

Each model holds its parameters as arrays with optional leading batch axes (a batch of N bodies
is one model whose arrays have leading axis N) and gives the tensor ``I``, the product ``I ω``
and the solve ``I⁻¹ L`` without forming an inverse.
"""

import abc

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import quaternion
from .._components import stack, unstack
from .._shapes import as_inexact, check_last_axis
from .._validation import FINITE, POSITIVE, TRIANGLE, slack, validated
from ._inertia_components import (
    AbstractInertiaComponents,
    DiagonalInertiaComponents,
    TensorInertiaComponents,
    cholesky,
    cholesky_solve,
    principal_axes,
    tensor_apply,
)


class AbstractInertia(eqx.Module):
    """An inertia tensor ``I`` written in the body frame (kg m², or any consistent unit)."""

    @abc.abstractmethod
    def tensor(self) -> Float[Array, "*batch 3 3"]:
        """The tensor ``I`` as a symmetric 3×3 matrix in body components."""

    @abc.abstractmethod
    def apply(self, omega: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        """Angular momentum in the body frame, ``L^B = I ω^B``."""

    @abc.abstractmethod
    def solve(self, L: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        """``I⁻¹ L`` (e.g. ``ω^B`` from ``L^B``), by a solve rather than an inverse."""

    @abc.abstractmethod
    def diagonal(self) -> Float[Array, "*batch 3"]:
        """The principal moments ``(I1, I2, I3)`` when the body frame is principal."""

    @abc.abstractmethod
    def principal(self) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch 4"]]:
        """Principal moments and ``q_bp``, the rotation taking principal to body components."""

    @abc.abstractmethod
    def components(self) -> AbstractInertiaComponents:
        """The model on body-frame components, with its loop invariants (computed here, once)."""


class AbstractDiagonalInertia(AbstractInertia):
    """An inertia whose body frame is principal: ``I = diag(I1, I2, I3)``."""

    def tensor(self) -> Float[Array, "*batch 3 3"]:
        moments = self.diagonal()
        eye = jnp.broadcast_to(jnp.eye(3, dtype=moments.dtype), (*moments.shape, 3))
        return moments[..., None] * eye

    def apply(self, omega: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        moments, omega = jnp.broadcast_arrays(self.diagonal(), check_last_axis(omega, 3, "omega"))
        return moments * omega

    def solve(self, L: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        moments, L = jnp.broadcast_arrays(self.diagonal(), check_last_axis(L, 3, "L"))
        return L / moments

    def principal(self) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch 4"]]:
        moments = self.diagonal()
        return moments, quaternion.identity(moments.shape[:-1], moments.dtype)

    def components(self) -> DiagonalInertiaComponents:
        return DiagonalInertiaComponents(unstack(self.diagonal()))


class Sphere(AbstractDiagonalInertia):
    """Isotropic inertia ``I = I0 · 1`` (a sphere, a cube, any body with three equal moments).

    Attributes:
        moment: ``I0 > 0``, shape ``(*batch,)``.
    """

    moment: Float[Array, "*batch"]

    def __init__(self, moment: Float[ArrayLike, "*batch"]):
        self.moment = validated("Sphere", as_inexact(moment), [FINITE, POSITIVE])

    def diagonal(self) -> Float[Array, "*batch 3"]:
        return jnp.broadcast_to(self.moment[..., None], (*self.moment.shape, 3))


class SymmetricTop(AbstractDiagonalInertia):
    """Axisymmetric inertia ``diag(I⊥, I⊥, I∥)``: body axis 3 is the symmetry axis.

    Attributes:
        transverse: ``I⊥ = I1 = I2 > 0``, shape ``(*batch,)``.
        axial: ``I∥ = I3 > 0`` with ``I∥ <= 2 I⊥`` (the triangle inequality), shape ``(*batch,)``.
    """

    transverse: Float[Array, "*batch"]
    axial: Float[Array, "*batch"]

    def __init__(self, transverse: Float[ArrayLike, "*batch"], axial: Float[ArrayLike, "*batch"]):
        transverse, axial = jnp.broadcast_arrays(as_inexact(transverse), as_inexact(axial))
        moments = jnp.stack([transverse, transverse, axial], axis=-1)
        moments = validated("SymmetricTop", moments, [FINITE, POSITIVE, TRIANGLE], core=1)
        self.transverse = moments[..., 0]
        self.axial = moments[..., 2]

    def diagonal(self) -> Float[Array, "*batch 3"]:
        return jnp.stack([self.transverse, self.transverse, self.axial], axis=-1)


class PrincipalMoments(AbstractDiagonalInertia):
    """Diagonal inertia ``diag(I1, I2, I3)`` in a principal body frame.

    Attributes:
        moments: ``(I1, I2, I3)``, each > 0, shape ``(*batch, 3)``.
        physical: when True (default) the triangle inequalities ``I1 + I2 >= I3`` (and
            permutations, to 64 ulps) must hold, as for every real mass distribution.
            ``physical=False`` admits the mathematical test problems that violate them,
            e.g. ``(2, 1, 2/3)`` of Hairer, Lubich & Wanner, *Geometric Numerical
            Integration* (2006), §IV.1.
    """

    moments: Float[Array, "*batch 3"]
    physical: bool = eqx.field(static=True)

    def __init__(self, moments: Float[ArrayLike, "*batch 3"], physical: bool = True):
        moments = check_last_axis(moments, 3, "PrincipalMoments.moments")
        conditions = [FINITE, POSITIVE, TRIANGLE] if physical else [FINITE, POSITIVE]
        self.moments = validated("PrincipalMoments", moments, conditions, core=1)
        self.physical = physical

    def diagonal(self) -> Float[Array, "*batch 3"]:
        return self.moments


def _symmetric(xp, matrix):
    scale = xp.max(xp.abs(matrix), axis=(-2, -1), keepdims=True)
    return xp.abs(matrix - xp.swapaxes(matrix, -1, -2)) <= slack(matrix) * scale


def _positive_definite(xp, matrix):
    return xp.linalg.eigvalsh(matrix)[..., 0] > 0


def _tensor_triangle(xp, matrix):
    # Eigenvalues λ of I satisfy λ_i + λ_j >= λ_k iff the second-moment matrix
    # J = ½ tr(I) 1 − I = ∫ x xᵀ dm is positive semidefinite.
    trace = xp.trace(matrix, axis1=-2, axis2=-1)
    second_moment_min = trace / 2 - xp.linalg.eigvalsh(matrix)[..., -1]
    return second_moment_min >= -slack(matrix) * trace


class InertiaTensor(AbstractInertia):
    """A full symmetric positive-definite inertia tensor, for a body frame that is not principal.

    Attributes:
        matrix: ``I`` in body components, shape ``(*batch, 3, 3)``; symmetric to 64 ulps of its
            largest entry, positive definite and (when ``physical``) with eigenvalues obeying
            the triangle inequalities.
        physical: see ``PrincipalMoments``.
    """

    matrix: Float[Array, "*batch 3 3"]
    physical: bool = eqx.field(static=True)

    def __init__(self, matrix: Float[ArrayLike, "*batch 3 3"], physical: bool = True):
        matrix = as_inexact(matrix)
        if matrix.ndim < 2 or matrix.shape[-2:] != (3, 3):
            raise ValueError(
                f"InertiaTensor.matrix must have shape (..., 3, 3); got {matrix.shape}"
            )
        conditions = [
            FINITE,
            ("symmetry (I = Iᵀ)", _symmetric),
            ("positive definiteness", _positive_definite),
        ]
        if physical:
            conditions.append(
                ("the triangle inequality I1 + I2 >= I3 (and permutations)", _tensor_triangle)
            )
        self.matrix = validated("InertiaTensor", matrix, conditions, core=2)
        self.physical = physical

    def tensor(self) -> Float[Array, "*batch 3 3"]:
        return self.matrix

    def components(self) -> TensorInertiaComponents:
        return TensorInertiaComponents(self.matrix)

    def apply(self, omega: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        entries, _ = cholesky(self.matrix)
        return self._on_components(tensor_apply, entries, check_last_axis(omega, 3, "omega"))

    def solve(self, L: Float[ArrayLike, "*batch 3"]) -> Float[Array, "*batch 3"]:
        """``I⁻¹ L`` by an unrolled 3×3 Cholesky factorisation ``I = C Cᵀ`` and two triangular
        solves (``TensorInertiaComponents``): elementwise over the batch, so it vectorises,
        and differentiable."""
        _, factor = cholesky(self.matrix)
        return self._on_components(cholesky_solve, factor, check_last_axis(L, 3, "L"))

    def _on_components(self, formula, parameters: tuple, x: Array) -> Array:
        """``formula`` of ``TensorInertiaComponents`` on arrays (no eigen-decomposition)."""
        shape = jnp.broadcast_shapes(self.matrix.shape[:-2], x.shape[:-1])
        return stack(formula(parameters, unstack(jnp.broadcast_to(x, (*shape, 3)))))

    def diagonal(self) -> Float[Array, "*batch 3"]:
        raise ValueError(
            "InertiaTensor.diagonal(): the body frame of a full tensor need not be principal; "
            "use principal() for the moments and the principal-to-body rotation"
        )

    def principal(self) -> tuple[Float[Array, "*batch 3"], Float[Array, "*batch 4"]]:
        """Eigen-decomposition ``I = V diag(λ) Vᵀ`` (``jnp.linalg.eigh``, λ ascending).

        ``V`` is made right-handed (det +1) and returned as ``q_bp``: principal-frame
        components to body-frame components, ``v^B = V v^P`` (``principal_axes``, which
        ``components()`` holds too). Gradients through this are undefined where two moments
        are equal (the eigenvectors are not unique there).
        """
        return principal_axes(self.matrix)

"""``Rotation``: scipy.spatial.transform's interface over spinax's quaternion algebra."""

import math
import warnings
from collections.abc import Iterable, Iterator

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .. import euler, quaternion
from .. import matrix as _matrix
from .._shapes import as_inexact, check_last_axis


class Rotation(eqx.Module):
    """Rotations in 3 dimensions, any batch shape, with ``scipy.spatial.transform.Rotation``'s
    interface (scipy 1.17) and spinax's numbers.

    A scipy user switches by changing the import. A ``Rotation`` is a pytree whose one leaf is
    :attr:`quaternion`, ``(*shape, 4)`` **scalar first** (spinax's convention), so it passes
    through ``jax.jit``, ``jax.vmap`` and ``jax.grad``; every method calls spinax's functions
    (:mod:`spinax.quaternion`, :mod:`spinax.matrix`, :mod:`spinax.euler`). The rotation is
    active and takes B components to A (body to global): ``r.apply(v^B) = v^G``.

    Quaternions going in and out follow **scipy's default, scalar last** ``(x, y, z, w)``, for
    drop-in compatibility: ``from_quat(q)``, ``as_quat()`` and the constructor take
    ``scalar_first=True`` for ``(w, x, y, z)``.

    Differences from scipy: random streams (:meth:`random` takes a JAX key or a seed); no
    gimbal-lock warning (``as_euler`` works under ``jit``; spinax's lock band is 64 ulp, see
    :func:`spinax.euler.from_quaternion`); no in-place ``__setitem__`` (arrays are immutable);
    ``reduce`` returns batch-shaped indices. Bad values raise scipy's ``ValueError`` when
    concrete and give NaN under ``jit``.
    """

    quaternion: Float[Array, "*shape 4"]
    """Unit quaternions, scalar first ``(w, x, y, z)``, as given up to normalisation (the sign
    is kept, as scipy keeps it)."""

    def __init__(
        self,
        quat: Float[ArrayLike, "*shape 4"],
        normalize: bool = True,
        copy: bool = True,
        scalar_first: bool = False,
    ):
        """Rotations from quaternions, scalar last unless ``scalar_first`` (as scipy's).

        ``copy`` is accepted for scipy's signature (JAX arrays are immutable).
        """
        del copy
        q = check_last_axis(quat, 4, "quat")
        q = q if scalar_first else quaternion.from_xyzw(q)
        self.quaternion = quaternion.normalize(q) if normalize else q

    # Construction -------------------------------------------------------------------------

    @staticmethod
    def from_quat(quat: Float[ArrayLike, "*shape 4"], *, scalar_first: bool = False) -> "Rotation":
        """From quaternions, normalised; scalar last ``(x, y, z, w)`` unless ``scalar_first``.

        A zero quaternion is a ``ValueError``.
        """
        return Rotation(quat, scalar_first=scalar_first)

    @staticmethod
    def from_matrix(
        matrix: Float[ArrayLike, "*shape 3 3"], *, assume_valid: bool = False
    ) -> "Rotation":
        """From rotation matrices; not-quite-orthogonal ones are first replaced by the nearest
        rotation (:func:`spinax.matrix.orthonormalize`) unless ``assume_valid``. A determinant
        <= 0 is a ``ValueError``."""
        R = matrix if assume_valid else _matrix.orthonormalize(matrix)
        return _of(quaternion.from_matrix(R))

    @staticmethod
    def from_rotvec(rotvec: Float[ArrayLike, "*shape 3"], degrees: bool = False) -> "Rotation":
        """From rotation vectors ``θ n`` (radians, or degrees if ``degrees``)."""
        return _of(quaternion.from_rotvec(_radians(check_last_axis(rotvec, 3, "rotvec"), degrees)))

    @staticmethod
    def from_mrp(mrp: Float[ArrayLike, "*shape 3"]) -> "Rotation":
        """From modified Rodrigues parameters ``n tan(θ/4)``."""
        return _of(quaternion.from_mrp(mrp))

    @staticmethod
    def from_euler(
        seq: str, angles: Float[ArrayLike, "*shape n"], degrees: bool = False
    ) -> "Rotation":
        """From Euler angles about 1 to 3 axes: ``"XYZ"`` intrinsic, ``"xyz"`` extrinsic.

        Three axes use :func:`spinax.euler.to_quaternion` (which also takes the lecture's
        ``"1-2-3"``); one or two, Davenport angles about the coordinate axes. ``angles`` is
        ``(*shape, number of axes)``, or a scalar for one axis.
        """
        short = isinstance(seq, str) and len(seq) < 3  # else parsed by spinax.euler
        count = len(seq) if short else 3
        angles = _radians(as_inexact(angles), degrees)
        angles = angles[None] if angles.ndim == 0 else angles
        if angles.shape[-1] != count:
            raise ValueError(
                f"angles must have {count} entries on the last axis for {seq!r}; "
                f"got shape {angles.shape}"
            )
        if not short:
            return _of(euler.to_quaternion(angles, seq))
        if not (seq.isupper() or seq.islower()) or any(a not in "xyz" for a in seq.lower()):
            raise ValueError(
                f"seq must be axes 'xyz' (extrinsic) or 'XYZ' (intrinsic); got {seq!r}"
            )
        if len(seq) == 2 and seq[0] == seq[1]:
            raise ValueError(f"seq {seq!r} repeats an axis: consecutive axes must differ")
        axes = np.eye(3)[["xyz".index(a) for a in seq.lower()]]
        return _of(euler.from_davenport(axes, "e" if seq.islower() else "i", angles))

    @staticmethod
    def from_davenport(
        axes: Float[ArrayLike, "n 3"],
        order: str,
        angles: Float[ArrayLike, "*shape n"],
        degrees: bool = False,
    ) -> "Rotation":
        """From angles about 1 to 3 arbitrary axes, consecutive ones perpendicular (``order``
        ``"e"`` extrinsic or ``"i"`` intrinsic); see :func:`spinax.euler.from_davenport`."""
        return _of(euler.from_davenport(axes, order, _radians(as_inexact(angles), degrees)))

    @staticmethod
    def identity(
        num: int | None = None, *, shape: int | tuple[int, ...] | None = None
    ) -> "Rotation":
        """The identity: single, ``num`` of them, or of batch ``shape``."""
        return _of(quaternion.identity(_shape(num, shape)))

    @staticmethod
    def random(
        num: int | None = None, rng=None, *, shape: int | tuple[int, ...] | None = None
    ) -> "Rotation":
        """Rotations uniform on SO(3) (Haar measure); :func:`spinax.quaternion.random`.

        ``rng`` is a JAX PRNG key, an int seed, a ``numpy.random.Generator`` (one seed is drawn
        from it) or ``None`` (fresh entropy). The stream differs from scipy's.
        """
        if rng is None or isinstance(rng, np.random.Generator):
            rng = np.random.default_rng(rng).integers(2**63)
        key = jax.random.key(rng) if isinstance(rng, int | np.integer) else rng
        return _of(quaternion.random(key, _shape(num, shape)))

    @staticmethod
    def concatenate(rotations: "Rotation | Iterable[Rotation]") -> "Rotation":
        """One ``Rotation`` of the given ones along the first axis (single ones count as 1)."""
        if isinstance(rotations, Rotation):
            return rotations
        rotations = list(rotations)
        if not all(isinstance(r, Rotation) for r in rotations):
            raise TypeError("input must contain Rotation objects only")
        return _of(jnp.concatenate([jnp.atleast_2d(r.quaternion) for r in rotations]))

    @staticmethod
    def align_vectors(
        a: Float[ArrayLike, "n 3"],
        b: Float[ArrayLike, "n 3"],
        weights: Float[ArrayLike, " n"] | None = None,
        return_sensitivity: bool = False,
    ):
        """The rotation best aligning ``b`` (frame B) to ``a`` (frame A), and its ``rssd``.

        Wahba's problem by :func:`spinax.quaternion.align_vectors`; one infinite weight marks
        a primary pair aligned exactly. Returns ``(rotation, rssd)``, or with
        ``return_sensitivity`` also the ``(3, 3)`` sensitivity matrix (a ``ValueError`` for a
        single pair or an infinite weight, as scipy).
        """
        q, rssd, sensitivity = quaternion.align_vectors(a, b, weights)
        if return_sensitivity:
            n = 1 if jnp.ndim(a) == 1 else jnp.shape(a)[0]
            w = jnp.asarray(weights) if weights is not None else jnp.ones(n)
            if n == 1 or (not isinstance(w, jax.core.Tracer) and bool(jnp.any(jnp.isinf(w)))):
                raise ValueError(
                    "Cannot return sensitivity matrix with an infinite weight or one vector pair"
                )
            return _of(q), rssd, sensitivity
        return _of(q), rssd

    # Conversion ---------------------------------------------------------------------------

    def as_quat(
        self, canonical: bool = False, *, scalar_first: bool = False
    ) -> Float[Array, "*shape 4"]:
        """Unit quaternions, scalar last unless ``scalar_first``; ``canonical``: ``w >= 0``."""
        q = quaternion.canonicalize(self.quaternion) if canonical else self.quaternion
        return q if scalar_first else quaternion.to_xyzw(q)

    def as_matrix(self) -> Float[Array, "*shape 3 3"]:
        """Rotation matrices ``R`` with ``R v^B = v^G``."""
        return quaternion.to_matrix(self.quaternion)

    def as_rotvec(self, degrees: bool = False) -> Float[Array, "*shape 3"]:
        """Rotation vectors ``θ n``, ``θ ∈ [0, π]``, in radians (or degrees)."""
        rotvec = quaternion.to_rotvec(self.quaternion)
        return jnp.rad2deg(rotvec) if degrees else rotvec

    def as_mrp(self) -> Float[Array, "*shape 3"]:
        """Modified Rodrigues parameters of the shortest rotation, ``|p| <= 1``."""
        return quaternion.to_mrp(self.quaternion)

    def as_euler(
        self, seq: str, degrees: bool = False, *, suppress_warnings: bool = False
    ) -> Float[Array, "*shape 3"]:
        """Euler angles of a 3-axis sequence (scipy's ranges); :func:`spinax.euler.from_quaternion`.

        ``suppress_warnings`` is accepted for scipy's signature: spinax never warns.
        """
        del suppress_warnings
        angles = euler.from_quaternion(self.quaternion, seq)
        return jnp.rad2deg(angles) if degrees else angles

    def as_davenport(
        self,
        axes: Float[ArrayLike, "3 3"],
        order: str,
        degrees: bool = False,
        *,
        suppress_warnings: bool = False,
    ) -> Float[Array, "*shape 3"]:
        """Davenport angles about three axes; :func:`spinax.euler.to_davenport` (no warnings)."""
        del suppress_warnings
        angles = euler.to_davenport(self.quaternion, axes, order)
        return jnp.rad2deg(angles) if degrees else angles

    # Algebra ------------------------------------------------------------------------------

    def apply(
        self, vectors: Float[ArrayLike, "*shape 3"], inverse: bool = False
    ) -> Float[Array, "*shape 3"]:
        """Rotate vectors, ``v^G = R v^B`` (``inverse``: ``v^B = Rᵀ v^G``), broadcasting."""
        q = quaternion.conjugate(self.quaternion) if inverse else self.quaternion
        return quaternion.rotate(q, vectors)

    def __mul__(self, other: "Rotation") -> "Rotation":
        """Composition ``self * other``: apply ``other`` first (the Hamilton product)."""
        if not isinstance(other, Rotation):
            return NotImplemented
        return _of(quaternion.multiply(self.quaternion, other.quaternion))

    def __pow__(self, n: float | ArrayLike, modulus: None = None) -> "Rotation":
        """``n``-fold composition, fractional or negative: ``exp(n log q)``, exact for 0, ±1."""
        if modulus is not None:
            raise NotImplementedError("modulus not supported")
        n = jnp.asarray(n)
        if n.shape == (1,):
            n = n[0]
        elif n.ndim != 0:
            raise ValueError("Array exponent must be a scalar")
        q = self.quaternion
        power = quaternion.from_rotvec(as_inexact(n).astype(q.dtype) * quaternion.to_rotvec(q))
        power = jnp.where(n == 0, quaternion.identity(dtype=q.dtype), power)
        power = jnp.where(n == -1, quaternion.conjugate(q), power)
        return _of(jnp.where(n == 1, q, power))

    def inv(self) -> "Rotation":
        """The inverse rotations (conjugate quaternions)."""
        return _of(quaternion.conjugate(self.quaternion))

    def magnitude(self) -> Float[Array, "*shape"]:
        """Rotation angles ``θ ∈ [0, π]``."""
        return quaternion.to_axis_angle(self.quaternion)[1]

    def approx_equal(
        self, other: "Rotation", atol: float | None = None, degrees: bool = False
    ) -> Array:
        """Whether the angle between ``self`` and ``other`` is below ``atol`` (default 1e-8 rad)."""
        if atol is None:
            if degrees:
                warnings.warn(
                    "atol must be set to use the degrees flag, defaulting to 1e-8 radians.",
                    stacklevel=2,
                )
            atol = 1e-8
        elif degrees:
            atol = math.radians(atol)
        try:
            jnp.broadcast_shapes(self.shape, other.shape)
        except ValueError:
            raise ValueError(
                f"rotations of shapes {self.shape} and {other.shape} do not broadcast"
            ) from None
        return quaternion.angle_between(self.quaternion, other.quaternion) < atol

    def mean(
        self,
        weights: Float[ArrayLike, "*shape"] | None = None,
        axis: int | tuple[int, ...] | None = None,
    ) -> "Rotation":
        """Chordal L2 mean over the batch ``axis`` (all by default); Markley's eigenvector method,
        :func:`spinax.quaternion.mean`."""
        return _of(quaternion.mean(self.quaternion, weights, axis))

    def reduce(
        self,
        left: "Rotation | None" = None,
        right: "Rotation | None" = None,
        return_indices: bool = False,
    ):
        """``q = l * p * r`` of the smallest angle over ``l`` in ``left``, ``r`` in ``right``.

        ``left`` and ``right`` are 1-D sets (e.g. symmetry groups); the indices returned with
        ``return_indices`` have this rotation's batch shape (``None`` for a missing set).
        """
        if left is None and right is None:
            return (self, None, None) if return_indices else self
        p = self.quaternion[..., None, None, :]
        ls = (left or Rotation.identity(1)).quaternion.reshape(-1, 4)
        rs = (right or Rotation.identity(1)).quaternion.reshape(-1, 4)
        candidates = quaternion.multiply(quaternion.multiply(ls[:, None, :], p), rs[None, :, :])
        best = jnp.argmax(jnp.abs(candidates[..., 0]).reshape(*self.shape, -1), axis=-1)
        left_best, right_best = best // rs.shape[0], best % rs.shape[0]
        reduced = quaternion.multiply(
            quaternion.multiply(ls[left_best], self.quaternion), rs[right_best]
        )
        if not return_indices:
            return _of(reduced)
        return (
            _of(reduced),
            (left_best if left is not None else None),
            (right_best if right is not None else None),
        )

    # Container ----------------------------------------------------------------------------

    @property
    def single(self) -> bool:
        """Whether this holds one rotation (batch shape ``()``)."""
        return self.quaternion.ndim == 1

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape."""
        return self.quaternion.shape[:-1]

    def __len__(self) -> int:
        if self.single:
            raise TypeError("Single rotation has no len().")
        return self.quaternion.shape[0]

    def __bool__(self) -> bool:
        return True

    def __getitem__(self, indexer) -> "Rotation":
        """Index the first batch axis, as a 1-D array is indexed (scipy's rule)."""
        if self.single:
            raise TypeError("Single rotation is not subscriptable.")
        if isinstance(indexer, tuple | list):
            indexer = jnp.asarray(indexer)
        return _of(self.quaternion[indexer, ...])

    def __iter__(self) -> Iterator["Rotation"]:
        if self.single:
            raise TypeError("Single rotation is not iterable.")
        return (self[i] for i in range(len(self)))


def _of(q: Float[Array, "*shape 4"]) -> Rotation:
    """A ``Rotation`` holding the scalar-first unit quaternions ``q`` as they are."""
    return Rotation(q, normalize=False, scalar_first=True)


def _radians(angles: Array, degrees: bool) -> Array:
    return jnp.deg2rad(angles) if degrees else angles


def _shape(num: int | None, shape: int | tuple[int, ...] | None) -> tuple[int, ...]:
    """scipy's batch shape from ``num`` or ``shape`` (not both)."""
    if num is not None and shape is not None:
        raise ValueError("Only one of `num` or `shape` can be specified.")
    if shape is not None:
        return (shape,) if isinstance(shape, int) else tuple(shape)
    return () if num is None else (num,)

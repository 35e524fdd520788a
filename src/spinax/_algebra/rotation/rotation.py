"""``Rotation``: scipy.spatial.transform's interface over spinax's quaternion algebra."""

import math
import operator
import warnings
from collections.abc import Iterable, Iterator

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..._shapes import as_inexact, check_last_axis, check_square, reject
from ..base import quaternion
from ..conversions import matrix as _matrix
from ..conversions import quaternion_matrix
from ..conversions.euler import conversions as _euler
from ..conversions.euler import davenport as _davenport
from ..derived.align_vectors import align_vectors
from ..derived.mean import mean
from . import _unit


class Rotation(eqx.Module):
    """Rotations in 3 dimensions, any batch shape, with ``scipy.spatial.transform.Rotation``'s
    interface (scipy 1.17) and spinax's numbers.

    A scipy user switches by changing the import. A ``Rotation`` is a pytree whose one leaf is
    :attr:`quaternion`, ``(*shape, 4)`` **scalar first** (spinax's convention), so it passes
    through ``jax.jit``, ``jax.vmap`` and ``jax.grad``; every method calls spinax's functions
    (:mod:`spinax.quaternion`, :mod:`spinax.matrix`, :mod:`spinax.euler`), or on the hot paths
    their component-wise forms for unit quaternions (``_algebra/rotation/_unit.py``). The
    rotation is active and takes B components to A (body to global): ``r.apply(v^B) = v^G``.

    Quaternions going in and out follow **scipy's default, scalar last** ``(x, y, z, w)``, for
    drop-in compatibility: ``from_quat(q)``, ``as_quat()`` and the constructor take
    ``scalar_first=True`` for ``(w, x, y, z)``.

    As scipy's on the JAX backend (``SCIPY_ARRAY_API=1``): the same results and exception
    types (``tests/test_rotation_scipy_parity.py`` runs both side by side), including
    ``r[i] = other`` (in place, as scipy; the one mutation), scipy's ``repr``,
    ``random(rng=seed or Generator)`` and ``random(random_state=...)`` drawing scipy's own
    rotations, and renormalised products. Bad input follows scipy's NumPy backend when
    concrete (a zero or non-finite quaternion, a non-finite rotation vector, matrix, MRP or
    angle, a NaN ``Slerp`` time: ``ValueError`` naming the argument and batch index; an integer
    index out of range: ``IndexError``) and its JAX backend under ``jit`` (NaN in that element
    only). An out-of-range index under ``jit`` gives a NaN rotation, where scipy-jax clamps
    to the nearest end. Differences: a JAX key as ``rng`` draws spinax's stream; no
    gimbal-lock warning (``as_euler`` works under ``jit``; spinax's lock band is 64 ulp, see
    :func:`spinax.euler.from_quaternion`); ``reduce`` returns batch-shaped indices.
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
        if normalize:
            self.quaternion = _unit.normalized(_usable(q), scalar_first)
        else:
            self.quaternion = q if scalar_first else quaternion.from_xyzw(q)

    # Construction -------------------------------------------------------------------------

    @staticmethod
    def from_quat(quat: Float[ArrayLike, "*shape 4"], *, scalar_first: bool = False) -> "Rotation":
        """From quaternions, normalised; scalar last ``(x, y, z, w)`` unless ``scalar_first``.

        A zero or non-finite quaternion is a ``ValueError`` when concrete (scipy's NumPy
        backend raises for both), NaN in that element under ``jit`` (as scipy's JAX backend).
        """
        return Rotation(quat, scalar_first=scalar_first)

    @staticmethod
    def from_matrix(
        matrix: Float[ArrayLike, "*shape 3 3"], *, assume_valid: bool = False
    ) -> "Rotation":
        """From rotation matrices; not-quite-orthogonal ones are first replaced by the nearest
        rotation (:func:`spinax.matrix.orthonormalize`) unless ``assume_valid``. A determinant
        <= 0 is a ``ValueError``. The quaternion's sign is scipy's (see ``_unit.scipy_sign``)."""
        matrix = _finite(check_square(matrix, 3, "matrix"), 2, "matrix")
        R = matrix if assume_valid else _matrix.orthonormalize(matrix)
        diagonal = (R[..., 0, 0], R[..., 1, 1], R[..., 2, 2])
        return _of(_unit.scipy_sign(quaternion_matrix.from_matrix(R), (*diagonal, sum(diagonal))))

    @staticmethod
    def from_rotvec(rotvec: Float[ArrayLike, "*shape 3"], degrees: bool = False) -> "Rotation":
        """From rotation vectors ``θ n`` (radians, or degrees if ``degrees``)."""
        rotvec = _finite(check_last_axis(rotvec, 3, "rotvec"), 1, "rotvec")
        return _of(quaternion.from_rotvec(_radians(rotvec, degrees)))

    @staticmethod
    def from_mrp(mrp: Float[ArrayLike, "*shape 3"]) -> "Rotation":
        """From modified Rodrigues parameters ``n tan(θ/4)``."""
        return _of(_unit.of_mrp(_finite(check_last_axis(mrp, 3, "mrp"), 1, "mrp")))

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
        angles = _finite(angles, 1, "angles")
        if angles.shape[-1] != count:
            raise ValueError(
                f"angles must have {count} entries on the last axis for {seq!r}; "
                f"got shape {angles.shape}"
            )
        if not short:
            return _of(_unit.of_euler(angles, seq))
        if not (seq.isupper() or seq.islower()) or any(a not in "xyz" for a in seq.lower()):
            raise ValueError(
                f"seq must be axes 'xyz' (extrinsic) or 'XYZ' (intrinsic); got {seq!r}"
            )
        if len(seq) == 2 and seq[0] == seq[1]:
            raise ValueError(f"seq {seq!r} repeats an axis: consecutive axes must differ")
        axes = np.eye(3)[["xyz".index(a) for a in seq.lower()]]
        return _of(_davenport.from_davenport(axes, "e" if seq.islower() else "i", angles))

    @staticmethod
    def from_davenport(
        axes: Float[ArrayLike, "n 3"],
        order: str,
        angles: Float[ArrayLike, "*shape n"],
        degrees: bool = False,
    ) -> "Rotation":
        """From angles about 1 to 3 arbitrary axes, consecutive ones perpendicular (``order``
        ``"e"`` extrinsic or ``"i"`` intrinsic); see :func:`spinax.euler.from_davenport`."""
        angles = as_inexact(angles)
        angles = _finite(angles, min(angles.ndim, 1), "angles")
        return _of(_davenport.from_davenport(axes, order, _radians(angles, degrees)))

    @staticmethod
    def identity(
        num: int | None = None, *, shape: int | tuple[int, ...] | None = None
    ) -> "Rotation":
        """The identity: single, ``num`` of them, or of batch ``shape``."""
        return _of(quaternion.identity(_shape(num, shape)))

    @staticmethod
    def random(
        num: int | None = None,
        rng=None,
        *,
        shape: int | tuple[int, ...] | None = None,
        random_state=None,
    ) -> "Rotation":
        """Rotations uniform on SO(3) (Haar measure): normalised standard normal quaternions.

        ``rng`` is an int seed, a ``numpy.random.Generator`` or ``None`` (fresh entropy), as
        scipy's, and then the rotations are scipy's own draws, number for number;
        ``random_state`` (scipy's legacy name) takes a seed or ``numpy.random.RandomState`` as
        scipy does. A JAX PRNG key instead draws with :func:`spinax.quaternion.random`.
        """
        shape = _shape(num, shape)
        if random_state is not None:
            if rng is not None:
                raise ValueError("Only one of `rng` or `random_state` can be specified.")
            seeded = _is_seed(random_state)
            source = np.random.RandomState(random_state) if seeded else random_state
        elif isinstance(rng, jax.Array):  # a JAX PRNG key
            return _of(quaternion.random(rng, shape))
        else:
            source = np.random.default_rng(rng)
        sample = jnp.asarray(source.normal(size=(*shape, 4)))
        return Rotation(sample, scalar_first=False)

    @staticmethod
    def concatenate(rotations: "Rotation | Iterable[Rotation]") -> "Rotation":
        """One ``Rotation`` of the given ones along the first axis (single ones count as 1)."""
        if isinstance(rotations, Rotation):
            return _of(rotations.quaternion)  # a new object, as scipy's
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
        q, rssd, sensitivity = align_vectors(a, b, weights)
        # scipy's sign: that of its from_matrix of the same rotation (the matrix's diagonal
        # and trace order as x², y², z², w² do)
        q = _unit.scipy_sign(q, tuple(c * c for c in (q[..., 1], q[..., 2], q[..., 3], q[..., 0])))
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
        return q if scalar_first else _unit.xyzw(q)

    def as_matrix(self) -> Float[Array, "*shape 3 3"]:
        """Rotation matrices ``R`` with ``R v^B = v^G`` (of the quaternions as held: from a
        ``Rotation(q, normalize=False)`` not orthonormal, as scipy's)."""
        return _unit.matrix(self.quaternion)

    def as_rotvec(self, degrees: bool = False) -> Float[Array, "*shape 3"]:
        """Rotation vectors ``θ n``, ``θ ∈ [0, π]``, in radians (or degrees)."""
        rotvec = _unit.rotvec(self.quaternion)
        return jnp.rad2deg(rotvec) if degrees else rotvec

    def as_mrp(self) -> Float[Array, "*shape 3"]:
        """Modified Rodrigues parameters of the shortest rotation, ``|p| <= 1``."""
        return _unit.mrp(self.quaternion)

    def as_euler(
        self, seq: str, degrees: bool = False, *, suppress_warnings: bool = False
    ) -> Float[Array, "*shape 3"]:
        """Euler angles of a 3-axis sequence (scipy's ranges); :func:`spinax.euler.from_quaternion`.

        ``suppress_warnings`` is accepted for scipy's signature: spinax never warns.
        """
        del suppress_warnings
        angles = _euler.from_quaternion(self.quaternion, seq)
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
        angles = _davenport.to_davenport(self.quaternion, axes, order)
        return jnp.rad2deg(angles) if degrees else angles

    # Algebra ------------------------------------------------------------------------------

    def apply(
        self, vectors: Float[ArrayLike, "*shape 3"], inverse: bool = False
    ) -> Float[Array, "*shape 3"]:
        """Rotate vectors, ``v^G = R v^B`` (``inverse``: ``v^B = Rᵀ v^G``), broadcasting."""
        q = _unit.conjugate(self.quaternion) if inverse else self.quaternion
        return quaternion.rotate(q, vectors)

    def __mul__(self, other: "Rotation") -> "Rotation":
        """Composition ``self * other``: apply ``other`` first (the Hamilton product),
        renormalised as scipy's, so that long chains of products stay unit."""
        if not isinstance(other, Rotation):
            return NotImplemented
        return _of(_unit.product(self.quaternion, other.quaternion))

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
        power = quaternion.from_rotvec(as_inexact(n).astype(q.dtype) * _unit.rotvec(q))
        power = jnp.where(n == 0, quaternion.identity(dtype=q.dtype), power)
        power = jnp.where(n == -1, _unit.conjugate(q), power)
        return _of(jnp.where(n == 1, q, power))

    def inv(self) -> "Rotation":
        """The inverse rotations (conjugate quaternions)."""
        return _of(_unit.conjugate(self.quaternion))

    def magnitude(self) -> Float[Array, "*shape"]:
        """Rotation angles ``θ ∈ [0, π]``."""
        return _unit.angle(self.quaternion)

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
        return _unit.angle(_unit.product(_unit.conjugate(self.quaternion), other.quaternion)) < atol

    def mean(
        self,
        weights: Float[ArrayLike, "*shape"] | None = None,
        axis: int | tuple[int, ...] | None = None,
    ) -> "Rotation":
        """Chordal L2 mean over the batch ``axis`` (all by default); Markley's eigenvector method,
        :func:`spinax.quaternion.mean`."""
        return _of(mean(self.quaternion, weights, axis))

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
        """Index the first batch axis, as a 1-D array is indexed (scipy's rule).

        A concrete integer index out of range is an ``IndexError``; a traced one (under
        ``jit``) gives a NaN rotation in that place, where scipy's JAX backend clamps it.
        """
        if self.single:
            raise TypeError("Single rotation is not subscriptable.")
        indexer = _index(indexer, self.shape[0])
        return _of(self.quaternion.at[indexer].get(mode="fill", fill_value=jnp.nan))

    def __setitem__(self, indexer, value: "Rotation") -> None:
        """Replace the rotations at ``indexer`` (of the first batch axis) by ``value``'s, in
        place as scipy does; under ``jit`` an out-of-range traced index changes nothing."""
        if self.single:
            raise TypeError("Single rotation is not subscriptable.")
        if not isinstance(value, Rotation):
            raise TypeError("value must be a Rotation object")
        indexer = _index(indexer, self.shape[0])
        q = self.quaternion.at[indexer].set(value.quaternion.astype(self.quaternion.dtype))
        object.__setattr__(self, "quaternion", q)  # the one mutation scipy's interface has

    def __repr__(self) -> str:
        """scipy's: ``Rotation.from_matrix(...)`` of the matrices."""
        first, *rest = f"{self.as_matrix()!r}".splitlines()
        return "Rotation.from_matrix(" + "\n".join([first] + [" " * 21 + x for x in rest]) + ")"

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
    if shape is None:
        return () if num is None else (operator.index(num),)
    try:
        return (operator.index(shape),) if _is_seed(shape) else tuple(map(operator.index, shape))
    except TypeError:
        raise ValueError(f"`shape` must be an int or a tuple of ints; got {shape!r}") from None


def _is_seed(x) -> bool:
    """Whether ``x`` is a Python or NumPy integer (not a bool)."""
    return isinstance(x, int | np.integer) and not isinstance(x, bool)


def _finite(x: Array, core: int, name: str) -> Array:
    """``x``; a ``ValueError`` naming ``name`` and the batch index where a concrete ``x`` has a
    non-finite entry in its last ``core`` axes. Traced, ``x`` as it is: NaN and inf propagate
    to NaN in that element's rotation (scipy's JAX backend does the same)."""
    if isinstance(x, jax.core.Tracer):
        return x
    bad = ~np.all(np.isfinite(np.asarray(x)), axis=tuple(range(-core, 0)))
    return reject(x, bad, f"{name} has a non-finite entry")


def _usable(q: Array) -> Array:
    """``q``; a ``ValueError`` at the batch index where a concrete ``q`` is zero or has a
    non-finite entry (scipy's NumPy backend raises "Found zero norm quaternions" for both).
    Traced, ``q`` as it is: the normalisation gives NaN there, as scipy's JAX backend."""
    q = _finite(q, 1, "quat")
    if isinstance(q, jax.core.Tracer):
        return q
    return reject(q, np.all(np.asarray(q) == 0, axis=-1), "quat is a zero quaternion")


def _index(indexer, size: int):
    """scipy's indexer of the first batch axis; an ``IndexError`` for a concrete integer index
    outside ``[-size, size)``, as NumPy (traced ones give NaN, see ``Rotation.__getitem__``)."""
    if isinstance(indexer, tuple | list):
        indexer = jnp.asarray(indexer, dtype=int if len(indexer) == 0 else None)
    if isinstance(indexer, jax.core.Tracer) or isinstance(indexer, slice) or indexer is None:
        return indexer
    if indexer is Ellipsis:
        return indexer
    values = np.asarray(indexer)
    if values.dtype.kind in "iu" and values.size:
        out = values[(values < -size) | (values >= size)]
        if out.size:
            raise IndexError(f"index {out.flat[0]} is out of bounds for axis 0 with size {size}")
    return indexer

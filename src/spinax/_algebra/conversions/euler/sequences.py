"""Euler-angle sequences: parsing the sequence strings at trace time, and elementary rotations.

An intrinsic sequence ``"XYZ"`` (the lecture's ``"1-2-3"``) with angles ``(θ1, θ2, θ3)`` is
``R = R_x(θ1) R_y(θ2) R_z(θ3)``: rotate about x, then about the *new* y, then the newest z. An
extrinsic sequence ``"xyz"`` rotates about the fixed axes, ``R = R_z(θ3) R_y(θ2) R_x(θ1)``, which
is the intrinsic sequence ``"ZYX"`` with the angles reversed. The strings follow
``scipy.spatial.transform.Rotation.from_euler``.
"""

import functools
import re
from typing import NamedTuple

import jax.numpy as jnp
from jaxtyping import Array, Float

SEQUENCES: tuple[str, ...] = (
    "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ",
    "XYZ", "YZX", "ZXY", "ZYX", "YXZ", "XZY",
)  # fmt: skip
"""The 12 axis sequences (the lecture's order: 1-2-1, ..., 1-3-2), as intrinsic scipy strings.

Every function of :mod:`spinax.euler` also takes the lowercase (extrinsic) form of each, and the
lecture's ``"1-2-3"`` / ``"123"`` (intrinsic, the same as ``"XYZ"``).
"""


class Sequence(NamedTuple):
    """A parsed sequence: ``axes`` (0, 1, 2 for x, y, z) as written, and whether it is extrinsic."""

    axes: tuple[int, int, int]
    extrinsic: bool

    @property
    def proper(self) -> bool:
        """Proper Euler (first axis repeated, e.g. ZYZ) rather than Tait-Bryan (e.g. XYZ)."""
        return self.axes[0] == self.axes[2]

    @property
    def intrinsic_axes(self) -> tuple[int, int, int]:
        """The axes of the equivalent intrinsic sequence (reversed for an extrinsic one)."""
        return self.axes[::-1] if self.extrinsic else self.axes

    def intrinsic_angles(self, angles: Float[Array, "*batch 3"]) -> Float[Array, "*batch 3"]:
        """Reorder angles as written into the order of :attr:`intrinsic_axes` (or back)."""
        return angles[..., ::-1] if self.extrinsic else angles


_SCIPY = re.compile(r"[XYZ]{3}|[xyz]{3}")
_LECTURE = re.compile(r"([123])-?([123])-?([123])")


def parse(seq: str) -> Sequence:
    """Resolve a sequence string at trace time; ``ValueError`` naming it if it is not one."""
    if not isinstance(seq, str):
        raise ValueError(f"Euler sequence must be a string such as 'XYZ'; got {seq!r}")
    return _parse(seq)


@functools.cache
def _parse(seq: str) -> Sequence:
    if _SCIPY.fullmatch(seq):
        result = Sequence(tuple("xyz".index(a) for a in seq.lower()), seq.islower())
    elif match := _LECTURE.fullmatch(seq):
        result = Sequence(tuple(int(a) - 1 for a in match.groups()), False)
    else:
        raise ValueError(
            f"unknown Euler sequence {seq!r}: expected three axes as 'XYZ' (intrinsic), "
            "'xyz' (extrinsic) or the lecture's '1-2-3' / '123' (intrinsic)"
        )
    if result.axes[0] == result.axes[1] or result.axes[1] == result.axes[2]:
        raise ValueError(f"Euler sequence {seq!r} repeats an axis: consecutive axes must differ")
    return result


def elementary_matrix(axis: int, angle: Float[Array, "*batch"]) -> Float[Array, "*batch 3 3"]:
    """Active rotation by ``angle`` about coordinate axis ``axis`` (0, 1, 2 for x, y, z).

    ``R_x = [[1, 0, 0], [0, c, −s], [0, s, c]]`` and cyclically; the lecture's frame
    transformations are the transposes, ``R^10 = R_x(η)ᵀ``.
    """
    c, s = jnp.cos(angle), jnp.sin(angle)
    zero = jnp.zeros_like(c)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    entries = [[zero] * 3 for _ in range(3)]
    entries[axis][axis] = jnp.ones_like(c)
    entries[i][i], entries[i][j] = c, -s
    entries[j][i], entries[j][j] = s, c
    return jnp.stack([jnp.stack(row, axis=-1) for row in entries], axis=-2)


def elementary_quaternion(axis: int, angle: Float[Array, "*batch"]) -> Float[Array, "*batch 4"]:
    """``(cos θ/2, sin θ/2 e_axis)``: the quaternion of :func:`elementary_matrix`."""
    half = angle / 2
    zero = jnp.zeros_like(half)
    parts = [jnp.cos(half), zero, zero, zero]
    parts[1 + axis] = jnp.sin(half)
    return jnp.stack(parts, axis=-1)


def levi_civita(i: int, j: int, k: int) -> int:
    """``ε_ijk`` for distinct axes: +1 for a cyclic order (x, y, z), −1 otherwise."""
    return (i - j) * (j - k) * (k - i) // 2

"""Vector fields and diffrax terms for rigid-body rotation (layer 3)."""

from ._imex import DampingTerm as DampingTerm
from ._imex import imex_terms as imex_terms
from ._term import AbstractBodyTerm as AbstractBodyTerm
from ._term import RigidBodyTerm as RigidBodyTerm
from ._vector_field import vector_field as vector_field

__all__ = [
    "AbstractBodyTerm",
    "DampingTerm",
    "RigidBodyTerm",
    "imex_terms",
    "vector_field",
]

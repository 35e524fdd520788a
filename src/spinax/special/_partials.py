"""Derivative rules from forward-mode partials, for functions that act on each batch element alone.

A function ``f`` whose output at batch index b depends only on the inputs at b (a special
function applied elementwise, a closed form applied body by body) has a Jacobian that is
block-diagonal over the batch: per element, the partials ``∂f/∂x_k`` along the K components
of its inputs. ``per_element_jvp`` is a ``jax.custom_jvp`` rule that computes them by forward
mode, one ``jax.jvp`` vmapped over the K basis tangents (each basis tangent is ``e_k`` at every
batch element at once), and returns the tangent ``Σ_k ∂f/∂x_k · ẋ_k``.

Why: that tangent is linear in the tangents *elementwise*, so reverse mode transposes K
products and sums instead of the function itself. Transposing a long elementwise program
(branches kept by ``jnp.where``, fixed-count loops) leaves XLA a backward pass that reads
hundreds of the forward values, which its fusion recomputes inside each consumer: for the
closed form of ``spinax.exact`` that was ~9× the forward program's fused operations and most of
the gradient's compilation time. Forward mode along the basis adds each tangent operation next
to its primal one (one program, a leading axis of K), and the derivatives are the same (those
of the same operations, accumulated forwards rather than backwards: equal to round-off).
Forward mode (``jvp``, ``jacfwd``) and higher derivatives work through the rule as through any
JAX function.

Inputs that are not differentiated (a rule defined with ``symbolic_zeros=True`` receives a
``SymbolicZero`` tangent for them) are held fixed: K counts only the others' components, and
the run time of the partials falls with it (a closed-form gradient with respect to the moments
and ω0 alone takes 9 of the 14 directions).
"""

import math
from collections.abc import Callable

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero
from jaxtyping import Array


def per_element_jvp(
    function: Callable[..., object],
    primals: tuple[Array, ...],
    tangents: tuple[Array | SymbolicZero, ...],
    batch_shape: tuple[int, ...],
):
    """``(f(primals), Σ_k ∂f/∂x_k · ẋ_k)`` for f acting on each batch element alone.

    Args:
        function: the undecorated function (``custom_jvp_function.fun``), positional arrays in.
        primals, tangents: as a ``custom_jvp`` rule receives them; each primal has shape
            ``batch_shape + component_shape`` (its own component shape, e.g. ``()`` or ``(3,)``).
            A tangent may be a ``SymbolicZero`` (a rule defined with ``symbolic_zeros=True``):
            that input is held fixed and its partials are not computed.
        batch_shape: the leading axes over which f acts elementwise.

    Returns:
        ``(out, tangent_out)``, pytrees of arrays with leading axes ``batch_shape``.
    """
    moving = [i for i, t in enumerate(tangents) if not isinstance(t, SymbolicZero)]
    rank = len(batch_shape)
    varied = [primals[i] for i in moving]
    sizes = [math.prod(p.shape[rank:]) for p in varied]
    count = sum(sizes)
    dtype = jnp.result_type(*varied)

    def of_moving(*values):
        arguments = list(primals)
        for i, value in zip(moving, values, strict=True):
            arguments[i] = value
        return function(*arguments)

    def along(e):
        basis, start = [], 0
        for p, size in zip(varied, sizes, strict=True):
            component = e[start : start + size].reshape(p.shape[rank:]).astype(p.dtype)
            basis.append(jnp.broadcast_to(component, p.shape))
            start += size
        return jax.jvp(of_moving, tuple(varied), tuple(basis))

    # The primal output does not depend on the basis: computed once (out_axes None).
    out, partials = jax.vmap(along, out_axes=(None, 0))(jnp.eye(count, dtype=dtype))
    coefficients = jnp.concatenate(
        [tangents[i].reshape(*batch_shape, size) for i, size in zip(moving, sizes, strict=True)],
        axis=-1,
    )
    coefficients = jnp.moveaxis(coefficients, -1, 0)  # (K, *batch)

    def combine(d):
        c = coefficients.reshape(coefficients.shape + (1,) * (d.ndim - 1 - rank))
        return jnp.sum(d * c.astype(d.dtype), axis=0)

    return out, jax.tree.map(combine, partials)

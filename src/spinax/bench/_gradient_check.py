"""One gradient check: a path under a transformation, against central differences of a reference.

A ``Case`` is a differentiable function ``features(X, aux, t1) -> F`` of the bodies' parameter
vectors ``X (B, P)`` (and, when the case has one, of the end time ``t1``), the points ``X``
where it is checked (special motions among them), and an independent ``reference`` of the
same features. ``check(case, transform)`` evaluates the transformation users apply
(``grad``, ``jit(grad)``, ``vmap(grad)``, ``jacfwd``, ``jvp``) and returns the relative error
of each point against the reference's central differences,

    J_ref[:, i] = (F(x + h_i e_i) − F(x − h_i e_i)) / (2 h_i),   h_i = 1e-5 max(1, |x_i|),

whose truncation and round-off errors are near 1e-9 for the battery's smooth references.
``grad`` is of the weighted sum ``Σ_b w · F_b`` with fixed random weights w.
"""

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

TRANSFORMS = ("grad", "jit(grad)", "vmap(grad)", "jacfwd", "jvp")
_RELATIVE_STEP = 1e-5


class Point(NamedTuple):
    """A body where a case is checked: a label, its parameter vector and its constant data."""

    label: str
    x: tuple[float, ...]
    aux: tuple[float, ...]


class Case(NamedTuple):
    """A public path, as a function of the bodies' parameters (module docstring).

    ``reference(X, aux, t1) -> (F, dF/dt1)`` takes NumPy rows and is never differentiated;
    ``bound(value_error)`` is the largest relative gradient error accepted, given the path's
    own relative value error at the points (a solver's discretisation error bounds how far
    its exact gradient may lie from the true flow's).
    """

    path: str
    parameters: str
    features: Callable[[Any, Any, Any], Any]
    reference: Callable[[np.ndarray, np.ndarray, float], tuple[np.ndarray, np.ndarray]]
    points: tuple[Point, ...]
    transforms: tuple[str, ...]
    t1: float | None = None
    bound: Callable[[float], float] = lambda value_error: 1e-6


class Result(NamedTuple):
    """One check: the worst relative error over the points and where it was."""

    path: str
    transform: str
    errors: dict[str, float]  # by point label
    value_error: float
    bound: float

    @property
    def worst(self) -> tuple[str, float]:
        label = max(self.errors, key=lambda k: self.errors[k])
        return label, self.errors[label]

    @property
    def passed(self) -> bool:
        return all(np.isfinite(e) and e <= self.bound for e in self.errors.values())


def _weights(size: int) -> np.ndarray:
    return np.random.default_rng(20261224).uniform(0.5, 1.5, size) * np.where(
        np.arange(size) % 2, 1.0, -1.0
    )


def reference_jacobian(case: Case, X: np.ndarray, aux: np.ndarray):
    """``(F, J, F_t)`` at the points: values, parameter Jacobians ``(B, k, P)`` and ``dF/dt1``."""
    B, P = X.shape
    steps = _RELATIVE_STEP * np.maximum(1.0, np.abs(X))  # (B, P)
    shifts = np.eye(P)[None, :, None, :] * np.array([1.0, -1.0])[None, None, :, None]
    rows = X[:, None, None, :] + shifts * steps[:, :, None, None]  # (B, P, 2, P)
    all_rows = np.concatenate([X, rows.reshape(-1, P)])
    all_aux = np.concatenate([aux, np.repeat(aux, 2 * P, axis=0)])
    F_all, Ft_all = case.reference(all_rows, all_aux, case.t1)
    F, Ft = F_all[:B], Ft_all[:B]
    pairs = F_all[B:].reshape(B, P, 2, -1)
    J = (pairs[:, :, 0] - pairs[:, :, 1]) / (2 * steps[:, :, None])  # (B, P, k)
    return F, np.swapaxes(J, 1, 2), Ft


def _relative(a, b, floor: float = 0.0) -> np.ndarray:
    """``|a − b| / max(|b|, floor)`` over the axes after the first (one number per body)."""
    a, b = np.asarray(a), np.asarray(b)
    axes = tuple(range(1, a.ndim))
    size = np.sqrt(np.sum(b**2, axis=axes))
    return np.sqrt(np.sum((a - b) ** 2, axis=axes)) / np.maximum(size, floor)


def check(case: Case, transform: str) -> Result:
    """Run ``transform`` on ``case`` at its points and compare with the reference."""
    X = np.array([p.x for p in case.points], dtype=np.float64)
    aux = np.array([p.aux for p in case.points], dtype=np.float64)
    F_ref, J_ref, Ft_ref = reference_jacobian(case, X, aux)
    w = _weights(F_ref.shape[-1])
    has_t1 = case.t1 is not None
    t1 = jnp.asarray(case.t1 if has_t1 else 0.0)
    f = case.features

    def loss(X, aux, t1):
        F = f(X, aux, t1)
        return jnp.sum(F * jnp.broadcast_to(w, F.shape)), F

    g_ref = np.einsum("k,bkp->bp", w, J_ref)
    gt_ref = Ft_ref @ w  # (B,)
    argnums = (0, 2) if has_t1 else (0,)
    if transform in ("grad", "jit(grad)"):
        grad = jax.grad(loss, argnums=argnums, has_aux=True)
        grads, F = (jax.jit(grad) if transform == "jit(grad)" else grad)(X, aux, t1)
        errors = _relative(grads[0], g_ref)
        if has_t1:
            # Relative to the size of the terms the sum over bodies adds (it may cancel).
            scale = np.sqrt(np.sum((Ft_ref * w) ** 2))
            t1_error = abs(float(grads[1]) - gt_ref.sum()) / scale
            errors = np.maximum(errors, t1_error)
    elif transform == "vmap(grad)":
        grad = jax.vmap(jax.grad(loss, argnums=argnums, has_aux=True), in_axes=(0, 0, None))
        grads, F = grad(X, aux, t1)
        mine = np.concatenate([grads[0], grads[1][:, None]], axis=1) if has_t1 else grads[0]
        ref = np.concatenate([g_ref, gt_ref[:, None]], axis=1) if has_t1 else g_ref
        errors = _relative(mine, ref)
    elif transform == "jacfwd":
        F = f(X, aux, t1)
        J = jax.jacfwd(f, argnums=argnums)(X, aux, t1)
        B = X.shape[0]
        JX = np.asarray(J[0])  # (B, k, B, P)
        diagonal = JX[np.arange(B), :, np.arange(B), :]  # (B, k, P)
        leak = JX.copy()
        leak[np.arange(B), :, np.arange(B), :] = 0  # one body's parameters move only that body
        leaks = np.sqrt(np.sum(leak**2, axis=(1, 2, 3))) / np.sqrt(np.sum(J_ref**2, axis=(1, 2)))
        mine, ref = diagonal, J_ref
        if has_t1:
            mine = np.concatenate([diagonal, np.asarray(J[1])[..., None]], axis=-1)
            ref = np.concatenate([J_ref, Ft_ref[..., None]], axis=-1)
        errors = _relative(mine, ref) + leaks
    elif transform == "jvp":
        V = np.random.default_rng(7).standard_normal(X.shape)
        dt = 0.7
        if has_t1:
            F, dF = jax.jvp(lambda X, t1: f(X, aux, t1), (X, t1), (V, jnp.asarray(dt)))
            ref = np.einsum("bkp,bp->bk", J_ref, V) + dt * Ft_ref
        else:
            F, dF = jax.jvp(lambda X: f(X, aux, t1), (X,), (V,))
            ref = np.einsum("bkp,bp->bk", J_ref, V)
        errors = _relative(dF, ref)
    else:
        raise ValueError(f"unknown transformation {transform!r}; expected one of {TRANSFORMS}")
    value_error = float(np.max(_relative(F, F_ref, floor=1.0)))  # features are O(1)
    return Result(
        case.path,
        transform,
        {p.label: float(e) for p, e in zip(case.points, errors, strict=True)},
        value_error,
        case.bound(value_error),
    )

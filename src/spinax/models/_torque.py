"""Torque models: callables ``torque(t, state, args)`` returning the body-frame torque ``T^B``.

Each law is written once, on components (``on_components``: the quaternion as four arrays and
ω as three, the solvers' layout); the array forms ``law(t, state, args)`` and
``law.on(inertia, t, state, args)`` are derived from it in ``AbstractTorque``. Every model
broadcasts its parameters against the state's batch axes, so one model with unbatched
parameters acts on a whole batch and a model with leading axis N gives each body its own
parameters. Torques add: ``Damping(c) + Gravity(m, r, g)`` is their sum.
"""

from collections.abc import Callable
from typing import Any, NamedTuple

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, Real

from .. import _components as c
from .._shapes import as_inexact, check_last_axis
from .._validation import FINITE, NON_NEGATIVE, validated
from ._inertia import AbstractInertia
from ._inertia_components import AbstractInertiaComponents, Torque
from ._state import State


def _like_omega(value: Array, state: State) -> Float[Array, "*batch 3"]:
    """``value`` broadcast to the shape of ``state.omega``, in its dtype."""
    shape = jnp.broadcast_shapes(value.shape, state.omega.shape)
    return jnp.broadcast_to(value, shape).astype(state.omega.dtype)


class AbstractTorque(eqx.Module):
    """A torque law: ``torque(t, state, args)`` is the body-frame torque ``T^B`` (*batch, 3).

    A law is written once, as ``on_components``; ``__call__`` and ``on`` are derived from it
    here. A law written on arrays instead (a subclass that defines ``__call__``, or ``on`` when
    it needs the inertia, as a user's law may: docs/custom_torque.md) gets its
    ``on_components`` from that by stacking the components.
    """

    def __call__(
        self, t: Real[ArrayLike, ""], state: State, args: Any = None
    ) -> Float[Array, "*batch 3"]:
        """The body-frame torque at time ``t`` and state ``state``, shaped like ``state.omega``."""
        return self.on(None, t, state, args)

    def on(
        self,
        inertia: AbstractInertia | None,
        t: Real[ArrayLike, ""],
        state: State,
        args: Any = None,
    ) -> Float[Array, "*batch 3"]:
        """The torque on a body of the given inertia (only some laws need it; ``None``: the
        law alone), shaped like ``state.omega``: ``on_components`` on the state's components."""
        components = None if inertia is None else inertia.components()
        q, omega = c.unstack(state.q), c.unstack(state.omega)
        torque = self.on_components(inertia, components, t, q, omega, args)
        if torque is None:
            return jnp.zeros_like(state.omega)
        return _like_omega(c.stack(torque), state)

    def on_components(
        self,
        inertia: AbstractInertia | None,
        components: AbstractInertiaComponents | None,
        t: Real[ArrayLike, ""],
        q: c.Quat,
        omega: c.Vec,
        args: Any = None,
    ) -> Torque:
        """The law on components (``spinax.ComponentState``'s layout): ``T^B`` as three arrays,
        or ``None`` for a law that is identically zero.

        ``components`` is ``inertia.components()``, computed once per run (both ``None`` for a
        law called alone). Every built-in law overrides this with its formula; this default
        serves a law written on arrays (``__call__``, or ``on``), stacking the components
        into a ``State`` for it.
        """
        state = State(c.stack(q), c.stack(omega))
        if _defines(type(self), "on"):
            value = self.on(inertia, t, state, args)
        elif _defines(type(self), "__call__"):
            value = self(t, state, args)
        else:
            raise TypeError(
                f"{type(self).__name__}: a torque law defines on_components (or, on arrays, "
                "__call__)"
            )
        return c.unstack(_like_omega(check_last_axis(value, 3, "torque"), state))

    def __add__(self, other: "AbstractTorque") -> "TorqueSum":
        if not isinstance(other, AbstractTorque):
            return NotImplemented
        return TorqueSum((*_summands(self), *_summands(other)))


def _defines(cls: type, name: str) -> bool:
    """Whether a subclass of ``AbstractTorque`` overrides ``name``."""
    return any(name in vars(k) for k in cls.__mro__[: cls.__mro__.index(AbstractTorque)])


def _summands(torque: AbstractTorque) -> tuple[AbstractTorque, ...]:
    return torque.torques if isinstance(torque, TorqueSum) else (torque,)


class TorqueSum(AbstractTorque):
    """The sum of several torque laws (what ``a + b`` builds)."""

    torques: tuple[AbstractTorque, ...]

    def on_components(self, inertia, components, t, q, omega, args=None):
        total = None
        for torque in self.torques:
            part = torque.on_components(inertia, components, t, q, omega, args)
            if part is not None:
                total = part if total is None else c.add(total, part)
        return total


class NoTorque(AbstractTorque):
    """A torque-free body: ``T^B = 0``."""

    def on_components(self, inertia, components, t, q, omega, args=None):
        return None


class BodyTorque(AbstractTorque):
    """A torque constant in the body frame (it turns with the body).

    Attributes:
        value: ``T^B``, shape ``(*batch, 3)``.
    """

    value: Float[Array, "*batch 3"]

    def __init__(self, value: Float[ArrayLike, "*batch 3"]):
        self.value = validated(
            "BodyTorque", check_last_axis(value, 3, "BodyTorque.value"), [FINITE], core=1
        )

    def on_components(self, inertia, components, t, q, omega, args=None):
        return c.unstack(self.value.astype(omega[0].dtype))


class GlobalTorque(AbstractTorque):
    """A torque constant in the global frame: ``T^B = Rᵀ T^G = q* [0, T^G] q``.

    Attributes:
        value: ``T^G``, shape ``(*batch, 3)``.
    """

    value: Float[Array, "*batch 3"]

    def __init__(self, value: Float[ArrayLike, "*batch 3"]):
        value = check_last_axis(value, 3, "GlobalTorque.value")
        self.value = validated("GlobalTorque", value, [FINITE], core=1)

    def on_components(self, inertia, components, t, q, omega, args=None):
        return c.rotate_inverse(q, c.unstack(self.value.astype(omega[0].dtype)))


class Damping(AbstractTorque):
    """Linear viscous damping ``T^B = −c ω^B``.

    Attributes:
        coefficient: ``c >= 0``, broadcast against ``ω`` ``(*batch, 3)``: a scalar (isotropic),
            shape ``(3,)`` (one coefficient per body axis), ``(N, 1)`` (isotropic, one per body)
            or ``(N, 3)``.
    """

    coefficient: Float[Array, "*batch"]

    def __init__(self, coefficient: Float[ArrayLike, "*batch"]):
        self.coefficient = validated("Damping", as_inexact(coefficient), [FINITE, NON_NEGATIVE])

    @property
    def isotropic(self) -> bool:
        """Whether the coefficient is one per body (a scalar or shape ``(N, 1)``), not per axis."""
        return not (self.coefficient.ndim and self.coefficient.shape[-1] == 3)

    def coefficients(self, dtype) -> c.Vec:
        """``(c1, c2, c3)`` on the body axes, each a scalar or of the batch's shape."""
        coefficient = self.coefficient.astype(dtype)
        if not self.isotropic:
            return c.unstack(coefficient)
        if coefficient.ndim:  # (N, 1): isotropic, one per body
            coefficient = coefficient[..., 0]
        return (coefficient, coefficient, coefficient)

    def on_components(self, inertia, components, t, q, omega, args=None):
        coefficients = self.coefficients(omega[0].dtype)
        return tuple(-ci * wi for ci, wi in zip(coefficients, omega, strict=True))


class ProportionalDamping(AbstractTorque):
    """Damping proportional to the angular momentum, ``T^B = −γ I ω^B``.

    Every component of ``L^B`` then decays at the same rate, and the motion is the free motion
    at the reparametrised time ``s = (1 − e^{−γt})/γ`` with ``ω`` scaled by ``e^{−γt}``
    (``spinax.exact.damped_motion``). On a ``RigidBody`` (``RigidBody.torque_on``, every
    solver) ``I`` is the body's inertia; called alone, ``law(t, state)``, it is ``inertia``.

    Attributes:
        gamma: ``γ >= 0`` (1/s), shape ``(*batch,)``.
        inertia: the ``I`` of a law called alone (default ``None``: only through a body).
    """

    gamma: Float[Array, "*batch"]
    inertia: AbstractInertia | None

    def __init__(self, gamma: Float[ArrayLike, "*batch"], inertia: AbstractInertia | None = None):
        self.gamma = validated("ProportionalDamping", as_inexact(gamma), [FINITE, NON_NEGATIVE])
        if inertia is not None and not isinstance(inertia, AbstractInertia):
            raise ValueError(
                f"ProportionalDamping.inertia must be an inertia model or None; got {type(inertia)}"
            )
        self.inertia = inertia

    def on_components(self, inertia, components, t, q, omega, args=None):
        if components is None:
            if self.inertia is None:
                raise ValueError(
                    "ProportionalDamping needs the inertia: give it as "
                    "ProportionalDamping(gamma, inertia) to call the law alone, or evaluate it "
                    "on a body (RigidBody.torque_on)"
                )
            components = self.inertia.components()
        gamma = self.gamma.astype(omega[0].dtype)
        return tuple(-gamma * x for x in components.apply(omega))


class Gravity(AbstractTorque):
    """Gravity on a heavy top about a fixed pivot: ``T^B = r × (Rᵀ m g)``.

    Attributes:
        mass: ``m`` (kg), shape ``(*batch,)``.
        offset: ``r``, the centre of mass relative to the pivot in body components (m),
            shape ``(*batch, 3)``.
        g: gravitational acceleration in the global frame (m/s²), shape ``(*batch, 3)``,
            default ``(0, 0, −9.81)``.
    """

    mass: Float[Array, "*batch"]
    offset: Float[Array, "*batch 3"]
    g: Float[Array, "*batch 3"]

    def __init__(
        self,
        mass: Float[ArrayLike, "*batch"],
        offset: Float[ArrayLike, "*batch 3"],
        g: Float[ArrayLike, "*batch 3"] = (0.0, 0.0, -9.81),
    ):
        self.mass = validated("Gravity", as_inexact(mass), [FINITE, NON_NEGATIVE])
        self.offset = validated(
            "Gravity", check_last_axis(offset, 3, "Gravity.offset"), [FINITE], core=1
        )
        g = check_last_axis(g, 3, "Gravity.g").astype(self.offset.dtype)
        self.g = validated("Gravity", g, [FINITE], core=1)

    def potential(self, state: State) -> Float[Array, "*batch"]:
        """The potential energy ``V = −m g · (R r) = −m (Rᵀ g) · r`` (J), zero when the
        centre of mass is level with the pivot; its torque is ``T^B = r × (Rᵀ m g)`` above, so
        ``½ ω·Iω + V`` is conserved (e.g. Goldstein, *Classical Mechanics*, 3rd ed., §5.7)."""
        dtype = state.omega.dtype
        g_body = c.rotate_inverse(c.unstack(state.q), c.unstack(self.g.astype(dtype)))
        potential = -self.mass.astype(dtype) * c.dot(c.unstack(self.offset.astype(dtype)), g_body)
        return jnp.broadcast_to(potential, jnp.broadcast_shapes(potential.shape, state.batch_shape))

    def on_components(self, inertia, components, t, q, omega, args=None):
        dtype = omega[0].dtype
        weight = c.scale(self.mass.astype(dtype), c.unstack(self.g.astype(dtype)))
        return c.cross(c.unstack(self.offset.astype(dtype)), c.rotate_inverse(q, weight))


class TorqueFunction(AbstractTorque):
    """Any user law ``fn(t, state, args) -> T^B`` (jit-able; may be an ``eqx.Module``).

    Attributes:
        fn: the callable; its array leaves (if it is a Module) are differentiable parameters.
    """

    fn: Callable[[Any, State, Any], Float[ArrayLike, "*batch 3"]]

    def __call__(self, t, state, args=None):
        return _like_omega(check_last_axis(self.fn(t, state, args), 3, "torque"), state)


class DampingSplit(NamedTuple):
    """A torque law split into its linear damping laws and the rest (``split_damping``).

    Attributes:
        linear: the ``Damping`` laws as one (coefficients summed), or ``None``.
        proportional: the ``ProportionalDamping`` laws as one (rates summed), or ``None``.
        rest: every other law (``NoTorque()`` if none).
    """

    linear: Damping | None
    proportional: ProportionalDamping | None
    rest: AbstractTorque

    @property
    def damping(self) -> AbstractTorque:
        """The damping part as one torque law, ``−c ω − γ I ω`` (``NoTorque()`` if none)."""
        return _sum(tuple(law for law in (self.linear, self.proportional) if law is not None))


def split_damping(torque: AbstractTorque) -> DampingSplit:
    """The damping laws of ``torque`` (linear in ω, the stiff part) and the rest.

    What the IMEX split (``spinax.dynamics.imex_terms``) and the exact damping sub-flows of
    ``spinax.solvers.DampedSplitting`` take apart. Several laws of one kind merge into one law
    with the summed parameter (``Damping(c₁) + Damping(c₂) = Damping(c₁ + c₂)``).
    """
    parts = _summands(torque)
    linear = [law for law in parts if isinstance(law, Damping)]
    proportional = [law for law in parts if isinstance(law, ProportionalDamping)]
    rest = tuple(law for law in parts if not isinstance(law, Damping | ProportionalDamping))
    return DampingSplit(
        _merged(linear, lambda laws: Damping(sum(law.coefficient for law in laws))),
        _merged(proportional, lambda laws: ProportionalDamping(sum(law.gamma for law in laws))),
        _sum(rest),
    )


def _merged(laws: list, merge: Callable) -> AbstractTorque | None:
    if not laws:
        return None
    return laws[0] if len(laws) == 1 else merge(laws)


def _sum(laws: tuple[AbstractTorque, ...]) -> AbstractTorque:
    if not laws:
        return NoTorque()
    return laws[0] if len(laws) == 1 else TorqueSum(laws)

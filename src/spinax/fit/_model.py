"""The fittable model: a parameterised inertia, a torque law, an initial state and the
gyroscope's bias.

Which parts move in a fit is stated by flags; everything else is held at its given value. The
initial orientation is fitted as a rotation-vector correction ``δ`` of the guess,
``q0 = q0_guess ⊗ exp(δ)`` (three parameters, no unit-norm gauge), and the initial angular
velocity directly. A gyroscope reads ``ω_measured = ω^B + b + noise`` with a constant body-frame
bias ``b``: the rate-gyro model of E. J. Lefferts, F. L. Markley, M. D. Shuster, "Kalman
filtering for spacecraft attitude estimation", J. Guidance 5(5), 417 (1982), whose bias drifts
as a random walk; here it is held constant over the record.
"""

from collections.abc import Callable
from typing import Any

import diffrax as dfx
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, PyTree

from .. import quaternion
from .._integrate import integrate
from .._shapes import check_last_axis
from ..models import AbstractInertia, AbstractTorque, NoTorque, RigidBody, State
from ._parameterisation import parameterised


class Model(eqx.Module):
    """What a fit moves: inertia, torque parameters, initial state (one body or a batch).

    For a batch of N bodies every array (inertia parameters, torque values, ``q0``,
    ``omega0``) has leading axis N: each body has its own parameters.

    Attributes:
        inertia: the inertia; a parameterisation (``PositiveMoments``, ``PhysicalMoments``,
            ``PhysicalTensor``) when it is fitted, so that every fitted value is a valid model
            (a ``PrincipalMoments`` or ``InertiaTensor`` given is converted to one,
            ``parameterised``); any inertia model otherwise.
        torque: the torque law; its array fields are the torque parameters.
        q0: the initial orientation guess ``q^GB`` at the first observation time, ``(*batch, 4)``.
        omega0: the initial body-frame angular velocity ``(*batch, 3)``.
        dq0: rotation-vector correction of ``q0`` (body frame, rad), ``(*batch, 3)``.
        fit_inertia: fit the inertia parameters.
        fit_torque: ``True`` fits every array field of the torque law; a function
            ``torque -> array or tuple of arrays`` (as for ``eqx.tree_at``) fits only those,
            e.g. ``lambda t: t.offset`` for a ``Gravity`` law.
        fit_initial_orientation: fit ``dq0``.
        fit_initial_omega: fit ``omega0``.
        gyro_bias: the gyroscope's constant body-frame bias ``b`` (rad/s), ``(*batch, 3)``,
            added to the predicted ω where observed ω is compared (not part of the motion).
        fit_gyro_bias: fit ``gyro_bias`` (needs observed ω).
    """

    inertia: AbstractInertia
    torque: AbstractTorque
    q0: Float[Array, "*batch 4"]
    omega0: Float[Array, "*batch 3"]
    dq0: Float[Array, "*batch 3"]
    gyro_bias: Float[Array, "*batch 3"]
    fit_inertia: bool = eqx.field(static=True)
    fit_torque: bool | Callable[[AbstractTorque], Any] = eqx.field(static=True)
    fit_initial_orientation: bool = eqx.field(static=True)
    fit_initial_omega: bool = eqx.field(static=True)
    fit_gyro_bias: bool = eqx.field(static=True)

    def __init__(
        self,
        inertia: AbstractInertia,
        torque: AbstractTorque | None = None,
        *,
        q0: Float[ArrayLike, "*batch 4"],
        omega0: Float[ArrayLike, "*batch 3"],
        fit_inertia: bool = True,
        fit_torque: bool | Callable[[AbstractTorque], Any] = False,
        fit_initial_orientation: bool = False,
        fit_initial_omega: bool = False,
        dq0: Float[ArrayLike, "*batch 3"] | None = None,
        gyro_bias: Float[ArrayLike, "*batch 3"] | None = None,
        fit_gyro_bias: bool = False,
    ):
        if not isinstance(inertia, AbstractInertia):
            raise ValueError(f"Model.inertia must be an inertia model; got {type(inertia)}")
        torque = NoTorque() if torque is None else torque
        if not isinstance(torque, AbstractTorque):
            raise ValueError(f"Model.torque must be a torque model; got {type(torque)}")
        self.inertia = parameterised(inertia) if fit_inertia else inertia
        self.torque = torque
        self.q0 = check_last_axis(q0, 4, "Model.q0")
        self.omega0 = check_last_axis(omega0, 3, "Model.omega0")
        if self.q0.shape[:-1] != self.omega0.shape[:-1]:
            raise ValueError(
                f"Model.q0 {self.q0.shape} and Model.omega0 {self.omega0.shape} must share "
                "their batch shape"
            )
        self.dq0 = (
            jnp.zeros_like(self.omega0) if dq0 is None else check_last_axis(dq0, 3, "Model.dq0")
        )
        self.fit_inertia = fit_inertia
        self.fit_torque = fit_torque
        self.fit_initial_orientation = fit_initial_orientation
        self.gyro_bias = (
            jnp.zeros_like(self.omega0)
            if gyro_bias is None
            else check_last_axis(gyro_bias, 3, "Model.gyro_bias")
        )
        if self.gyro_bias.shape != self.omega0.shape:
            raise ValueError(
                f"Model.gyro_bias must have shape {self.omega0.shape} (like omega0); got "
                f"{self.gyro_bias.shape}"
            )
        self.fit_initial_omega = fit_initial_omega
        self.fit_gyro_bias = fit_gyro_bias

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one body, ``(N,)`` for a batch."""
        return self.omega0.shape[:-1]

    def body(self) -> RigidBody:
        """The rigid body with the current parameters."""
        return RigidBody(self.inertia, self.torque)

    def initial_state(self) -> State:
        """``State(q0 ⊗ exp(δ), ω0)``."""
        return State(quaternion.multiply(self.q0, quaternion.from_rotvec(self.dq0)), self.omega0)

    def free(self) -> PyTree[bool]:
        """A filter spec (a Model of booleans): ``True`` at every fitted array."""
        flags = {
            "inertia": self.fit_inertia,
            "torque": self.fit_torque is True,
            "dq0": self.fit_initial_orientation,
            "omega0": self.fit_initial_omega,
            "gyro_bias": self.fit_gyro_bias,
        }
        spec = jax.tree_util.tree_map_with_path(
            lambda path, x: flags.get(path[0].name, False) and eqx.is_inexact_array(x), self
        )
        if callable(self.fit_torque):
            chosen = eqx.tree_at(
                self.fit_torque,
                jax.tree.map(lambda _: False, self.torque),
                replace_fn=lambda _: True,
            )
            spec = eqx.tree_at(lambda m: m.torque, spec, chosen)
        return spec

    def scaled(self, factor: Float[ArrayLike, "*batch"], *, torque: bool = False) -> "Model":
        """This model with ``I → c I`` (the inertia must be a parameterisation) and, with
        ``torque``, every fitted torque array multiplied by ``c`` too.

        Torque-free motion is invariant under the first; a fitted torque law linear in its
        parameters (body or global torque, damping coefficient) under the second.
        """
        model = eqx.tree_at(lambda m: m.inertia, self, self.inertia.scaled(factor))
        if not torque:
            return model
        factor = jnp.asarray(factor)

        def scale(x, fitted):
            if not fitted:
                return x
            return x * jnp.reshape(factor, factor.shape + (1,) * (x.ndim - factor.ndim))

        torque_law = jax.tree.map(scale, self.torque, self.free().torque)
        return eqx.tree_at(lambda m: m.torque, model, torque_law)


class Simulation(eqx.Module):
    """How predictions are integrated: the arguments of ``diffrax.diffeqsolve``.

    Attributes:
        solver: a diffrax solver (default ``Dopri8``: 8th order, so that the discretisation
            error stays far below the 1e-6 parameter accuracies asked of a fit).
        stepsize_controller: ``None`` (default) follows the model's dtype
            (``default_controller``); a ``ConstantStepSize`` with ``dt0`` gives deterministic,
            cheaper gradients.
        dt0: the (initial) step; ``None`` lets an adaptive controller choose.
        adjoint: how gradients pass through the solve; ``ForwardMode`` (default) suits the few
            parameters of an inertia fit and is what Jacobians (Gauss-Newton, Fisher) need.
        max_steps: the solver's step budget.
    """

    solver: dfx.AbstractSolver = dfx.Dopri8()
    stepsize_controller: dfx.AbstractStepSizeController | None = None
    dt0: float | None = None
    adjoint: dfx.AbstractAdjoint = dfx.ForwardMode()
    max_steps: int = eqx.field(static=True, default=16**3)

    def forward(self) -> "Simulation":
        """The same simulation with forward-mode differentiation (for Jacobians)."""
        return eqx.tree_at(lambda s: s.adjoint, self, dfx.ForwardMode())


def default_controller(dtype) -> dfx.PIDController:
    """The default inner solve of a fit: tolerances that follow the dtype.

    ``PIDController(rtol=1e-10, atol=1e-12)`` in float64, far below the 1e-6 parameter
    accuracies asked of a fit; ``(rtol=1e-5, atol=1e-6)`` in float32, whose round-off (eps =
    1.2e-7) makes the float64 tolerances unreachable: every step would be rejected.
    """
    if jnp.dtype(dtype) == jnp.float64:
        return dfx.PIDController(rtol=1e-10, atol=1e-12)
    return dfx.PIDController(rtol=1e-5, atol=1e-6)


def predict(model: Model, t: Float[ArrayLike, " T"], simulation: Simulation | None = None) -> State:
    """The model's motion at times ``t`` (one body), starting from its initial state at ``t[0]``.

    Integrated by ``spinax.integrate`` with ``simulation`` (default ``Simulation()``); a failed
    solve (e.g. ``max_steps``) gives NaN rather than an error, so one bad body of a batch never
    stops the others.

    Returns:
        ``State`` with ``q (T, 4)`` and ``omega (T, 3)``.
    """
    simulation = Simulation() if simulation is None else simulation
    t = jnp.asarray(t)
    solution = integrate(
        model.body(),
        model.initial_state(),
        t[0],
        t[-1],
        simulation.dt0,
        solver=simulation.solver,
        saveat=dfx.SaveAt(ts=t),
        stepsize_controller=(
            default_controller(model.omega0.dtype)
            if simulation.stepsize_controller is None
            else simulation.stepsize_controller
        ),
        adjoint=simulation.adjoint,
        max_steps=simulation.max_steps,
        throw=False,
    )
    return solution.ys

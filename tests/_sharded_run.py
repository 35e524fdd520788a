"""Run by test_sharding.py in a subprocess with 4 host devices (XLA_FLAGS): ``integrate`` and
``fit`` on batches sharded over the devices against the same calls on one device.

With ``--fit`` also the fit (test_sharding's slow tier). Prints one JSON line: for each case
the largest difference from the unsharded run and the output's sharding (devices spanned,
whether the batch axis is split).
"""

import json
import os
import sys

assert "--xla_force_host_platform_device_count=4" in os.environ.get("XLA_FLAGS", "")

import diffrax as dfx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax.sharding import Mesh, NamedSharding  # noqa: E402
from jax.sharding import PartitionSpec as P  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_numpy_dtype_promotion", "strict")

import spinax  # noqa: E402
from spinax.fit import Model, Observations, PositiveMoments, fit  # noqa: E402

N = 8  # two bodies per device
mesh = Mesh(np.array(jax.devices()), ("batch",))
by_body = NamedSharding(mesh, P("batch"))


def spread(x):
    """Devices the array lives on, and whether its shards hold different slices of the batch."""
    return {"devices": len(x.sharding.device_set), "split": not x.sharding.is_fully_replicated}


def shape(m):
    """Moments over their trace: torque-free motion fixes only these (the fit keeps the trace)."""
    return m / jnp.sum(m, axis=-1, keepdims=True)


def difference(a, b):
    return max(
        float(jnp.max(jnp.abs(x - y)))
        for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True)
    )


rng = np.random.default_rng(0)
moments = jnp.asarray(np.array([1.0, 2.0, 2.6]) + 0.3 * rng.uniform(size=(N, 3)))
omega0 = jnp.asarray(rng.normal(size=(N, 3)))
q0 = spinax.quaternion.random(jax.random.key(1), (N,))
state0 = spinax.State(q0, omega0)
ts = jnp.linspace(0.0, 2.0, 9)
saveat = dfx.SaveAt(ts=ts)
rkmk4 = dict(dt0=0.01, solver=spinax.solvers.RKMK4())
cases = {
    "RKMK4, fixed steps, torque-free": (spinax.NoTorque(), rkmk4),
    "Tsit5, adaptive, damped": (spinax.Damping(jnp.full((N, 1), 0.1)), {}),
}
report = {"devices": jax.device_count(), "input": spread(jax.device_put(q0, by_body))}
for name, (torque, options) in cases.items():
    body = spinax.RigidBody(spinax.PrincipalMoments(moments), torque)
    ref = spinax.integrate(body, state0, 0.0, 2.0, saveat=saveat, **options)
    sharded = spinax.integrate(
        jax.device_put(body, by_body),
        jax.device_put(state0, by_body),
        0.0,
        2.0,
        saveat=saveat,
        **options,
    )
    report[name] = {
        "difference": difference(ref.ys, sharded.ys),
        "method": sharded.stats["method"],
        **spread(sharded.ys.q),
    }

try:  # a failure is still raised for a sharded batch
    spinax.integrate(
        jax.device_put(body, by_body),
        jax.device_put(state0, by_body),
        0.0,
        2.0,
        max_steps=2,
        solver=spinax.solvers.RKMK4(),
        dt0=0.01,
    )
    report["max_steps raised"] = False
except RuntimeError as error:
    report["max_steps raised"] = "maximum number of solver steps" in str(error)

if "--fit" in sys.argv:  # the slow tier: two fits cost two thirds of the run
    # fit: recover the moments of the N bodies from their exact (noise-free) motion.
    free = spinax.RigidBody(spinax.PrincipalMoments(moments), spinax.NoTorque())
    observed = spinax.integrate(free, state0, 0.0, 2.0, saveat=saveat, **rkmk4).ys  # compiled above
    data = Observations(ts, observed.q)  # time first, as integrate returns it
    torque = spinax.BodyTorque(jnp.zeros((N, 3)))
    start = jnp.log(moments * jnp.array([[1.1, 0.95, 1.05]]))
    model = Model(PositiveMoments(start), torque, q0=q0, omega0=omega0)
    options = dict(steps=0, stages=1, polish_steps=8, progress=False, **rkmk4)
    options["stepsize_controller"] = dfx.ConstantStepSize()
    ref = fit(model, data, **options).model.inertia.diagonal()
    got = fit(jax.device_put(model, by_body), jax.device_put(data, by_body), **options)
    fitted = got.model.inertia.diagonal()
    report["fit"] = {
        "difference": float(jnp.max(jnp.abs(fitted - ref))),
        "recovery": float(jnp.max(jnp.abs(shape(fitted) / shape(moments) - 1))),
        **spread(fitted),
    }
json.dump(report, sys.stdout)

"""What users would otherwise pick, on the throughput scene (free bodies, I = (1, 2, 3)).

Each ``make_*`` takes the scene's initial arrays ``q0 (N, 4)``, ``ω0 (N, 3)`` (numpy, in the
dtype to measure), the moments, the step and the step count, and returns a zero-argument
callable that runs the whole integration once and returns its final arrays.
"""

from collections.abc import Callable

import numpy as np

MOMENTS = (1.0, 2.0, 3.0)


def _rhs(y, moments, torque=(0.0, 0.0, 0.0)) -> tuple:
    """``(q̇, ω̇)`` as seven components from the seven components ``y = (q0..q3, ω1..ω3)``
    (arrays of any module) under a constant body torque (default none)."""
    q0, q1, q2, q3, w1, w2, w3 = y
    i1, i2, i3 = moments
    t1, t2, t3 = torque
    return (
        0.5 * (-q1 * w1 - q2 * w2 - q3 * w3),
        0.5 * (q0 * w1 + q2 * w3 - q3 * w2),
        0.5 * (q0 * w2 + q3 * w1 - q1 * w3),
        0.5 * (q0 * w3 + q1 * w2 - q2 * w1),
        ((i2 - i3) * w2 * w3 + t1) / i1,
        ((i3 - i1) * w3 * w1 + t2) / i2,
        ((i1 - i2) * w1 * w2 + t3) / i3,
    )


def _rhs7(y, moments, xp, torque=(0.0, 0.0, 0.0)):
    """``_rhs`` on a ``(..., 7)`` state of array module ``xp``."""
    return xp.stack(_rhs(tuple(y[..., i] for i in range(7)), moments, torque), axis=-1)


def make_numpy_rk4(q0, w0, dt, steps) -> Callable:
    """Vectorised numpy RK4 over the batch, q renormalised each step."""
    y0 = np.concatenate([q0, w0], axis=-1)

    def run():
        y = y0.copy()
        for _ in range(steps):
            k1 = _rhs7(y, MOMENTS, np)
            k2 = _rhs7(y + (dt / 2) * k1, MOMENTS, np)
            k3 = _rhs7(y + (dt / 2) * k2, MOMENTS, np)
            k4 = _rhs7(y + dt * k3, MOMENTS, np)
            y = y + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            y[:, :4] /= np.linalg.norm(y[:, :4], axis=-1, keepdims=True)
        return y

    return run


def make_scipy(q0, w0, dt, steps) -> Callable:
    """``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-8, atol 1e-10) body after body over the
    same time span (its steps are adaptive; throughput counts the equivalent fixed steps)."""
    from scipy.integrate import solve_ivp

    y0 = np.concatenate([q0, w0], axis=-1)
    span = (0.0, dt * steps)

    def run():
        return [
            solve_ivp(
                lambda t, y: _rhs7(y, MOMENTS, np), span, y, method="DOP853", rtol=1e-8, atol=1e-10
            ).y[:, -1]
            for y in y0
        ]

    return run


def _diffrax_rk4(y0, dt, steps, torque=(0.0, 0.0, 0.0)):
    import diffrax as dfx
    import jax.numpy as jnp

    class TableauRK4(dfx.AbstractERK):
        """Kutta's RK4 through diffrax's Butcher-tableau machinery (what plain diffrax runs)."""

        tableau = dfx.ButcherTableau(
            c=np.array([1 / 2, 1 / 2, 1]),
            b_sol=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
            b_error=np.array([1 / 6, 1 / 3 - 1, 1 / 3, 1 / 6]),
            a_lower=(np.array([1 / 2]), np.array([0, 1 / 2]), np.array([0, 0, 1])),
        )
        interpolation_cls = dfx.ThirdOrderHermitePolynomialInterpolation.from_k

        def order(self, terms):
            return 4

    term = dfx.ODETerm(lambda t, y, args: _rhs7(y, MOMENTS, jnp, torque))
    return dfx.diffeqsolve(
        term,
        TableauRK4(),
        0.0,
        dt * steps,
        dt,
        y0,
        saveat=dfx.SaveAt(t1=True),
        stepsize_controller=dfx.ConstantStepSize(),
        max_steps=steps,
    ).ys


def make_diffrax_batched(q0, w0, dt, steps, torque=(0.0, 0.0, 0.0)) -> Callable:
    """One ``diffeqsolve`` of diffrax's RK4 tableau machinery (a ``diffrax.AbstractERK``) on one
    ``(N, 7)`` state, ``ConstantStepSize``, ``SaveAt(t1=True)``, under a constant body torque.
    No renormalisation (plain diffrax): slightly less work than renormalised RK4 does."""
    import jax
    import jax.numpy as jnp

    y0 = jnp.asarray(np.concatenate([q0, w0], axis=-1))
    run = jax.jit(lambda y: _diffrax_rk4(y, dt, steps, torque))
    return lambda: run(y0)


def make_jax_loop(q0, w0, dt, steps, torque=(0.0, 0.0, 0.0)) -> Callable:
    """RK4 as a researcher would write it in plain JAX: ``lax.fori_loop`` over the steps, the
    state as seven ``(N,)`` arrays, the moments and torque as compile-time constants, ``q``
    renormalised each step; no diffrax, no spinax. The floor that XLA's code for this
    arithmetic sets on this machine."""
    import jax
    import jax.numpy as jnp

    y0 = tuple(jnp.asarray(x) for x in np.concatenate([q0, w0], axis=-1).T)
    f = lambda y: _rhs(y, MOMENTS, torque)
    shift = lambda y, k, c: tuple(a + c * b for a, b in zip(y, k, strict=True))

    def step(_, y):
        k1 = f(y)
        k2 = f(shift(y, k1, dt / 2))
        k3 = f(shift(y, k2, dt / 2))
        k4 = f(shift(y, k3, dt))
        y = tuple(
            a + (dt / 6) * (b + 2 * c + 2 * d + e)
            for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)
        )
        norm = jax.lax.rsqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2 + y[3] ** 2)
        return tuple(x * norm for x in y[:4]) + y[4:]

    run = jax.jit(lambda y: jax.lax.fori_loop(0, steps, step, y))
    return lambda: run(y0)


def make_diffrax_vmap(q0, w0, dt, steps) -> Callable:
    """``jax.vmap`` over one-body ``diffeqsolve`` calls (RK4 tableau, (7,) state each)."""
    import jax
    import jax.numpy as jnp

    y0 = jnp.asarray(np.concatenate([q0, w0], axis=-1))
    run = jax.jit(jax.vmap(lambda y: _diffrax_rk4(y, dt, steps)))
    return lambda: run(y0)


def make_numba(method: str, q0, w0, dt, steps) -> Callable:
    """The blocked numba loop of ``method`` ("rk4" or "no_squish"), 2 threads on this machine."""
    from ._numba_kernels import kernels

    rk4, no_squish = kernels()
    kernel = rk4 if method == "rk4" else no_squish
    y0 = np.ascontiguousarray(np.concatenate([q0, w0], axis=-1).T)
    moments = np.asarray(MOMENTS, dtype=y0.dtype)

    def run():
        y = y0.copy()
        kernel(y, moments, y0.dtype.type(dt), steps)
        return y

    return run


def make_jax_md(q0, w0, dt, steps) -> Callable | None:
    """jax-md's rigid-body NVE (velocity Verlet + NO_SQUISH) on free bodies, or None when
    jax-md does not import. Bodies are single point masses with the moments given directly."""
    try:
        from jax_md import quantity, rigid_body, simulate, space
    except Exception:  # any import failure means "not available"
        return None
    import jax
    import jax.numpy as jnp

    n = q0.shape[0]
    displacement, shift = space.free()
    moments = jnp.broadcast_to(jnp.asarray(MOMENTS, dtype=q0.dtype), (n, 3))
    mass = rigid_body.RigidBody(jnp.ones((n,), q0.dtype), moments)
    position = rigid_body.RigidBody(
        jnp.zeros((n, 3), q0.dtype), rigid_body.Quaternion(jnp.asarray(q0))
    )
    energy = lambda body, **kwargs: jnp.zeros((), q0.dtype)
    init, apply = simulate.nve(energy, shift, dt)
    state = init(jax.random.PRNGKey(0), position, mass=mass, kT=0.0)
    angular = rigid_body.angular_momentum_to_conjugate_momentum(
        position.orientation, moments * jnp.asarray(w0)
    )
    state = state.set(momentum=rigid_body.RigidBody(jnp.zeros((n, 3), q0.dtype), angular))
    del quantity, displacement
    run = jax.jit(lambda s: jax.lax.fori_loop(0, steps, lambda i, s: apply(s), s))
    return lambda: run(state)

"""Throughput: particle-steps per second of spinax and its peers, side by side in one run.

Scene: ``spinax.scenes.free_asymmetric(N)`` (I = (1, 2, 3), random q0, ω ∈ [−2π, 2π]³),
fixed step dt = 1e-3. Particle-steps/s = N × steps / steady wall time (median of 3, compile
excluded and reported apart). Memory: XLA's buffer assignment for JAX runs, tracemalloc's peak
for numpy/scipy/numba.
"""

import platform
import subprocess
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from .. import scenes
from .._integrate import integrate
from ..solvers import Renormalise
from ..fast import integrate_fixed
from ..models import PrincipalMoments, RigidBody, State
from ..solvers import RK4, NoSquish
from . import _peers
from ._report import markdown_table, progress, write_text
from ._timing import timed, traced_bytes, xla_bytes

DT = 1e-3
SIZES = (1, 1_000, 10_000, 100_000)
FAST = "spinax.fast.integrate_fixed"
GENERAL = "spinax.integrate (diffeqsolve, batched State)"
DIFFRAX = "diffrax RK4 tableau, one batched (N, 7) state"
VMAP = "diffrax RK4 tableau, vmap over diffeqsolve"
NUMPY = "numpy vectorised RK4"
SCIPY = "scipy solve_ivp DOP853 1e-8, loop over bodies"
NUMBA = "numba, blocked, fastmath, 2 threads"
JAX_MD = "jax-md rigid-body NVE (velocity Verlet + NO_SQUISH)"


def _steps(n: int, budget: float) -> int:
    return int(max(10, min(20_000, budget // n)))


def _state(n: int, dtype) -> tuple[RigidBody, State]:
    scene = scenes.free_asymmetric(n)
    state = State(scene.state0.q.astype(dtype), scene.state0.omega.astype(dtype))
    body = RigidBody(PrincipalMoments(jnp.asarray(_peers.MOMENTS, dtype)))
    return body, state


def _spinax_runs(method: str, n: int, dtype, steps: int):
    body, state = _state(n, dtype)
    solver = Renormalise(RK4()) if method == "rk4" else NoSquish()
    t1 = DT * steps

    def fast():
        return integrate_fixed(body, state, 0.0, t1, DT, method=method)[1]

    def general():
        return integrate(body, state, 0.0, t1, DT, solver=solver, max_steps=steps, fast=False).ys

    memory = {
        FAST: lambda: xla_bytes(
            lambda s: integrate_fixed(body, s, 0.0, t1, DT, method=method)[1], state
        ),
        GENERAL: lambda: xla_bytes(
            lambda s: (
                integrate(body, s, 0.0, t1, DT, solver=solver, max_steps=steps, fast=False).ys
            ),
            state,
        ),
    }
    return {FAST: fast, GENERAL: general}, memory


def measure(
    sizes=SIZES,
    budget: float = 2e6,
    dtypes=(jnp.float64, jnp.float32),
    general_max: int = 100_000,
    peers=None,
):
    """Rows ``(implementation, method, dtype, N, steps, rate, compile_s, memory_bytes, note)``.

    ``peers``: names of the implementations to run (default all that are available).
    """
    rows = []
    cases = [(n, d, m) for n in sizes for d in dtypes for m in ("rk4", "no_squish")]
    for n, dtype, method in progress(cases, "throughput"):
        steps = _steps(n, budget)
        dname = jnp.dtype(dtype).name
        runs, memory = _spinax_runs(method, n, dtype, steps)
        if n > general_max or dtype != jnp.float64:
            runs.pop(GENERAL)
        scene = scenes.free_asymmetric(n)
        q0 = np.asarray(scene.state0.q, dtype=dname)
        w0 = np.asarray(scene.state0.omega, dtype=dname)
        if method == "rk4":
            runs[DIFFRAX] = _peers.make_diffrax_batched(q0, w0, DT, steps)
            memory[DIFFRAX] = lambda q0=q0, w0=w0, steps=steps: xla_bytes(
                lambda y: _peers._diffrax_rk4(y, DT, steps), jnp.concatenate([q0, w0], -1)
            )
            if dtype == jnp.float64 and n <= general_max:
                runs[VMAP] = _peers.make_diffrax_vmap(q0, w0, DT, steps)
                runs[NUMPY] = _peers.make_numpy_rk4(q0, w0, DT, steps)
                memory[NUMPY] = lambda run=runs[NUMPY]: traced_bytes(run)
            if dtype == jnp.float64 and n == sizes[0]:
                bodies = min(8, int(sizes[-1]))
                small = scenes.free_asymmetric(bodies)
                runs[SCIPY] = _peers.make_scipy(
                    np.asarray(small.state0.q),
                    np.asarray(small.state0.omega),
                    DT,
                    _steps(1, budget),
                )
        wanted = lambda name: peers is None or name in peers
        if method == "no_squish" and dtype == jnp.float64 and wanted(JAX_MD):
            made = _jax_md(q0, w0, steps)
            if made is not None:
                runs[JAX_MD] = made
        if dtype == jnp.float64 and wanted(NUMBA):
            numba = _numba(method, q0, w0, steps)
            if numba is not None:
                runs[NUMBA] = numba
                memory[NUMBA] = lambda run=numba: traced_bytes(run)
        for name, run in runs.items():
            if peers is not None and name not in peers:
                continue
            count, count_steps, note = n, steps, ""
            if name == SCIPY:
                count, count_steps = min(8, int(sizes[-1])), _steps(1, budget)
                note = f"{count} bodies, adaptive; per equivalent dt = {DT} step"
            try:
                timing, _ = timed(run)
            except Exception as error:  # a failing peer is reported, not fatal
                rows.append(
                    (
                        name,
                        method,
                        dname,
                        count,
                        count_steps,
                        float("nan"),
                        float("nan"),
                        None,
                        f"failed: {error}"[:120],
                    )
                )
                continue
            size = memory.get(name, lambda: None)()
            rate = count * count_steps / timing.run
            rows.append((name, method, dname, count, count_steps, rate, timing.compile, size, note))
    return rows


def _jax_md(q0, w0, steps):
    try:
        return _peers.make_jax_md(q0, w0, DT, steps)
    except Exception:  # jax-md's API moves; report it as unavailable
        return None


def _numba(method, q0, w0, steps):
    try:
        return _peers.make_numba(method, q0, w0, DT, steps)
    except ImportError:
        return None


def ratios(rows) -> list[tuple]:
    """``(method, dtype, N, fast/diffrax, fast/numba)`` for every size measured."""
    rate = {(r[0], r[1], r[2], r[3]): r[5] for r in rows}
    out = []
    for (name, method, dtype, n), value in rate.items():
        if name != FAST:
            continue
        peer = DIFFRAX if method == "rk4" else GENERAL
        against = rate.get((peer, method, dtype, n), float("nan"))
        numba = rate.get((NUMBA, method, dtype, n), float("nan"))
        out.append((method, dtype, n, peer, value / against, value / numba))
    return out


def machine() -> str:
    """``lscpu | head`` (or the platform string) and the load average, for the report."""
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        lines = "\n".join(text.splitlines()[:15])
    except (OSError, subprocess.CalledProcessError):
        lines = platform.platform()
    try:
        load = Path("/proc/loadavg").read_text().split()[:3]
        lines += f"\nload average at the end of the run: {' '.join(load)}"
    except OSError:
        pass
    return lines + f"\njax {jax.__version__}, backend {jax.default_backend()}"


def run(out: Path, quick: bool, sizes=None, peers=None, extras: bool = True) -> list[Path]:
    """Measure and write ``throughput.md`` (tables, ratios, machine) to ``out``.

    ``extras``: also the compile-time and backpropagation-memory reports.
    """
    from ._compile_memory import backprop_report, compile_report

    sizes = sizes or ((1, 100, 1000) if quick else SIZES)
    rows = measure(sizes=sizes, budget=2e4 if quick else 2e6, peers=peers)
    header = (
        "implementation",
        "method",
        "dtype",
        "N",
        "steps",
        "particle-steps/s",
        "compile (s)",
        "memory (MB)",
        "note",
    )
    table = markdown_table(
        header,
        [
            (*r[:5], float(r[5]), float(r[6]), "" if r[7] is None else float(r[7] / 1e6), r[8])
            for r in rows
        ],
    )
    ratio_table = markdown_table(
        ("method", "dtype", "N", "against", "fast / against", "fast / numba"),
        [(m, d, n, p, float(a), float(b)) for m, d, n, p, a, b in ratios(rows)],
    )
    for m, d, n, _, a, b in ratios(rows):
        peer = "diffrax" if m == "rk4" else "general"
        print(f"{m:9s} {d:7s} N={n:<7d} fast/{peer} = {a:6.2f}x   fast/numba = {b:5.2f}x")
    extras = (
        compile_report(bodies=100 if quick else 10_000)
        + backprop_report(steps=(100, 1000) if quick else (10_000, 100_000))
        if extras
        else ""
    )
    text = (
        "# Throughput\n\n"
        + __doc__.split("\n\n", 1)[1]
        + "\n"
        + table
        + "\n## Ratios\n\n"
        + ratio_table
        + "\n"
        + extras
        + "\n## Machine\n\n```\n"
        + machine()
        + "\n```\n"
    )
    return [write_text(out, "throughput.md", text)]

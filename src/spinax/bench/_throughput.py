"""Throughput: particle-steps per second of every spinax solver and of its peers, in one run.

Particle-steps/s = N × steps / steady wall time (median of 3 calls, compile excluded and
reported apart), fixed step dt = 1e-3, float64 unless a row says otherwise.

* **Solvers**: N bodies with I = (1, 2, 3) each, random q0, ω0 ∈ [−2π, 2π]³, under a constant
  body torque T^B = (0.5, −0.2, 0.3), I and T given once for all bodies (shape (3,), as the
  baseline and the peers have them; one extra row gives them per body, shape (N, 3), the price
  of reading them every step); every fixed-step spinax solver through plain
  `spinax.integrate`, inside the caller's own `jax.jit` with no compiler options, and as its
  own `step` alone in a `lax.fori_loop` (no diffrax loop, no saving: the ceiling that XLA's
  code for the scheme's arithmetic sets), as a ratio to one batched plain-diffrax RK4
  `diffeqsolve` (diffrax's Butcher-tableau machinery on one (N, 7) array, same torque)
  measured in the same run. The solver table is measured twice
  and each row, the baseline included (measured before the first round and after each), keeps
  its faster round: a slow period of a shared machine outlasts a row.
* **Peers**: the same bodies torque-free: renormalised RK4 and
  NO_SQUISH through `spinax.integrate` against the numba blocked loops (the hardware anchor),
  RK4 hand-written in plain JAX (`lax.fori_loop` on seven arrays: what XLA makes of the
  arithmetic alone), numpy, `vmap` over `diffeqsolve`, jax-md and scipy.
"""

import platform
import subprocess
from collections.abc import Callable
from pathlib import Path

import diffrax as dfx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np

from .. import scenes, solvers
from .._integrate import integrate
from ..dynamics import RigidBodyTerm
from ..models import BodyTorque, ComponentState, Langevin, PrincipalMoments, RigidBody, State
from . import _peers, _stepper
from ._dtype import as_dtype
from ._report import markdown_table, write_text
from ._timing import timed

DT = 1e-3
TORQUE = (0.5, -0.2, 0.3)
SOLVER_SIZES = (10_000,)
PEER_SIZES = (1_000, 10_000, 100_000)
BASELINE = "diffrax RK4 tableau, one batched (N, 7) state"
RK4 = "spinax.integrate(Renormalise(RK4()))"
NO_SQUISH = "spinax.integrate(NoSquish())"
VMAP = "diffrax RK4 tableau, vmap over diffeqsolve"
NUMPY = "numpy vectorised RK4"
PER_BODY = "Renormalise(RK4), I and torque per body"
JAX_LOOP = "plain JAX RK4, lax.fori_loop on 7 arrays"
SCIPY = "scipy solve_ivp DOP853 1e-8, loop over bodies"
NUMBA = "numba, blocked, fastmath, 2 threads"
JAX_MD = "jax-md rigid-body NVE (velocity Verlet + NO_SQUISH)"
STEP_ALONE = "step alone, fori_loop"
LANGEVIN = "LangevinSplitting (Langevin bath)"


def fixed_step_solvers() -> dict[str, Callable[[], dfx.AbstractSolver]]:
    """A factory for every solver ``spinax.solvers`` exports, by name (RK4 renormalised, as it
    is used)."""
    out = {}
    for name in sorted(dir(solvers)):
        cls = getattr(solvers, name)
        if not (isinstance(cls, type) and issubclass(cls, dfx.AbstractSolver)):
            continue
        if name.startswith("Abstract") or name == "Renormalise" or hasattr(cls, "bath_type"):
            continue  # the heat-bath solvers run with a bath and a key: ``_langevin_runs``
        if name == "RK4":
            out["Renormalise(RK4)"] = lambda: solvers.Renormalise(solvers.RK4())
        else:
            out[name] = cls
    return out


def _bodies(n: int) -> tuple[RigidBody, RigidBody, State]:
    """``(shared, per_body, state0)``: N bodies with I = (1, 2, 3) and a constant body torque,
    the parameters given once (shape (3,), as the peers and the baseline have them) or once per
    body (shape (N, 3)); the initial state of ``spinax.scenes.free_asymmetric(n)``."""
    state0 = scenes.free_asymmetric(n).state0
    shared = RigidBody(
        PrincipalMoments(jnp.asarray(_peers.MOMENTS)), BodyTorque(jnp.asarray(TORQUE))
    )
    per_body = jtu.tree_map(lambda x: jnp.broadcast_to(x, (n, 3)), shared)
    return shared, per_body, state0


def _report(rows: list, row: tuple) -> None:
    """Keep ``row`` and print it at once (a long run shows its progress row by row)."""
    rows.append(row)
    _show(*row[:4])


def _show(name: str, where: str, n: int, rate: float) -> None:
    print(f"  {name:38s} {where:24s} N={n:<7d} {rate / 1e6:8.2f} M/s", flush=True)


def _time(fn) -> tuple[float, float]:
    timing, _ = timed(fn)
    return timing.run, timing.compile


def solver_rows(sizes=SOLVER_SIZES, steps: int = 200, names=None, rounds: int = 2) -> list[tuple]:
    """Rows ``(solver, how, N, rate, compile_s)``: the baseline, then each solver run by
    ``integrate`` itself and inside a caller's ``jax.jit`` (no compiler options).

    The whole table is measured ``rounds`` times and each row keeps its fastest round (the
    baseline too, measured before the first round and after each): a slow period of a shared
    machine lasts seconds to minutes, longer than one row, so it would otherwise set a row's
    ratio by when it ran. Compile times are the first round's.
    """
    rows = []
    for n in sizes:
        body, per_body, state = _bodies(n)
        q0, w0 = np.asarray(state.q), np.asarray(state.omega)
        baseline = _peers.make_diffrax_batched(q0, w0, DT, steps, TORQUE)
        wall, compile_s = _time(baseline)
        _report(rows, (BASELINE, "jax.jit", n, n * steps / wall, compile_s))
        runs = {}
        for name, make in fixed_step_solvers().items():
            if names is None or name in names:
                runs.update(_solver_runs(name, make(), body, state, steps))
                if name == "Renormalise(RK4)":
                    runs.update(_solver_runs(PER_BODY, make(), per_body, state, steps))
        if names is None or LANGEVIN in names:
            runs.update(_langevin_runs(body, state, steps))
        best = {}
        for round_ in range(rounds):
            for key, fn in runs.items():
                wall, compile_s = _time(fn)
                rate = n * steps / wall
                _show(*key, n, rate)
                old = best.get(key, (0.0, compile_s))
                best[key] = (max(old[0], rate), old[1])
            wall, _ = _time(baseline)
            again = f"jax.jit, again after round {round_ + 1}"
            _report(rows, (BASELINE, again, n, n * steps / wall, 0.0))
        rows.extend((*key, n, rate, compile_s) for key, (rate, compile_s) in best.items())
    return rows


def _solver_runs(name, solver, body, state, steps) -> dict:
    """``{(name, how): run}``: ``solver`` through ``integrate``, inside a caller's jit, and its
    own ``step`` alone in a ``lax.fori_loop`` (no diffrax loop, no saving: what XLA makes of
    the scheme's arithmetic, the ceiling for the other two)."""

    def run(body, state):
        return integrate(body, state, 0.0, DT * steps, DT, solver=solver).ys

    @jax.jit
    def step_alone(body, state):
        terms, y0 = RigidBodyTerm(body), ComponentState.from_state(state)
        t0, h = jnp.zeros((), y0.omega[0].dtype), jnp.asarray(DT, y0.omega[0].dtype)
        solver_state0 = solver.init(terms, t0, t0 + h, y0, None)

        def one(i, carry):
            y, solver_state = carry
            t = t0 + i * h
            y, _, _, solver_state, _ = solver.step(
                terms, t, t + h, y, None, solver_state, jnp.asarray(False)
            )
            return y, solver_state

        return jax.lax.fori_loop(0, steps, one, (y0, solver_state0))[0]

    return {
        (name, how): (lambda fn=fn: fn(body, state))
        for how, fn in (
            ("spinax.integrate", run),
            ("inside the caller's jit", jax.jit(run)),
            (STEP_ALONE, step_alone),
        )
    }


def _langevin_runs(body, state, steps) -> dict:
    """``{(LANGEVIN, how): run}``: the same bodies in a ``spinax.Langevin`` bath (principal
    friction, so the OU step is elementwise) through ``integrate``'s default bath solver,
    ``LangevinSplitting`` around ``NoSquish``: beside NoSquish's rows, the cost of the two OU
    half steps and of drawing six normals per body and step."""
    bath = Langevin(1.0, jnp.array([0.5, 1.0, 2.0]))

    def run(body, state):
        return integrate(body, state, 0.0, DT * steps, DT, bath=bath, key=jax.random.key(0)).ys

    return {
        (LANGEVIN, how): (lambda fn=fn: fn(body, state))
        for how, fn in (("spinax.integrate", run), ("inside the caller's jit", jax.jit(run)))
    }


def dtype_rows(n: int = 10_000, steps: int = 200, names=None, rounds: int = 2) -> list[tuple]:
    """Rows ``(solver, N, float64 rate, float32 rate, float32 / float64)``: every fixed-step
    solver through ``spinax.integrate`` on the solver table's bodies (constant body torque),
    in float64 and in float32 (the same numbers, cast). The two dtypes alternate in each of
    ``rounds`` rounds and each keeps its fastest, so a slow period of the shared machine does
    not set the ratio."""
    rows = []
    body, _, state = _bodies(n)
    inputs = {dtype: as_dtype((body, state), dtype) for dtype in (jnp.float64, jnp.float32)}
    for name, make in fixed_step_solvers().items():
        if names is not None and name not in names:
            continue
        solver, best = make(), {}
        for _ in range(rounds):
            for dtype, (b, s) in inputs.items():
                run = lambda b=b, s=s, m=solver: integrate(b, s, 0.0, DT * steps, DT, solver=m).ys
                best[dtype] = max(best.get(dtype, 0.0), n * steps / _time(run)[0])
        rate64, rate32 = best[jnp.float64], best[jnp.float32]
        rows.append((name, n, rate64, rate32, rate32 / rate64))
        print(f"  {name:38s} float64 {rate64 / 1e6:8.2f}  float32 {rate32 / 1e6:8.2f} M/s "
              f"({rate32 / rate64:.2f}x)", flush=True)  # fmt: skip
    return rows


DTYPE_HEADER = ("solver", "N", "float64 (particle-steps/s)", "float32", "float32 / float64")


def solver_ratios(rows) -> list[tuple]:
    """``(solver, how, N, rate, rate / baseline)``, against the faster of the baseline's two
    measurements (before and after the solvers: one slow moment of the machine must not
    inflate every ratio)."""
    base = {}
    for r in rows:
        if r[0] == BASELINE:
            base[r[2]] = max(base.get(r[2], 0.0), r[3])
    return [(*r[:4], r[3] / base[r[2]]) for r in rows if r[0] != BASELINE]


def peer_rows(sizes=PEER_SIZES, budget: float = 2e6, peers=None) -> list[tuple]:
    """Rows ``(implementation, method, N, rate, compile_s)`` on the torque-free scene."""
    rows = []
    wanted = lambda name: peers is None or name in peers
    for n in sizes:
        steps = int(max(10, min(20_000, budget // n)))
        for (name, method), run in _peer_runs(n, steps, wanted).items():
            if wanted(name):
                wall, compile_s = _time(run)
                _report(rows, (name, method, n, n * steps / wall, compile_s))
        if wanted(SCIPY) and n == sizes[0]:
            bodies, steps = 8, 200
            small = scenes.free_asymmetric(bodies)
            run = _peers.make_scipy(
                np.asarray(small.state0.q), np.asarray(small.state0.omega), DT, steps
            )
            wall, compile_s = _time(run)
            _report(rows, (SCIPY, "dop853", bodies, bodies * steps / wall, compile_s))
    return rows


def _peer_runs(n: int, steps: int, wanted) -> dict:
    """``{(implementation, method): run}`` on ``n`` free bodies over ``steps`` steps."""
    torqued, _, state = _bodies(n)
    body = RigidBody(torqued.inertia)  # torque-free
    q0, w0 = np.asarray(state.q), np.asarray(state.omega)

    def spinax_run(solver):
        return lambda: integrate(body, state, 0.0, DT * steps, DT, solver=solver).ys

    runs = {
        (RK4, "rk4"): spinax_run(solvers.Renormalise(solvers.RK4())),
        (NO_SQUISH, "no_squish"): spinax_run(solvers.NoSquish()),
        (BASELINE, "rk4"): _peers.make_diffrax_batched(q0, w0, DT, steps),
        (JAX_LOOP, "rk4"): _peers.make_jax_loop(q0, w0, DT, steps),
    }
    if n <= 10_000:
        runs[(VMAP, "rk4")] = _peers.make_diffrax_vmap(q0, w0, DT, steps)
        runs[(NUMPY, "rk4")] = _peers.make_numpy_rk4(q0, w0, DT, steps)
    if wanted(NUMBA):
        for method in ("rk4", "no_squish"):
            numba = _optional(lambda m=method: _peers.make_numba(m, q0, w0, DT, steps))
            if numba is not None:
                runs[(NUMBA, method)] = numba
    if wanted(JAX_MD):
        made = _optional(lambda: _peers.make_jax_md(q0, w0, DT, steps))
        if made is not None:
            runs[(JAX_MD, "no_squish")] = made
    return runs


def _optional(make):
    """``make()``, or None when the peer is not installed or its API moved."""
    try:
        return make()
    except Exception:
        return None


def peer_ratios(rows) -> list[tuple]:
    """``(method, N, spinax rate, peer, spinax / peer)`` for each peer measured."""
    rate = {(r[0], r[1], r[2]): r[3] for r in rows}
    out = []
    for (name, method, n), value in rate.items():
        ours = rate.get((RK4 if method == "rk4" else NO_SQUISH, method, n))
        if ours is None or name in (RK4, NO_SQUISH):
            continue
        out.append((method, n, ours, name, ours / value))
    return out


def speed_brief(ratios, peers) -> str:
    """``docs/speed.md``'s tables: each solver's rates in one row at the largest N, fastest
    first (a dash where a way of running it was not measured), and spinax's ratio to each peer
    at the N measured nearest 10,000."""
    n = max(r[2] for r in ratios)
    rates = {(name, how): (rate, ratio) for name, how, size, rate, ratio in ratios if size == n}
    hows = ("spinax.integrate", "inside the caller's jit", STEP_ALONE)
    names = sorted({name for name, _ in rates}, key=lambda name: -rates[name, hows[0]][0])
    cell = lambda name, how: float(rates[name, how][0]) if (name, how) in rates else "–"
    solver_table = markdown_table(
        ("solver", "`spinax.integrate`", "inside your `jax.jit`", "step alone", "/ diffrax RK4"),
        [
            (name, *(cell(name, how) for how in hows), float(rates[name, hows[0]][1]))
            for name in names
        ],
    )
    m = min({r[1] for r in peers}, key=lambda size: abs(size - 10_000))
    peer_table = markdown_table(
        ("method", "spinax (particle-steps/s)", "peer", "spinax / peer"),
        [(method, float(a), peer, float(b)) for method, size, a, peer, b in peers if size == m],
    )
    return (
        f"### Solvers, N = {n}, constant body torque\n\nParticle-steps/s; the last column is "
        "`spinax.integrate` over one batched plain-diffrax RK4 `diffeqsolve` in the same run.\n\n"
        f"{solver_table}\n### Peers, N = {m}, torque-free\n\n{peer_table}"
    )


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


def run(
    out: Path, quick: bool, solver_sizes=None, peer_sizes=None, peers=None, extras: bool = True
) -> list[Path]:
    """Measure and write ``throughput.md`` (tables, ratios, machine) to ``out``, printing each
    row as it is measured.

    ``extras``: also the compile-time and backpropagation-memory reports.
    """
    from ._compile_memory import backprop_report, compile_report

    print("solvers (constant body torque):", flush=True)
    solver_table = solver_rows(
        solver_sizes or ((100,) if quick else SOLVER_SIZES), steps=20 if quick else 200
    )
    print("float32 against float64 (spinax.integrate):", flush=True)
    dtype_table = dtype_rows(100 if quick else 10_000, steps=20 if quick else 200)
    print("Stepper loop against integrate:", flush=True)
    stepper_table = _stepper.measure(n=100 if quick else 10_000, steps=20 if quick else 200)
    for name, rate in stepper_table:
        print(f"  {name:38s} {rate / 1e6:8.2f} M/s", flush=True)
    print("peers (torque-free):", flush=True)
    peer_table = peer_rows(
        peer_sizes or ((100,) if quick else PEER_SIZES), budget=2e4 if quick else 2e6, peers=peers
    )
    ratios = solver_ratios(solver_table)
    for name, how, n, _, ratio in ratios:
        print(f"{name:28s} {how:24s} N={n:<7d} / plain diffrax RK4 = {ratio:6.2f}x")
    for method, n, _, peer, ratio in peer_ratios(peer_table):
        print(f"{method:9s} N={n:<7d} spinax / {peer} = {ratio:6.2f}x")
    extras = (
        compile_report(bodies=100 if quick else 10_000)
        + backprop_report(steps=(100, 1000) if quick else (10_000, 100_000))
        if extras
        else ""
    )
    header = ("implementation", "how", "N", "particle-steps/s", "compile (s)")
    text = (
        "# Throughput\n\n"
        + __doc__.split("\n\n", 1)[1]
        + "\n## Solvers\n\n"
        + markdown_table(
            ("solver", "how", "N", "particle-steps/s", "/ plain diffrax RK4"),
            [(a, b, c, float(d), float(e)) for a, b, c, d, e in ratios],
        )
        + "\nBaseline and compile times:\n\n"
        + markdown_table(header, [(*r[:3], float(r[3]), float(r[4])) for r in solver_table])
        + "\n## float32 against float64\n\n"
        + dtype_rows.__doc__.split(": ", 1)[1].replace("\n    ", " ").strip()
        + "\n\n"
        + markdown_table(
            DTYPE_HEADER, [(a, b, float(c), float(d), float(e)) for a, b, c, d, e in dtype_table]
        )
        + "\n## Stepper loop against integrate\n\n"
        + _stepper.__doc__.split("\n\n", 1)[1]
        + "\n"
        + markdown_table(("run", "particle-steps/s"), [(a, float(b)) for a, b in stepper_table])
        + "\n## Peers\n\n"
        + markdown_table(
            ("implementation", "method", "N", "particle-steps/s", "compile (s)"),
            [(*r[:3], float(r[3]), float(r[4])) for r in peer_table],
        )
        + "\n## Ratios to the peers\n\n"
        + markdown_table(
            ("method", "N", "spinax (particle-steps/s)", "peer", "spinax / peer"),
            [(m, n, float(a), p, float(b)) for m, n, a, p, b in peer_ratios(peer_table)],
        )
        + "\n"
        + extras
        + "\n## Machine\n\n```\n"
        + machine()
        + "\n```\n"
    )
    brief = speed_brief(ratios, peer_ratios(peer_table))
    return [write_text(out, "throughput.md", text), write_text(out, "speed_brief.md", brief)]

"""``spinax demo``: tumbling bricks, the intermediate-axis flip, three solvers vs the exact flow.

Four bodies with principal moments (1, 2, 3) kg m² spin at about 2 rad/s near the axes of least,
intermediate and greatest moment, and one tumbles generically. The body near the intermediate
axis flips over again and again (the Dzhanibekov / tennis-racket effect); the others wobble.
The exact solution (``spinax.exact.free_motion``: Jacobi elliptic functions) is the reference
for an adaptive Runge-Kutta method (renormalised Tsit5), a Lie-group method (RKMK4) and a DEM
scheme (Spiral, del Valle et al. 2024) at a fixed step.
"""

import sys
import time
from pathlib import Path

import numpy as np

MOMENTS = (1.0, 2.0, 3.0)
OMEGA0 = ((2.0, 0.01, 0.01), (0.01, 2.0, 0.01), (0.01, 0.01, 2.0), (1.0, 1.5, 0.5))
LABELS = (
    "near axis 1 (least moment)",
    "near axis 2 (intermediate: flips)",
    "near axis 3 (greatest moment)",
    "tumbling",
)
FLIPPER = 1
T_END, SAVES, DT = 20.0, 401, 0.01


def _solvers():
    import diffrax as dfx

    from .. import Renormalise, solvers

    return {
        "Tsit5, renormalised (rtol 1e-8)": (Renormalise(dfx.Tsit5()), None),
        f"RKMK4 (dt {DT})": (solvers.RKMK4(), DT),
        f"Spiral, DEM (dt {DT})": (solvers.Spiral(), DT),
    }


def _runs():
    """The exact reference and each solver's run at the saved times, with error measures."""
    import diffrax as dfx
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    from .. import NoTorque, PrincipalMoments, RigidBody, State, analysis, integrate, quaternion

    omega0 = jnp.array(OMEGA0)
    body = RigidBody(PrincipalMoments(jnp.array(MOMENTS)), NoTorque())
    state0 = State(quaternion.identity((len(OMEGA0),), omega0.dtype), omega0)
    ts = jnp.linspace(0.0, T_END, SAVES)
    saveat = dfx.SaveAt(ts=ts)
    exact = integrate(body, state0, 0.0, T_END, saveat=saveat).ys  # the closed form
    e0 = analysis.kinetic_energy(state0, body)[None]  # against the leading time axis
    l0 = analysis.angular_momentum_norm(state0, body)[None]
    rows, runs = [], {}
    for name, (solver, dt) in _solvers().items():
        start = time.perf_counter()
        sol = integrate(body, state0, 0.0, T_END, dt, solver=solver, saveat=saveat)
        ys = jax.block_until_ready(sol.ys)
        seconds = time.perf_counter() - start
        rows.append(
            (
                name,
                int(sol.stats["num_steps"]),
                float(jnp.max(analysis.orientation_error(ys.q, exact.q))),
                float(jnp.max(jnp.abs(analysis.kinetic_energy(ys, body) / e0 - 1))),
                float(jnp.max(jnp.abs(analysis.angular_momentum_norm(ys, body) / l0 - 1))),
                seconds,
            )
        )
        runs[name] = ys
    return body, np.asarray(ts), exact, runs, rows


def _table(rows) -> str:
    head = f"{'solver':34s}{'steps':>7s}{'max angle err':>15s}{'energy drift':>14s}"
    head += f"{'|L| drift':>11s}{'time (s)':>10s}"
    lines = [head, "-" * len(head)]
    for name, steps, angle, energy, momentum, seconds in rows:
        lines.append(
            f"{name:34s}{steps:7d}{angle:15.2e}{energy:14.2e}{momentum:11.2e}{seconds:10.2f}"
        )
    lines.append(
        "max angle err: geodesic angle (rad) to the exact solution, worst body and time; "
        "drifts relative; time includes compilation."
    )
    return "\n".join(lines)


def _flip_times(ts, omega) -> np.ndarray:
    """Times at which the flipping body's ω along the intermediate axis changes sign."""
    w = omega[:, FLIPPER, 1]
    return ts[1:][np.sign(w[1:]) != np.sign(w[:-1])]


def _charts(out: Path, body, ts, exact, runs) -> list[Path]:
    from matplotlib.figure import Figure

    from .. import plot

    stepped = runs[next(iter(k for k in runs if k.startswith("RKMK4")))]
    figure = Figure(figsize=(11, 4), layout="constrained")
    left, right = figure.subplots(1, 2)
    plot.omega(
        ts,
        np.asarray(stepped.omega[:, FLIPPER]),
        reference=np.asarray(exact.omega[:, FLIPPER]),
        ax=left,
        title=f"ω(t) near the intermediate axis: RKMK4 (dt {DT}) vs exact",
    )
    for name, ys in runs.items():
        plot.invariants(ts, ys, body, ax=right, label=f"{name.split(',')[0].split(' (')[0]}: ")
    right.set_title("energy and |L| drift (worst body)")
    paths = [out / "omega.png"]
    figure.savefig(paths[-1], dpi=110)

    figure = Figure(figsize=(11, 3.4), layout="constrained")
    picks = np.linspace(0, np.searchsorted(ts, 12.0), 6).astype(int)
    flips = _flip_times(ts, np.asarray(exact.omega))
    ax = figure.add_subplot()
    plot.triads(
        np.asarray(exact.q[picks, FLIPPER]),
        times=ts[picks],
        ax=ax,
        events={float(t): "flip" for t in flips if ts[picks[0]] <= t <= ts[picks[-1]]},
    )
    ax.set_title(
        "body axes x (red), y (green), z (blue) of the flipping body; at the flip (dashed) "
        "ω_y changes sign and the y axis turns over"
    )
    paths.append(out / "triads.png")
    figure.savefig(paths[-1], dpi=110)

    figure = Figure(figsize=(5, 5), layout="constrained")
    ax = figure.add_subplot(projection="3d")
    plot.polhode(exact, body, ax=ax, labels=[f"body {k}: {x}" for k, x in enumerate(LABELS)])
    ax.set_title(r"polhodes: $L^B/|L|$ on the body-frame sphere")
    paths.append(out / "polhode.png")
    figure.savefig(paths[-1], dpi=110)
    return paths


def _compilation_note() -> str:
    """What the first seconds are: JAX compiling, and whether the programs are cached."""
    import jax

    folder = jax.config.values.get("jax_compilation_cache_dir")
    kept = (
        f"programs that can be kept are cached in {folder}, so a later run compiles less"
        if folder
        else "the compilation cache is off"
    )
    return f"  JAX compiles each computation on its first call (seconds each); {kept}"


def run_demo(out: str) -> int:
    """The ``spinax demo`` command; returns the exit status."""
    from ..io import save_trajectory

    out_dir = Path(out)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        print(f"spinax demo: cannot create {out_dir}: {error.strerror}", file=sys.stderr)
        return 1
    print(f"spinax demo: {len(OMEGA0)} bodies, moments {MOMENTS} kg m², t = 0 .. {T_END:g} s")
    for k, (label, w) in enumerate(zip(LABELS, OMEGA0, strict=True)):
        print(f"  body {k}: ω0 = {w} rad/s, {label}")
    print(_compilation_note())
    body, ts, exact, runs, rows = _runs()
    flips = _flip_times(ts, np.asarray(exact.omega))
    print(f"  body {FLIPPER} flips at t ≈ " + ", ".join(f"{t:.2f}" for t in flips) + " s (exact)")
    table = _table(rows)
    print()
    print(table)
    written = [out_dir / "accuracy.txt", out_dir / "exact.npz"]
    written[0].write_text(table + "\n")
    save_trajectory(written[1], ts, exact.q, exact.omega)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("\ncharts skipped: matplotlib is not installed (pip install 'spinax[plot]')")
    else:
        written += _charts(out_dir, body, ts, exact, runs)
    print()
    for path in written:
        print(f"wrote {path}")
    return 0

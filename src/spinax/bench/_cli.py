"""``python -m spinax.bench BENCHMARK --out DIR [--quick]``: one of ``BENCHMARKS``."""

import argparse
import time
from pathlib import Path

BENCHMARKS = (
    "work-precision",
    "stability",
    "throughput",
    "exact-path",
    "rotation",
    "gradients",
    "float32",
    "compile",
)

# What ``--help`` lists: what each benchmark measures, and about how long a full run takes on
# the 2-core machines that docs/benchmarks.md's boxes name (a shared machine takes longer).
ABOUT = {
    "work-precision": (
        "final orientation and ω error against wall time and torque evaluations per body, "
        "every solver over a range of steps or tolerances, every scene",
        "about 7 min",
    ),
    "stability": (
        "largest stable step against stiffness, energy and |q| drift over 100,000 steps, "
        "Euler angles at gimbal lock against quaternions",
        "under 8 min",
    ),
    "throughput": (
        "particle-steps per second of every fixed-step solver against plain diffrax RK4, "
        "numba, numpy, jax-md and scipy",
        "about 6 min",
    ),
    "exact-path": (
        "integrate's closed form against Renormalise(Tsit5) for 10,000 torque-free bodies, "
        "and one batched state against vmap over diffeqsolve",
        "under 4 min",
    ),
    "rotation": (
        "spinax.Rotation and Slerp against scipy's own on JAX (SCIPY_ARRAY_API=1): 21 "
        "operations on 10^6 rotations, jit, in one process",
        "about 2 min",
    ),
    "gradients": (
        "the gradient battery (every public path under grad, jit(grad), vmap(grad), jacfwd, "
        "jvp against central differences of an independent reference) and what each diffrax "
        "adjoint costs",
        "about 30 min",
    ),
    "float32": (
        "float32 error floors of every fixed-step solver (|q| and energy drift over 10^5 and "
        "10^6 steps, the angle to float64 at t = 10, float32/float64 speed) and of the closed "
        "form",
        "about 30 min",
    ),
    "compile": (
        "first-call (compile + run) time and compiled program size of the closed form's value "
        "and gradient through integrate, each in a fresh process, and their ratio",
        "about 3 min",
    ),
}

_EPILOG = (
    "benchmarks (the time of a full run on a 2-core AMD EPYC; --quick: tiny sizes, a smoke "
    "run):\n"
    + "\n".join(
        f"  {name:15s} {what}" + (f" ({how_long})" if how_long else "")
        for name, (what, how_long) in ABOUT.items()
    )
    + "\n\nEach writes Markdown tables (and PNG charts with matplotlib) into --out; timings "
    "exclude compilation unless a table says otherwise."
)


class _Wrapped(argparse.RawDescriptionHelpFormatter):
    """Keeps the epilog's lines, wrapping each long one under its text column."""

    def _fill_text(self, text, width, indent):
        import textwrap

        lines = []
        for line in text.splitlines():
            hang = " " * (18 if line.startswith("  ") and not line.startswith("   ") else 0)
            lines += textwrap.wrap(line, width, subsequent_indent=hang) or [""]
        return "\n".join(indent + line for line in lines)


def main(argv: list[str] | None = None) -> int:
    """Run one benchmark and write its Markdown tables (and PNG charts) into ``--out``.

    Returns the exit status (0 on success), so ``spinax bench`` can pass it on.
    """
    parser = argparse.ArgumentParser(
        prog="spinax bench",
        description="Speed and accuracy benchmarks of spinax (also python -m spinax.bench).",
        epilog=_EPILOG,
        formatter_class=_Wrapped,
    )
    parser.add_argument("benchmark", choices=BENCHMARKS, metavar="BENCHMARK", help="see below")
    parser.add_argument("--out", type=Path, required=True, help="folder for tables and charts")
    parser.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    parser.add_argument(
        "--dtype",
        choices=("float64", "float32"),
        default="float64",
        help="work-precision only: the dtype the methods step in (default float64)",
    )
    options = parser.parse_args(argv)
    if options.dtype != "float64" and options.benchmark != "work-precision":
        parser.error(f"--dtype applies to work-precision only, not to {options.benchmark}")

    import jax

    jax.config.update("jax_enable_x64", True)
    if options.benchmark == "throughput":
        from ._numba_kernels import enable_wide_vectors

        enable_wide_vectors()
        from ._throughput import run
    elif options.benchmark == "work-precision":
        from ._work_precision import run
    elif options.benchmark == "exact-path":
        from ._exact_path import run
    elif options.benchmark == "rotation":
        from ._rotation import run
    elif options.benchmark == "gradients":
        from ._gradients import run
    elif options.benchmark == "float32":
        from ._float32 import run
    elif options.benchmark == "compile":
        from ._compile_time import run
    else:
        from ._stability import run
    start = time.perf_counter()
    extra = {"dtype": options.dtype} if options.benchmark == "work-precision" else {}
    paths = run(options.out, options.quick, **extra)
    for path in paths:
        print(path)
    print(f"# {options.benchmark}: {time.perf_counter() - start:.0f} s")
    return 0

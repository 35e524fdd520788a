"""``python -m spinax.bench BENCHMARK --out DIR [--quick]``: one of ``BENCHMARKS``."""

import argparse
import time
from pathlib import Path

BENCHMARKS = ("work-precision", "stability", "throughput", "exact-path", "rotation")


def main(argv: list[str] | None = None) -> int:
    """Run one benchmark and write its Markdown tables (and PNG charts) into ``--out``.

    Returns the exit status (0 on success), so ``spinax bench`` can pass it on.
    """
    parser = argparse.ArgumentParser(prog="spinax bench", description=__doc__)
    parser.add_argument("benchmark", choices=BENCHMARKS)
    parser.add_argument("--out", type=Path, required=True, help="folder for tables and charts")
    parser.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    options = parser.parse_args(argv)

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
    else:
        from ._stability import run
    start = time.perf_counter()
    paths = run(options.out, options.quick)
    for path in paths:
        print(path)
    print(f"# {options.benchmark}: {time.perf_counter() - start:.0f} s")
    return 0

"""Benchmarks: work-precision, stability and throughput (layer 7).

``python -m spinax.bench {work-precision,stability,throughput} --out DIR [--quick]`` writes
Markdown tables (and PNG charts when matplotlib is installed) into DIR; ``main(argv)`` is the
same entry point for the ``spinax bench`` command. Benchmarks measure; tests check numbers.
"""

from ._cli import main as main

__all__ = [
    "main",
]

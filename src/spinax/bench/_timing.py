"""Wall-clock timing with compilation kept apart, and peak memory."""

import time
import tracemalloc
from collections.abc import Callable
from typing import Any, NamedTuple

import jax


class Timing(NamedTuple):
    """``first``: the first call (compilation included); ``run``: the median of the later calls."""

    first: float
    run: float

    @property
    def compile(self) -> float:
        """Compilation time, estimated as the first call minus a steady call."""
        return max(self.first - self.run, 0.0)


def timed(fn: Callable[[], Any], repeats: int = 3) -> tuple[Timing, Any]:
    """Call ``fn`` once (compiling), then ``repeats`` times; the median steady wall time."""
    start = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - start
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        runs.append(time.perf_counter() - start)
    runs.sort()
    return Timing(first, runs[len(runs) // 2]), out


def xla_bytes(fn: Callable, *args) -> int | None:
    """Peak device memory of ``jax.jit(fn)(*args)`` from XLA's buffer assignment
    (``compiled.memory_analysis()``: arguments + outputs + temporaries − aliased)."""
    try:
        stats = jax.jit(fn).lower(*args).compile().memory_analysis()
    except Exception:  # some backends give no analysis
        return None
    if stats is None:
        return None
    return int(
        stats.argument_size_in_bytes
        + stats.output_size_in_bytes
        + stats.temp_size_in_bytes
        - stats.alias_size_in_bytes
    )


def traced_bytes(fn: Callable[[], Any]) -> int:
    """Peak Python-heap allocation of one call of ``fn`` (``tracemalloc``; numpy's arrays count)."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()

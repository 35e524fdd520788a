"""``spinax.Rotation`` and ``Slerp`` against scipy's own on the JAX backend, operation by operation.

Each operation is one array-to-array function, written once and given either library's
classes, so both sides do the same work (including the ``from_quat`` that builds the rotation);
both are ``jax.jit``-compiled in this process and timed alike on the same inputs: ``n`` random
rotations, float64, the fastest of 7 calls made alternately
with the other library's, after the compiling one. scipy's classes run on JAX
only when ``SCIPY_ARRAY_API=1`` is set before scipy is first imported; this module sets it
when scipy is not yet imported, and otherwise reports that scipy-jax is unavailable.
"""

import math
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from ._report import markdown_table, write_text

_AXES = ((1.0, 0.0, 0.0), (0.0, 0.6, 0.8), (0.0, -0.8, 0.6))  # consecutive ones perpendicular


def operations() -> dict[str, Callable]:
    """``name -> f(Rotation, Slerp, inputs)``, the same code for either library."""
    return {
        "from_quat.as_quat": lambda R, S, x: R.from_quat(x["quat"]).as_quat(),
        "as_matrix": lambda R, S, x: R.from_quat(x["quat"]).as_matrix(),
        "from_matrix": lambda R, S, x: R.from_matrix(x["matrix"]).as_quat(),
        "from_rotvec.apply": lambda R, S, x: R.from_rotvec(x["rotvec"]).apply(x["vectors"]),
        "apply(inverse)": lambda R, S, x: R.from_quat(x["quat"]).apply(x["vectors"], True),
        "as_rotvec": lambda R, S, x: R.from_quat(x["quat"]).as_rotvec(),
        "from_mrp": lambda R, S, x: R.from_mrp(x["rotvec"]).as_quat(),
        "as_mrp": lambda R, S, x: R.from_quat(x["quat"]).as_mrp(),
        'from_euler("XYZ").as_matrix': lambda R, S, x: R.from_euler("XYZ", x["angles"]).as_matrix(),
        'from_euler("zyz")': lambda R, S, x: R.from_euler("zyz", x["angles"]).as_quat(),
        'as_euler("XYZ")': lambda R, S, x: R.from_quat(x["quat"]).as_euler("XYZ"),
        'as_euler("zyz")': lambda R, S, x: R.from_quat(x["quat"]).as_euler("zyz"),
        # (scipy takes its array namespace from the axes: they are a JAX array for both.)
        "from_davenport": lambda R, S, x: R.from_davenport(x["axes"], "e", x["angles"]).as_quat(),
        "as_davenport": lambda R, S, x: R.from_quat(x["quat"]).as_davenport(x["axes"], "e"),
        "__mul__": lambda R, S, x: (R.from_quat(x["quat"]) * R.from_quat(x["other"])).as_quat(),
        "inv": lambda R, S, x: R.from_quat(x["quat"]).inv().as_quat(),
        "__pow__(0.3)": lambda R, S, x: (R.from_quat(x["quat"]) ** 0.3).as_quat(),
        "magnitude": lambda R, S, x: R.from_quat(x["quat"]).magnitude(),
        "approx_equal": lambda R, S, x: R.from_quat(x["quat"]).approx_equal(
            R.from_quat(x["other"])
        ),
        "mean": lambda R, S, x: R.from_quat(x["quat"]).mean().as_quat(),
        "Slerp": lambda R, S, x: S(x["times"], R.from_quat(x["quat"]))(x["t"]).as_quat(),
    }


def inputs(n: int, seed: int = 0) -> dict[str, jax.Array]:
    """``n`` of each input, float64: random quaternions (scalar last), their matrices,
    rotation vectors of angle < π, angles, vectors and sorted times."""
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    x, y, z, w = np.moveaxis(quat, -1, 0)
    matrix = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return {
        name: jnp.asarray(value)
        for name, value in {
            "quat": quat,
            "other": rng.normal(size=(n, 4)),
            "matrix": np.moveaxis(matrix, (0, 1), (-2, -1)),
            "rotvec": rng.uniform(-1.8, 1.8, size=(n, 3)),
            "angles": rng.uniform(-3, 3, size=(n, 3)),
            "vectors": rng.normal(size=(n, 3)),
            "times": np.arange(float(n)),
            "t": rng.uniform(0, n - 1, size=n),
            "axes": np.array(_AXES),
        }.items()
    }


def scipy_jax():
    """scipy's ``(Rotation, Slerp)`` on the JAX backend, or a reason why not."""
    if "scipy" not in sys.modules:
        os.environ.setdefault("SCIPY_ARRAY_API", "1")
    try:
        from scipy._lib._array_api import SCIPY_ARRAY_API
        from scipy.spatial.transform import Rotation, Slerp
    except ImportError as error:
        return f"scipy not importable ({error})"
    if not SCIPY_ARRAY_API:
        return "scipy was imported before SCIPY_ARRAY_API=1 was set"
    return Rotation, Slerp


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else ``platform``), and its cores."""
    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            name = next(line.split(":", 1)[1].strip() for line in info if "model name" in line)
    except (OSError, StopIteration):
        pass
    return f"{name}, {os.cpu_count()} logical cores"


def measure(n: int, names=None, repeats: int = 7) -> list[tuple[str, float, float]]:
    """Rows ``(operation, spinax s, scipy-jax s)`` (NaN where scipy-jax failed) for ``n``.

    After one compiling call each, the two are called alternately ``repeats`` times and the
    fastest call of each is kept: on a shared machine the minimum is the least disturbed.
    """
    from .._algebra.rotation import Rotation, Slerp

    theirs = scipy_jax()
    x = inputs(n)
    rows = []
    for name, op in operations().items():
        if names is not None and name not in names:
            continue
        runs = {"ours": jax.jit(lambda x, op=op: op(Rotation, Slerp, x))}
        if not isinstance(theirs, str):
            runs["theirs"] = jax.jit(lambda x, op=op: op(*theirs, x))
        best = {}
        for label, f in list(runs.items()):
            try:
                jax.block_until_ready(f(x))
            except Exception as error:  # an operation scipy-jax cannot jit
                print(f"# scipy-jax {name}: {type(error).__name__}: {error}", file=sys.stderr)
                del runs[label]
        for _ in range(repeats):
            for label, f in runs.items():
                start = time.perf_counter()
                jax.block_until_ready(f(x))
                best[label] = min(best.get(label, math.inf), time.perf_counter() - start)
        rows.append((name, best["ours"], best.get("theirs", math.nan)))
    return rows


def report(n: int, rows) -> str:
    """The Markdown table, headed by the machine, jax and scipy versions."""
    import scipy

    theirs = scipy_jax()
    lines = [
        f"# spinax.Rotation against scipy {scipy.__version__} on JAX ({jax.__version__}), "
        f"{n:,} rotations, float64, jit, fastest of 7 alternating calls",
        f"# CPU: {cpu_model()}; backend {jax.default_backend()}",
    ]
    if isinstance(theirs, str):
        lines.append(f"# scipy-jax unavailable: {theirs}")
    table = markdown_table(
        ["operation", "spinax ms", "scipy-jax ms", "scipy-jax / spinax"],
        [(name, 1e3 * a, 1e3 * b, b / a) for name, a, b in rows],
    )
    return "\n".join(lines) + "\n\n" + table


def run(out: Path, quick: bool = False, names=None) -> list[Path]:
    """Measure on 10⁶ rotations (``quick``: 64), print the table and write ``rotation.md``;
    ``names``: only those operations."""
    n = 64 if quick else 1_000_000
    text = report(n, measure(n, names))
    print(text)
    return [write_text(out, "rotation.md", text)]


def main(argv: list[str] | None = None) -> None:
    """``python -m spinax.bench._rotation [--quick] [--out DIR] [OPERATION ...]``: a subset of
    the operations (by their names in the table), e.g. ``'as_euler("zyz")' as_davenport``."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m spinax.bench._rotation")
    parser.add_argument("operations", nargs="*", metavar="OPERATION", help="default: all")
    parser.add_argument("--out", type=Path, default=Path("."), help="folder for rotation.md")
    parser.add_argument("--quick", action="store_true", help="64 rotations (a smoke run)")
    options = parser.parse_args(argv)
    unknown = set(options.operations) - set(operations())
    if unknown:
        parser.error(f"unknown operations {sorted(unknown)}; choose from {list(operations())}")
    scipy_jax()  # SCIPY_ARRAY_API=1 before anything imports scipy
    jax.config.update("jax_enable_x64", True)
    run(options.out, options.quick, options.operations or None)


if __name__ == "__main__":
    main()

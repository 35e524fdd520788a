"""Test configuration: float64, strict dtype promotion and rank-promotion errors."""

import os

# XLA:CPU's MLIR fusion emitters take about twice as long to compile as its elemental emitters,
# and compilation is about four fifths of this suite's time. The elemental emitters compute the
# same functions to the same accuracy, differing in round-off only, so the default tier compiles
# with them to keep within 10 minutes on 2 cores; SPINAX_TEST_XLA_DEFAULTS=1 runs the suite
# with XLA's defaults (users' configuration), which CI's last step does on a sample.
# This must be set before JAX creates its CPU client.
if not os.environ.get("SPINAX_TEST_XLA_DEFAULTS"):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + " --xla_cpu_use_fusion_emitters=false"
    ).strip()

import jax
import numpy as np
import pytest

# The spinax command turns on JAX's persistent compilation cache in the user's cache folder;
# tests that run it in-process must neither write there nor change how this session compiles
# (the cache's own tests run the command in subprocesses with their own cache folder).
os.environ.setdefault("SPINAX_NO_CACHE", "1")
jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_rank_promotion", "raise")
jax.config.update("jax_numpy_dtype_promotion", "strict")


@pytest.fixture
def rng():
    """A seeded numpy generator, fresh for each test."""
    return np.random.default_rng(20261213)


# The files that take longest (half a minute or more on 2 cores, longest first), sent to the
# workers first so that no long file starts last.
LONGEST_FIRST = (
    "test_gradients.py",
    "test_solver_battery.py",
    "test_integrate.py",
    "test_euler.py",
    "test_float32.py",
    "test_stepper.py",
    "test_geometric_solvers.py",
    "test_rotation_scipy_parity.py",
    "test_fit.py",
    "test_bath_langevin.py",
    "test_rotation.py",
)


def pytest_collection_modifyitems(items):
    # Each file runs on one xdist worker (``--dist loadgroup`` in pyproject.toml): its module
    # fixtures (a fit, a subprocess of scipy or of four devices) are computed once, and the
    # programs its tests share (module functions, eager operations) compile once, not once per
    # worker.
    for item in items:
        item.add_marker(pytest.mark.xdist_group(item.path.stem))
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))

"""Batches sharded over devices: ``integrate`` and ``fit`` keep a ``NamedSharding`` over the
batch axis and give the unsharded results (issue 7, "Beyond one device").

The devices are 4 CPU host devices (``XLA_FLAGS=--xla_force_host_platform_device_count=4``),
which must be set before JAX starts, hence the subprocess (``_sharded_run.py``).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).with_name("_sharded_run.py")
CASES = ("RKMK4, fixed steps, torque-free", "Tsit5, adaptive, damped")


def _run(*options: str) -> dict:
    flags = os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4"
    env = {**os.environ, "XLA_FLAGS": flags.strip()}  # the suite's flags (conftest.py) kept
    env["JAX_PLATFORMS"] = "cpu"
    done = subprocess.run(
        [sys.executable, str(SCRIPT), *options],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def report():
    return _run()


def test_four_devices_and_a_split_input(report):
    assert report["devices"] == 4
    assert report["input"] == {"devices": 4, "split": True}


@pytest.mark.parametrize("case", CASES)
def test_integrate_sharded_equals_unsharded_and_stays_sharded(report, case):
    result = report[case]
    assert result["difference"] <= 1e-13
    assert result["devices"] == 4 and result["split"], result


def test_integrate_still_raises_for_a_sharded_batch(report):
    assert report["max_steps raised"] is True


@pytest.mark.slow
def test_fit_sharded_equals_unsharded_and_stays_sharded():
    result = _run("--fit")["fit"]
    assert result["difference"] <= 1e-13
    assert result["recovery"] < 1e-6  # the fit did move: moment ratios recovered from 10% off
    assert result["devices"] == 4 and result["split"], result

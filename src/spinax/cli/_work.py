"""How much work a scene is, before it runs: refuse what would take hours, show progress.

A fixed-step run takes ``ceil((t1 − t0) / dt)`` steps of every body; an adaptive one at most
``solver.max_steps``. On a 2-core AMD EPYC (AVX2) a batched RKMK4 step costs about 10 µs plus
0.3 µs per body (measured: 3 bodies × 2e5 steps in 1.8 s, 300 bodies × 2e5 steps in 17 s), so
either limit below is 5 to 20 minutes or more there, and a "long" run a few seconds. The
outputs are estimated from the saved values: 8 bytes each in NPZ, about 24 characters as text.
"""

import functools
import importlib.util
import math
from dataclasses import dataclass

from ._scene import SimulationSpec

STEP_LIMIT = 10**8  # fixed steps
BODY_STEP_LIMIT = 10**9  # fixed steps × bodies
BYTE_LIMIT = 2 * 10**9  # estimated size of all outputs
LONG_STEPS = 10**5  # a run that shows progress: a few seconds or more
LONG_BODY_STEPS = 10**7


@dataclass(frozen=True)
class Work:
    """A scene's work: bodies, fixed steps (``None``: adaptive, at most ``max_steps``), the
    estimated bytes of its outputs."""

    bodies: int
    steps: int | None
    max_steps: int
    output_bytes: int

    @property
    def long(self) -> bool:
        """Whether a fixed-step run takes more than a few seconds (adaptive: unknown)."""
        return self.steps is not None and (
            self.steps >= LONG_STEPS or self.steps * self.bodies >= LONG_BODY_STEPS
        )

    def describe(self) -> str:
        steps = (
            f"{self.steps:,} fixed steps = {self.steps * self.bodies:.2g} body-steps"
            if self.steps is not None
            else f"adaptive steps (at most {self.max_steps:,})"
        )
        bodies = f"{self.bodies:,} bod{'y' if self.bodies == 1 else 'ies'}"
        return f"{bodies}, {steps}, outputs ~{_size(self.output_bytes)}"

    def refusal(self) -> str | None:
        """Why the run is refused without ``--force``, or ``None``."""
        if self.steps is not None and (
            self.steps > STEP_LIMIT or self.steps * self.bodies > BODY_STEP_LIMIT
        ):
            return (
                f"{self.describe()}: past the limit of {STEP_LIMIT:.0e} steps or "
                f"{BODY_STEP_LIMIT:.0e} body-steps (many minutes); use a larger solver.dt, or "
                "--force to run it anyway"
            )
        if self.output_bytes > BYTE_LIMIT:
            return (
                f"{self.describe()}: past the limit of {_size(BYTE_LIMIT)} of outputs; save "
                "fewer times (time.saves), or --force to run it anyway"
            )
        return None


def _size(n: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} B"


def estimate(scene: SimulationSpec, outputs) -> Work:
    """The work of ``scene`` written to ``outputs`` (``_outputs.Outputs``)."""
    steps = None
    if scene.dt is not None:
        t0, t1 = scene.span
        steps = math.ceil((t1 - t0) / scene.dt)
    values = scene.saves * scene.bodies * 8  # t, q (4), ω (3)
    per_value = 8 if outputs.trajectory.suffix == ".npz" else 24
    total = values * per_value
    for extra in (outputs.extxyz, outputs.vtk):
        if extra is not None:
            total += scene.saves * scene.bodies * 17 * 24  # position, q, three axes
    return Work(scene.bodies, steps, scene.max_steps, total)


def progress_meter(work: Work, quiet: bool):
    """A diffrax progress meter (on stderr) for a run that may be long, else ``None`` (a meter
    adds a host callback to the time loop, so short runs go without)."""
    import diffrax as dfx

    if quiet or not (work.long or work.steps is None):
        return None
    if importlib.util.find_spec("tqdm") is not None:
        return _delayed_tqdm()
    return dfx.TextProgressMeter() if work.long else None


@functools.cache  # one class, so a second run does not recompile
def _delayed_tqdm():
    """diffrax's tqdm meter, shown once a run has taken a second and redrawn at most once a
    second (short runs stay quiet, logs stay short); a failed run's bar stops where it was."""
    import diffrax as dfx

    class DelayedTqdmProgressMeter(dfx.TqdmProgressMeter):
        @staticmethod
        def _init_bar():
            import tqdm

            return tqdm.tqdm(
                total=100,
                delay=1.0,
                mininterval=1.0,
                desc="spinax simulate",
                bar_format="{desc}: {percentage:.0f}%|{bar}| [{elapsed}<{remaining}]",
            )

        @staticmethod
        def _step_bar(bar, progress) -> None:
            bar.update(100 * float(progress) - bar.n)  # redraws at most every mininterval

        @staticmethod
        def _close_bar(bar) -> None:
            bar.close()

    return DelayedTqdmProgressMeter()

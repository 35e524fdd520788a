"""Run ``spinax simulate`` as the command and send it SIGINT at one moment of its run
(``tests/test_cli_signals.py``): ``python _sigint_driver.py MOMENT SCENE OUT``.

Moments: ``imports`` (while JAX is imported), ``compilation`` (while XLA compiles, from another
thread, as a terminal's Ctrl-C arrives), ``stepping`` (while the compiled run, dispatched
asynchronously, steps) and
``writing`` (half-way through writing the trajectory's temporary file).
"""

import importlib.abc
import os
import signal
import sys
import threading
import time


def interrupt(delay: float = 0.0) -> None:
    """SIGINT to this process from another thread after ``delay`` seconds."""
    threading.Timer(delay, os.kill, (os.getpid(), signal.SIGINT)).start()


class _OnImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "jax" and not getattr(self, "fired", False):
            self.fired = True
            os.kill(os.getpid(), signal.SIGINT)  # raised inside the import machinery
        return None


def _arm(moment: str) -> None:
    if moment == "imports":
        sys.meta_path.insert(0, _OnImport())
    elif moment == "compilation":
        from jax._src import compiler

        original = compiler.compile_or_get_cached

        def compile_interrupted(*args, **kwargs):
            interrupt(0.005)  # lands while XLA compiles (in C++)
            return original(*args, **kwargs)

        compiler.compile_or_get_cached = compile_interrupted
    elif moment == "stepping":
        import spinax

        original = spinax.integrate

        def integrate_interrupted(*args, **kwargs):
            sol = original(*args, **kwargs)  # compiled and dispatched: XLA is stepping
            os.kill(os.getpid(), signal.SIGINT)  # raised here, while the run is in flight
            return sol

        spinax.integrate = integrate_interrupted
    elif moment == "writing":
        import numpy as np

        def half_then_interrupted(f, **arrays):
            f.write(b"PK\x03\x04" + b"half an archive" * 1000)
            f.flush()
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(60)

        np.savez = half_then_interrupted
    else:
        raise SystemExit(f"unknown moment {moment!r}")


if __name__ == "__main__":
    # A process started in the background of a non-interactive shell inherits SIGINT ignored,
    # and Python then leaves it ignored: restore what a terminal's process has.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    moment, scene, out = sys.argv[1:]
    _arm(moment)
    sys.argv = ["spinax", "simulate", scene, "--out", out, "--quiet"]
    from spinax.cli import main

    sys.exit(main())

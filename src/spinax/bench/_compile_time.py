"""First-call (compile + run) time and program size of the closed form's value and gradient.

``spinax.integrate`` with no solver (the exact path) on 8 random asymmetric bodies, torque-free
and under ``ProportionalDamping``: ``jax.jit`` of the final state, and ``jax.jit(jax.grad)`` of a
loss on it with respect to the moments, ω0 and (damped) γ. Each measurement runs in a fresh
Python process, so that no compilation cache is shared; program size is the number of fused
computations (``fused_computation``) and of instructions in the compiled (optimised) HLO text.
On a shared machine the process's CPU time is the steadier number (compilation is mostly one
thread). The issue's target (22): the gradient's first call at most 2.5× the value's.

Run: ``python -m spinax.bench compile --out DIR`` (``--quick``: the torque-free case only), or
``python -m spinax.bench._compile_time`` (prints the table); ``python -m
spinax.bench._compile_time CASE MODE [stages]`` measures one, where MODE may also be ``jvp``
(forward mode, ``jax.jit(jax.jvp)`` of the final state along all-ones tangents: the program
the closed form's derivative rules build, docs/gradients.md); ``stages`` adds the seconds of
tracing, lowering and XLA's compilation of the same program compiled once more.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

from ._report import markdown_table, write_text

CASES = ("free", "damped")
MODES = ("value", "grad")
ALL_MODES = (*MODES, "jvp")


def _problem(case: str):
    import jax.numpy as jnp
    import numpy as np

    import spinax

    rng = np.random.default_rng(0)
    q0 = rng.normal(size=(8, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    moments = jnp.asarray(np.sort(rng.uniform(1.0, 2.0, size=(8, 3)), axis=1))
    omega0 = jnp.asarray(rng.uniform(-2.0, 2.0, size=(8, 3)))
    gamma = jnp.asarray(rng.uniform(0.05, 0.2, size=8))
    q0 = jnp.asarray(q0)

    def final(moments, omega0, gamma):
        inertia = spinax.PrincipalMoments(moments)
        if case == "damped":
            body = spinax.RigidBody(inertia, spinax.ProportionalDamping(gamma))
        else:
            body = spinax.RigidBody(inertia)
        sol = spinax.integrate(body, spinax.State(q0, omega0), 0.0, 3.0)
        return sol.ys.q[-1], sol.ys.omega[-1]

    def loss(moments, omega0, gamma):
        q, omega = final(moments, omega0, gamma)
        return jnp.sum(q * jnp.arange(1.0, 5.0)) + jnp.sum(omega**2)

    return final, loss, (moments, omega0, gamma)


def _program(case: str, mode: str):
    import jax
    import jax.numpy as jnp

    final, loss, args = _problem(case)
    if mode == "value":
        return jax.jit(final), args
    if mode == "grad":
        return jax.jit(jax.grad(loss, argnums=(0, 1, 2))), args
    if mode == "jvp":
        return jax.jit(lambda *a: jax.jvp(final, a, tuple(map(jnp.ones_like, a)))), args
    raise ValueError(f"mode must be one of {ALL_MODES}; got {mode!r}")


def _stages(f, args) -> tuple[dict, object]:
    """Seconds spent tracing, lowering to StableHLO and compiling with XLA (a second
    compilation of the same program in this process, after ``jax.clear_caches()``), and the
    compiled program."""
    import jax

    jax.clear_caches()
    start = time.perf_counter()
    traced = f.trace(*args)
    traced_at = time.perf_counter()
    lowered = traced.lower()
    lowered_at = time.perf_counter()
    compiled = lowered.compile()
    done = time.perf_counter()
    stages = {
        "trace_s": traced_at - start,
        "lower_s": lowered_at - traced_at,
        "xla_compile_s": done - lowered_at,
    }
    return stages, compiled


def measure(case: str, mode: str, stages: bool = False) -> dict:
    """One measurement in this process: first-call seconds and fused computations, and with
    ``stages`` the split of a second, uncached compilation (``_stages``)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    f, args = _program(case, mode)
    start, cpu = time.perf_counter(), time.process_time()
    jax.block_until_ready(f(*args))
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    split, compiled = _stages(f, args) if stages else ({}, f.lower(*args).compile())
    lines = compiled.as_text().splitlines()
    fusions = sum(line.lstrip("%").startswith("fused_computation") for line in lines)
    instructions = sum(" = " in line for line in lines)
    return {
        "case": case,
        "mode": mode,
        "first_call_s": seconds,
        "cpu_s": cpu,
        "fusions": fusions,
        "instructions": instructions,
        **split,
    }


def _in_fresh_process(case: str, mode: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-m", "spinax.bench._compile_time", case, mode],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def table(rows: list[dict]) -> str:
    """The measurements as a Markdown table, each gradient row with its ratios to the value's
    first call (wall and CPU time) of the same case."""
    value = {r["case"]: r for r in rows if r["mode"] == "value"}

    def ratio(r, key):
        base = value.get(r["case"])
        return "" if r["mode"] == "value" or base is None else r[key] / base[key]

    return markdown_table(
        [
            "case",
            "mode",
            "first call (s)",
            "its CPU time (s)",
            "/ value's (wall)",
            "/ value's (CPU)",
            "fusions",
            "HLO instructions",
        ],
        [
            [
                r["case"],
                r["mode"],
                r["first_call_s"],
                r["cpu_s"],
                ratio(r, "first_call_s"),
                ratio(r, "cpu_s"),
                r["fusions"],
                r["instructions"],
            ]
            for r in rows
        ],
    )


def report(cases=CASES) -> str:
    """Every case and mode, each in a fresh process, as a Markdown table."""
    return table([_in_fresh_process(case, mode) for case in cases for mode in MODES])


def run(out: Path, quick: bool) -> list[Path]:
    """Write ``compile_time.md`` into ``out`` (``quick``: the torque-free case only), under
    the machine box that ``write_text`` puts on every page."""
    text = (
        "# First call of the closed form's value and gradient\n\n"
        "`spinax.integrate` without a solver on 8 asymmetric bodies, t = 3: `jax.jit` of the "
        "final state and `jax.jit(jax.grad)` of a loss on it (moments, ω0, γ), each in a fresh "
        "process (compilation + one run).\n\n" + report(CASES[:1] if quick else CASES)
    )
    path = write_text(out, "compile_time.md", text)
    print(path.read_text())
    return [path]


if __name__ == "__main__":
    if len(sys.argv) in (3, 4):
        print(json.dumps(measure(sys.argv[1], sys.argv[2], stages=sys.argv[3:] == ["stages"])))
    else:
        print(report())

"""First-call (compile + run) time and program size of the closed form's value and gradient.

``spinax.integrate`` with no solver (the exact path) on 8 random asymmetric bodies, torque-free
and under ``ProportionalDamping``: ``jax.jit`` of the final state, and ``jax.jit(jax.grad)`` of a
loss on it with respect to the moments, ω0 and (damped) γ. Each measurement runs in a fresh
Python process, so that no compilation cache is shared; program size is the number of fused
computations (``fused_computation``) in the compiled HLO text. On a shared machine the process's
CPU time is the steadier number (compilation is mostly one thread).

Run: ``python -m spinax.bench._compile_time`` (prints a table).
"""

import json
import subprocess
import sys
import time

CASES = ("free", "damped")
MODES = ("value", "grad")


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


def measure(case: str, mode: str) -> dict:
    """One measurement in this process: first-call seconds and fused computations."""
    import jax

    jax.config.update("jax_enable_x64", True)
    final, loss, args = _problem(case)
    f = jax.jit(final) if mode == "value" else jax.jit(jax.grad(loss, argnums=(0, 1, 2)))
    start, cpu = time.perf_counter(), time.process_time()
    jax.block_until_ready(f(*args))
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    text = f.lower(*args).compile().as_text()
    fusions = sum(line.lstrip("%").startswith("fused_computation") for line in text.splitlines())
    return {"case": case, "mode": mode, "first_call_s": seconds, "cpu_s": cpu, "fusions": fusions}


def report() -> str:
    """All cases and modes, each in a fresh process, as a Markdown table."""
    rows = []
    for case in CASES:
        for mode in MODES:
            out = subprocess.run(
                [sys.executable, "-m", "spinax.bench._compile_time", case, mode],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            rows.append(json.loads(out.strip().splitlines()[-1]))
    lines = [
        "| case | mode | first call (s) | its CPU time (s) | fusions |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['case']} | {r['mode']} | {r['first_call_s']:.1f} | {r['cpu_s']:.1f} | "
        f"{r['fusions']} |"
        for r in rows
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) == 3:
        print(json.dumps(measure(sys.argv[1], sys.argv[2])))
    else:
        print(report())

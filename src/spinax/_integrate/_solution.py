"""A ``diffrax.Solution`` for the runs ``integrate`` answers without ``diffeqsolve``."""

import diffrax as dfx
import jax.numpy as jnp


def direct_solution(t0, t1, ts, ys, method: str, num_steps: int, interpolation=None):
    """A successful ``diffrax.Solution`` of the exact path.

    ``sol.stats`` has ``method`` (a string) and the step counts (all steps accepted); there is no
    solver or controller state to report.
    """
    steps = jnp.asarray(num_steps)
    stats = {
        "method": method,
        "num_steps": steps,
        "num_accepted_steps": steps,
        "num_rejected_steps": jnp.asarray(0),
    }
    return dfx.Solution(
        t0=t0,
        t1=t1,
        ts=ts,
        ys=ys,
        interpolation=interpolation,
        stats=stats,
        result=dfx.RESULTS.successful,
        solver_state=None,
        controller_state=None,
        made_jump=None,
        event_mask=None,
    )

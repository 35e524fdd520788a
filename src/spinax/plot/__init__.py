"""Charts of rigid-body runs (matplotlib, imported lazily: ``pip install 'spinax[plot]'``).

Every function draws on ``ax`` (or a new figure's axes) and returns the axes, so charts compose
into the caller's own figures. Inputs are numpy or JAX arrays in spinax's conventions: times
``t (T,)``, ``q^GB`` scalar first ``(T, *batch, 4)``, body-frame ``ω (T, *batch, 3)`` (the layout
of ``spinax.integrate``'s ``sol.ys``).

- ``omega``: ω(t) components, optionally against a reference (e.g. the exact solution).
- ``invariants``: relative energy and |L| error over time (worst body of a batch).
- ``triads``: the body axes at chosen times, a row of triads in an orthographic view.
- ``polhode``: the angular momentum's path on the body-frame unit sphere.
- ``work_precision`` and ``stability``: log-log charts of error against cost or step size.
"""

from ._charts import invariants as invariants
from ._charts import omega as omega
from ._charts import polhode as polhode
from ._charts import stability as stability
from ._charts import triads as triads
from ._charts import work_precision as work_precision

__all__ = [
    "invariants",
    "omega",
    "polhode",
    "stability",
    "triads",
    "work_precision",
]

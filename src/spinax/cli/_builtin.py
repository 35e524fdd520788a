"""Built-in scenes for ``spinax simulate NAME``, written as scene tables (the file format).

The benchmark scenes of ``spinax.scenes`` (``SCENES``) are built in too (``_simulate``)."""

from typing import Any

EXAMPLE_TOML = """\
# A spinax scene: three bricks spun near their major, intermediate and minor axes.
name = "bricks"

[inertia]                 # one of: moments, tensor, sphere, transverse + axial
moments = [1.0, 2.0, 3.0] # principal moments (kg m^2); [[...], ...] gives one row per body

[torque]                  # none | body | global | damping | proportional_damping | gravity
type = "none"

[initial]
q = [1.0, 0.0, 0.0, 0.0]  # q^GB, scalar first (default identity); one row per body allowed
omega = [[2.0, 0.01, 0.01], [0.01, 2.0, 0.01], [0.01, 0.01, 2.0]]  # body frame, rad/s

[time]
t0 = 0.0
t1 = 20.0
saves = 201               # evenly spaced saved times (or ts = [...])

[solver]
name = "auto"             # auto: exact when a closed form exists; or e.g. "RKMK4", "Tsit5"
# dt = 0.01               # fixed steps; without dt the step is adaptive (rtol, atol)
# max_steps = 100000      # an adaptive run stops with an error after this many steps

[output]                  # inside this file's directory or the working directory
path = "bricks.npz"       # .npz or .csv; optional extxyz = "bricks.xyz" for OVITO,
# vtk = "bricks-frames"   # and a directory of VTK files for ParaView
"""

_FLIP_OMEGA = [[2.0, 0.01, 0.01], [0.01, 2.0, 0.01], [0.01, 0.01, 2.0]]

BUILTIN: dict[str, dict[str, Any]] = {
    "tennis-racket": {
        "description": "spins near the major, intermediate (flips) and minor axes; exact",
        "inertia": {"moments": [1.0, 2.0, 3.0]},
        "initial": {"omega": _FLIP_OMEGA},
        "time": {"t0": 0.0, "t1": 20.0, "saves": 201},
        "output": {"path": "tennis-racket.npz"},
    },
    "tennis-racket-stepped": {
        "description": "the tennis racket stepped by RKMK4 (dt = 0.01) instead of the exact flow",
        "inertia": {"moments": [1.0, 2.0, 3.0]},
        "initial": {"omega": _FLIP_OMEGA},
        "time": {"t0": 0.0, "t1": 20.0, "saves": 201},
        "solver": {"name": "RKMK4", "dt": 0.01},
        "output": {"path": "tennis-racket-stepped.npz"},
    },
}

"""Rotation integrators as diffrax solvers on ``spinax.RigidBodyTerm``."""

# --- geometric, symplectic and splitting solvers ---

# --- DEM schemes ---

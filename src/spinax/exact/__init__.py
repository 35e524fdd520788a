"""Exact solutions: torque-free and damped rigid-body motion. Being written."""

"""Identification of inertia and torques from observed motion. Being written."""

"""Euler angles, in small pieces; the public names live in :mod:`spinax.euler`."""

"""Euler angles: sequences, conversions, Davenport angles, rates; the public names live in
:mod:`spinax.euler`."""

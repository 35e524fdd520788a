"""``UNIT_TOLERANCE``: how far from 1 the norm of a given orientation quaternion may be.

One value for every entry point that takes a state (``spinax.integrate``, scene files of the
``spinax`` command): float32 data (a few 1e-8) and files written with six decimals (a few 1e-7)
pass; a quaternion that is not meant to be unit does not. In float32, 1e-5 is 84 ulp.
Observed data for fitting (``spinax.fit.Observations``) is measured, not prepared, and has its
own, documented ``unit_tolerance`` argument. Importing this module imports no JAX.
"""

UNIT_TOLERANCE = 1e-5

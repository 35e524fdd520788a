"""The rotation algebra: pure functions on arrays, in four layers, each importing only those
above it in this list (and the shared helpers ``spinax._math``, ``spinax._shapes``,
``spinax._components``, ``spinax._eigen``); ``tests/test_import_cycles.py`` checks that no
import runs in a circle.

1. ``base/``: quaternion arithmetic (products, norm, normalisation, rotation of vectors,
   kinematics, the exp and log maps, slerp, the geodesic angle).
2. ``conversions/``: to and from other representations: rotation matrices
   (``quaternion_matrix``, ``matrix``), modified Rodrigues parameters (``mrp``) and Euler and
   Davenport angles (``euler/``).
3. ``derived/``: what is built on them: the average rotation (``mean``) and Wahba's problem
   (``align_vectors``).
4. ``rotation/``: scipy's ``Rotation`` and ``Slerp`` as equinox Modules over layers 1-3.

Users reach them through the public modules ``spinax.quaternion``, ``spinax.matrix`` and
``spinax.euler`` and through ``spinax.Rotation``/``spinax.Slerp``, which re-export the names and
hold the conventions; nothing here imports those public modules.
"""

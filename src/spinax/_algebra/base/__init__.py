"""Layer 1 of the algebra: quaternion arithmetic (see ``spinax._algebra``)."""

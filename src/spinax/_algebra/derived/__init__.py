"""Layer 3 of the algebra: the mean rotation and Wahba's problem (see ``spinax._algebra``)."""

"""Layer 2 of the algebra: conversions between representations (see ``spinax._algebra``)."""

"""Euler angles: all 12 axis sequences, intrinsic and extrinsic. Being written."""

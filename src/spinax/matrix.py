"""Rotation matrices and direction cosines (R = R^GB, body → global). Being written."""

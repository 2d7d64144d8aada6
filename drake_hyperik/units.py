"""The one place where edge units (millimetres, degrees) meet SI (metres, radians).

Inside the package everything is SI, as in Drake; scenario files, reports and
the command line speak millimetres and degrees, with the unit in the field
name (``target_mm``, ``q_deg``).  Convert only through these helpers.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MM", "M_TO_MM", "mm_to_m", "deg_to_rad", "rad_to_deg"]

MM = 1e-3  # one millimetre in metres
M_TO_MM = 1000.0  # millimetres per metre


def mm_to_m(value):
    """Millimetres to metres (scalars, sequences and arrays)."""
    if isinstance(value, (int, float)):
        return float(value) * MM
    return np.asarray(value, dtype=float) * MM


def deg_to_rad(value):
    """Degrees to radians (scalars, sequences and arrays)."""
    if isinstance(value, (int, float)):
        return math.radians(value)
    return np.radians(np.asarray(value, dtype=float))


def rad_to_deg(value):
    """Radians to degrees (scalars, sequences and arrays)."""
    if isinstance(value, (int, float, np.floating)):
        return math.degrees(value)
    return np.degrees(np.asarray(value, dtype=float))

"""Unit factors: each converts one unit of the input files to SI.

The YAML inputs give lengths in mm (``*_mm``), masses in g (``*_g``) and stresses in MPa
(``*_mpa``); the code works in SI (m, kg, Pa) and converts once, at load, with these.
"""

from __future__ import annotations

MM = 1e-3            # metres per millimetre
GRAM_KG = 1e-3       # kilograms per gram
MPA = 1e6            # pascals per megapascal

# Gravitational acceleration of the planar model and the fall load [m/s^2]: the thesis's
# value (Table 3-2 works with g = 9.81), not the standard gravity 9.80665.
GRAVITY_M_S2 = 9.81

__all__ = ["GRAM_KG", "GRAVITY_M_S2", "MM", "MPA"]

"""Parametric generators of the walker's printed parts (mm, manifold3d); see parts.registry."""

from parts.reproducible import pin_numeric_kernels

# before numpy loads: the same bytes on every host (parts.reproducible)
pin_numeric_kernels()

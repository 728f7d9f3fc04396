"""Parametric generators of the walker's printed parts (mm, manifold3d); see parts.registry."""

# before numpy loads: the same bytes on every host (pipeline.core.reproducible)
import pipeline  # noqa: F401

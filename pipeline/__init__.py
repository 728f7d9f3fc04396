"""pdw: the design pipeline of a 3D-printed passive dynamic walker with knees."""

# before numpy loads: the same bytes on every host (parts.reproducible)
import parts  # noqa: F401

__version__ = "0.1.0"

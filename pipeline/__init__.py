"""pdw: the design pipeline of a 3D-printed passive dynamic walker with knees."""

from pipeline.core.reproducible import pin_numeric_kernels

# before numpy loads: the same bytes on every host (pipeline.core.reproducible)
pin_numeric_kernels()

__version__ = "0.1.0"

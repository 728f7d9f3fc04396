"""The three coordinate axes of a frame, named as the input files and the CLI name them."""

from __future__ import annotations

import enum


class Axis(enum.Enum):
    """A coordinate axis of a part's or a mesh's frame: ``x``, ``y`` or ``z``."""

    X = "x"
    Y = "y"
    Z = "z"

    @property
    def index(self) -> int:
        """The axis's column in an (n, 3) array of points."""
        return "xyz".index(self.value)


__all__ = ["Axis"]

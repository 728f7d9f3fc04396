"""Named regions of a printed part (bores, seats, faces, points) for the fall-load cases.

All coordinates are millimetres in the part's own frame (the frame its generator builds in,
z = print direction). A region is pure data: it does not touch the solid.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class RegionKind(Enum):
    """What a region is."""

    BORE = "bore"    # cylindrical hole taking a shaft/screw; axis = hole axis
    SEAT = "seat"    # pocket or counterbore taking a bought part (bearing, IMU, sole, tube)
    FACE = "face"    # contact / mounting face; axis = outward normal
    POINT = "point"  # a reference point (e.g. the model's shank end on the foot circle)


class Fit(Enum):
    """Nominal fit of the bought part in a BORE or SEAT (geometry as modelled, before FDM shrink)."""

    CLEARANCE = "clearance"  # hole larger than the mating part
    PRESS = "press"          # hole smaller than the mating part (interference)
    NONE = "none"            # no mating part / not applicable


@dataclass(frozen=True)
class Region:
    """A named region of a part.

    Attributes
    ----------
    name : str
        Unique within the part, e.g. ``"knee.bearing_seat_0"``, ``"shaft_bore_1"``.
    kind : RegionKind
    centre_mm : tuple[float, float, float]
        Centre of the region, mm, part frame. For a BORE/SEAT: midpoint of the hole along
        its axis; for a FACE: centroid of the face; for an arc face: the arc's circle centre.
    axis : tuple[float, float, float]
        Unit vector: hole axis (BORE/SEAT) or outward normal (FACE); (0, 0, 0) for a POINT.
        For a cylindrical FACE (contact arc) the cylinder axis.
    radius_mm : float | None
        Hole radius (as modelled) or arc radius.
    extent_mm : float | None
        Hole depth along the axis; for a face its characteristic length (arc length, or
        side of the face); None for a point.
    mate_diameter_mm : float | None
        Diameter of the bought part this region takes (shaft, bearing OD, screw), if any.
    fit : Fit
    """

    name: str
    kind: RegionKind
    centre_mm: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius_mm: float | None = None
    extent_mm: float | None = None
    mate_diameter_mm: float | None = None
    fit: Fit = Fit.NONE

    def centre_array(self) -> np.ndarray:
        """Centre as an array, shape (3,), mm, part frame."""
        return np.asarray(self.centre_mm, dtype=float)

    def axis_array(self) -> np.ndarray:
        """Axis / normal as an array, shape (3,)."""
        return np.asarray(self.axis, dtype=float)


def bore(name: str, start_mm, axis, diameter_mm: float, depth_mm: float,
         mate_diameter_mm: float | None = None, kind: RegionKind = RegionKind.BORE) -> Region:
    """Region of a cylindrical hole starting at ``start_mm`` (mm) going ``depth_mm`` along ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    c = np.asarray(start_mm, dtype=float) + 0.5 * depth_mm * a
    fit = Fit.NONE
    if mate_diameter_mm is not None:
        fit = Fit.CLEARANCE if diameter_mm > mate_diameter_mm else Fit.PRESS
    return Region(name, kind, _t(c), _t(a), 0.5 * diameter_mm, depth_mm, mate_diameter_mm, fit)


def face(name: str, centre_mm, normal, extent_mm: float | None = None,
         radius_mm: float | None = None) -> Region:
    """Region of a face with outward ``normal`` (unit vector)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    return Region(name, RegionKind.FACE, _t(centre_mm), _t(n), radius_mm, extent_mm)


def point(name: str, centre_mm) -> Region:
    """A reference point, mm, part frame."""
    return Region(name, RegionKind.POINT, _t(centre_mm), (0.0, 0.0, 0.0))


def _t(v) -> tuple[float, float, float]:
    return tuple(float(x) for x in np.asarray(v, dtype=float).reshape(3))

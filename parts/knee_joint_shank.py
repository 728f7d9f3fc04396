"""Knee joint, shank side: the upper printed piece of a shank (the knee is built into the shank).

Frame: axes parallel to the shank segment frame (x forward, y distal, z lateral = knee axis =
print direction); origin on the knee axis, bed z = 0. The Ø4 knee shaft is pressed into a
bore on the axis (it turns with the shank, carries the outer leg's pulley, and runs in the
thigh piece's 604ZZ bearings). The shank shaft (Ø6) enters from the bottom face
y = body_length_mm (going -y), held by a 6 mm shaft hub, tilted by shaft_tilt_deg about z
(positive: the shaft's lower end forward). The front face x = width/2 below the axis
("knee.stop_contact") strikes the TPU knee stop on the thigh piece at +hyperextension.
OUTER: one shank shaft; INNER: one piece spanning both inner legs, two shafts (two rows);
core_window_mm > 0 opens a lightening window through x in the middle between the rows (from
core_window_wall_mm below the knee axis to core_window_wall_mm above the bottom face).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from . import fits
from ._features import hub_footprint_radius, hub_shaft_bore, merge, tilted_about_z
from ._geom import (Manifold, box, cylinder, require, require_nonneg, require_positive,
                    require_segments, subtract_all, union_all)
from ._layout import LegVariant, lateral_thickness, shaft_xz
from .regions import Region, bore, face

NAME = "knee_joint_shank"
SUSPECTS = ("width_mm", "thickness_mm", "body_length_mm", "shaft_bore_depth_mm", "shaft_tilt_deg")


class KneePlates(Enum):
    """Where the piece reaches the knee axis (above body_top_y_mm): over its whole
    thickness, only a plate at its top or at its bottom (bed) z face, or two plates (a clevis: the
    thigh piece's lobe turns between them)."""

    FULL = "full"
    TOP = "top"
    BOTTOM = "bottom"
    BOTH = "both"


@dataclass(frozen=True)
class KneeJointShankParams:
    """Shank-side knee piece (mm, deg). Sizes chosen."""

    variant: LegVariant = LegVariant.OUTER
    width_mm: float = 28.0               # along x; front face at +width/2 (= stop contact)
    thickness_mm: float = 20.0           # along z (inner adds lateral_row_pitch_mm)
    lateral_row_pitch_mm: float = 40.0
    body_length_mm: float = 40.0         # knee axis -> bottom face (y)
    shaft_offset_x_mm: float = 0.0       # x of the shank shaft's mouth on the bottom face
    shaft_tilt_deg: float = 0.0          # shaft tilt from the y axis about z
    shaft_diameter_mm: float = 6.0
    shaft_clearance_mm: float = fits.SHAFT_CLEARANCE_MM
    shaft_bore_depth_mm: float = 18.0
    hub_bolt_circle_mm: float = fits.HUB_BOLT_CIRCLE_MM
    knee_shaft_diameter_mm: float = fits.B604_BORE_MM
    knee_shaft_fit_mm: float = fits.KNEE_SHAFT_PRESS_MM   # bore = shaft + fit (negative = press)
    core_window_mm: float = 0.0          # inner only: z width of a lightening window through x
                                         # between the two shaft rows (0 = solid)
    core_window_wall_mm: float = 6.0     # material kept around the knee bore and above the bottom face
    knee_plates: KneePlates = KneePlates.FULL
    knee_plate_thickness_mm: float = 7.0  # TOP/BOTH: each plate's thickness (z)
    body_top_y_mm: float = 16.0          # TOP/BOTH: the full-thickness body starts below this y
                                         # (clear of the thigh's knee lobe, collars, pulley)
    clevis_gap_mm: float = 0.0           # BOTH: the plates flank a central slot this wide
                                         # (the thigh piece turns in it); 0: plates at the faces
    segments: int = 64


def part_thickness(p: KneeJointShankParams) -> float:
    return lateral_thickness(p.variant, p.thickness_mm, p.lateral_row_pitch_mm)


def validate(p: KneeJointShankParams) -> None:
    require(isinstance(p.variant, LegVariant), NAME, "variant", p.variant, "must be a LegVariant")
    require_positive(NAME, p, "width_mm", "thickness_mm", "lateral_row_pitch_mm", "body_length_mm",
                     "shaft_diameter_mm", "shaft_bore_depth_mm", "hub_bolt_circle_mm",
                     "knee_shaft_diameter_mm")
    require_nonneg(NAME, p, "shaft_clearance_mm")
    require_segments(NAME, p)
    hub = hub_footprint_radius(p.hub_bolt_circle_mm)
    require(abs(p.shaft_tilt_deg) <= 15.0, NAME, "shaft_tilt_deg", p.shaft_tilt_deg, "must be within ±15°")
    require(abs(p.shaft_offset_x_mm) + hub + fits.MIN_WALL_MM <= 0.5 * p.width_mm, NAME,
            "width_mm", p.width_mm, "hub screw pattern does not fit in the width")
    require(hub + fits.MIN_WALL_MM <= 0.5 * p.thickness_mm, NAME, "thickness_mm", p.thickness_mm,
            "hub screw pattern does not fit in the thickness")
    require(p.variant is LegVariant.OUTER or p.lateral_row_pitch_mm > 2 * hub, NAME,
            "lateral_row_pitch_mm", p.lateral_row_pitch_mm, "shaft rows overlap")
    require(abs(p.knee_shaft_fit_mm) < 0.5, NAME, "knee_shaft_fit_mm", p.knee_shaft_fit_mm,
            "must be within ±0.5 mm")
    require(p.knee_shaft_diameter_mm + 2 * 3.0 <= p.width_mm, NAME, "knee_shaft_diameter_mm",
            p.knee_shaft_diameter_mm, "knee bore leaves < 3 mm wall")
    require_nonneg(NAME, p, "core_window_mm", "core_window_wall_mm")
    require(isinstance(p.knee_plates, KneePlates), NAME, "knee_plates", p.knee_plates,
            "must be a KneePlates")
    if p.knee_plates is not KneePlates.FULL:
        require_positive(NAME, p, "knee_plate_thickness_mm", "body_top_y_mm")
        n = 2 if p.knee_plates is KneePlates.BOTH else 1
        require(n * p.knee_plate_thickness_mm < part_thickness(p), NAME,
                "knee_plate_thickness_mm", p.knee_plate_thickness_mm,
                "the plates must be thinner than the part")
        require_nonneg(NAME, p, "clevis_gap_mm")
        require(p.clevis_gap_mm + 2 * p.knee_plate_thickness_mm <= part_thickness(p), NAME,
                "clevis_gap_mm", p.clevis_gap_mm, "the slot and its plates exceed the part")
        # with the plates at the faces the bore of the top-face-less side must end in the body
        require(p.knee_plates is not KneePlates.TOP or p.body_top_y_mm + fits.MIN_WALL_MM
                <= p.body_length_mm - p.shaft_bore_depth_mm * math.cos(math.radians(p.shaft_tilt_deg))
                - 0.5 * p.shaft_diameter_mm * abs(math.sin(math.radians(p.shaft_tilt_deg))),
                NAME, "body_top_y_mm", p.body_top_y_mm,
                "the hub bore must end inside the body (below body_top_y_mm)")
    if p.core_window_mm > 0.0:
        require(p.variant is LegVariant.INNER, NAME, "core_window_mm", p.core_window_mm,
                "only the inner (two-row) piece has a core window")
        require(p.core_window_mm + 2 * (hub + fits.MIN_WALL_MM) <= p.lateral_row_pitch_mm, NAME,
                "core_window_mm", p.core_window_mm, "window cuts into the hub screw patterns")
        require(0.5 * p.knee_shaft_diameter_mm + p.core_window_wall_mm + 2.0
                <= p.body_length_mm - p.core_window_wall_mm, NAME, "core_window_wall_mm",
                p.core_window_wall_mm, "no room for a window in body_length_mm")
    require(p.shaft_bore_depth_mm < p.body_length_mm - 0.5 * p.knee_shaft_diameter_mm - 2.0,
            NAME, "shaft_bore_depth_mm", p.shaft_bore_depth_mm, "shank bore runs into the knee bore")


def _spot_face_d(p) -> float:
    """Ø of the spot face square to a tilted bore (0: a straight bore needs none)."""
    return fits.HUB_OD_MM + fits.SPOT_FACE_ALLOWANCE_MM if p.shaft_tilt_deg else 0.0


def _cuts(p: KneeJointShankParams):
    """Hub bores, each tilted by shaft_tilt_deg about z through its mouth on the bottom face."""
    cuts = []
    for i, (x, z) in enumerate(shaft_xz(p.variant, [p.shaft_offset_x_mm], p.thickness_mm,
                                        p.lateral_row_pitch_mm)):
        c = hub_shaft_bore(i, x, p.body_length_mm, z, -1, p.shaft_diameter_mm,
                           p.shaft_clearance_mm, p.shaft_bore_depth_mm,
                           p.hub_bolt_circle_mm, p.segments, spot_face_d=_spot_face_d(p))
        cuts.append(tilted_about_z(c, x, p.body_length_mm, p.shaft_tilt_deg))
    return cuts


def build(p: KneeJointShankParams) -> Manifold:
    validate(p)
    T = part_thickness(p)
    r = 0.5 * p.width_mm
    if p.knee_plates is KneePlates.FULL:
        body = union_all([cylinder(p.width_mm, T, "z", (0, 0, 0), p.segments),
                          box(-r, r, 0.0, p.body_length_mm, 0.0, T)])
    else:
        t, yb = p.knee_plate_thickness_mm, p.body_top_y_mm
        if p.knee_plates is KneePlates.TOP:
            zs = [T - t]
        elif p.knee_plates is KneePlates.BOTTOM:
            zs = [0.0]
        elif p.clevis_gap_mm > 0.0:
            zs = [0.5 * (T - p.clevis_gap_mm) - t, 0.5 * (T + p.clevis_gap_mm)]
        else:
            zs = [0.0, T - t]
        body = union_all([box(-r, r, yb, p.body_length_mm, 0.0, T)]
                         + [cylinder(p.width_mm, t, "z", (0, 0, z), p.segments) for z in zs]
                         + [box(-r, r, 0.0, yb + 1.0, z, z + t) for z in zs])
    cutters = list(merge(_cuts(p)).cutters)
    d = p.knee_shaft_diameter_mm + p.knee_shaft_fit_mm
    cutters.append(cylinder(d, T + 2.0, "z", (0, 0, -1.0), p.segments))
    if p.core_window_mm > 0.0:
        y0 = 0.5 * p.knee_shaft_diameter_mm + p.core_window_wall_mm
        y1 = p.body_length_mm - p.core_window_wall_mm
        zc, h = 0.5 * T, 0.5 * p.core_window_mm
        cutters.append(box(-r - 1.0, r + 1.0, y0, y1, zc - h, zc + h))
    return subtract_all(body, cutters)


def regions(p: KneeJointShankParams) -> dict[str, Region]:
    T = part_thickness(p)
    rs = list(merge(_cuts(p)).regions)
    d = p.knee_shaft_diameter_mm + p.knee_shaft_fit_mm
    # the press bore: the whole thickness, or only the one plate that holds the axle
    z0, length = 0.0, T
    if p.knee_plates is KneePlates.TOP:
        z0, length = T - p.knee_plate_thickness_mm, p.knee_plate_thickness_mm
    elif p.knee_plates is KneePlates.BOTTOM:
        length = p.knee_plate_thickness_mm
    rs.append(bore("knee.shaft_bore", (0, 0, z0), (0, 0, 1), d, length, p.knee_shaft_diameter_mm))
    rs.append(face("knee.stop_contact", (0.5 * p.width_mm, 0.5 * p.body_length_mm, 0.5 * T),
                   (1, 0, 0), p.body_length_mm))
    rs.append(face("shank.bottom_face", (0.0, p.body_length_mm, 0.5 * T), (0, 1, 0), p.width_mm))
    return {r.name: r for r in rs}

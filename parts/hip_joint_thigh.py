"""Hip joint-thigh piece: the upper printed piece of a thigh, turning on the hip shaft.

Frame: axes parallel to the thigh segment frame (x forward, y distal, z lateral = hip axis =
print direction); origin on the hip axis, bed z = 0. The Ø6 hip shaft runs in two MF126ZZ
flanged bearings seated (with flange counterbores) from both z faces. The thigh shafts (Ø6)
enter from the bottom face y = body_length_mm (going -y), each held by a 6 mm shaft hub.
OUTER: 2 thigh shafts; an ear above the hip axis (y = cf_offset_y_mm < 0) with the seat of
the Ø12.7 carbon-fibre tube (along z, parallel to the hip shaft, joining the two outer
thighs; above the axis so the inner thigh swings clear); a belt channel (open on the top z
face) along y from the bottom face to below the bearing lobe.
INNER: one piece spanning both inner legs: 4 thigh shafts in two lateral rows; no CF, no belt.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import fits
from ._features import bearing_seats, hub_footprint_radius, hub_shaft_bore, merge
from ._geom import (Manifold, box, cylinder, require, require_nonneg, require_positive,
                    require_segments, subtract_all, union_all)
from ._layout import LegVariant, lateral_thickness, shaft_xz
from ._shaft_base import check_hub_patterns
from .regions import Region, RegionKind, bore, face

NAME = "hip_joint_thigh"
SUSPECTS = ("width_mm", "thickness_mm", "body_length_mm", "cf_offset_y_mm", "cf_boss_diameter_mm",
            "belt_passage_width_mm")


@dataclass(frozen=True)
class HipJointThighParams:
    """Hip-side thigh piece (mm). Sizes chosen."""

    variant: LegVariant = LegVariant.OUTER
    width_mm: float = 60.0
    thickness_mm: float = 20.0
    lateral_row_pitch_mm: float = 40.0
    body_length_mm: float = 40.0          # hip axis -> bottom face (y)
    lobe_radius_mm: float = 14.0
    shaft_spacing_mm: float = 40.0
    shaft_diameter_mm: float = 6.0
    shaft_clearance_mm: float = fits.SHAFT_CLEARANCE_MM
    shaft_bore_depth_mm: float = 18.0
    hub_bolt_circle_mm: float = fits.HUB_BOLT_CIRCLE_MM
    hip_shaft_diameter_mm: float = fits.MF126_BORE_MM
    bearing_od_mm: float = fits.MF126_OD_MM
    bearing_width_mm: float = fits.MF126_WIDTH_MM
    flange_diameter_mm: float = fits.MF126_FLANGE_D_MM
    flange_thickness_mm: float = fits.MF126_FLANGE_T_MM
    cf_tube_diameter_mm: float = fits.CF_TUBE_OD_MM     # outer only
    cf_clearance_mm: float = 0.3                        # slip fit, glued / clamped
    cf_offset_y_mm: float = -26.0                       # outer only: tube axis y (above the hip axis)
    cf_boss_diameter_mm: float = 22.0
    belt_passage_width_mm: float = 20.0                 # outer only
    belt_passage_depth_mm: float = 8.0
    passage_diameter_mm: float = 0.0      # hip-shaft passage between the bearings (0: shaft
                                          # + passage clearance; wider for a spacer on the shaft)
    cf_ring_diameter_mm: float = 0.0      # outer: 0 = a bore seat for the tube; > 0 = a saddle
                                          # for the clamping rings (this OD) under the clamps
    cf_saddle_width_mm: float = 36.0      # outer, saddle: ear width (x) = the clamps' width
    cf_clamp_screw_spacing_mm: float = 26.0  # outer, saddle: x distance of each clamp's screws
    cf_clamps: int = 2                    # outer, saddle: clamps side by side over the thickness
    segments: int = 64


def part_thickness(p: HipJointThighParams) -> float:
    return lateral_thickness(p.variant, p.thickness_mm, p.lateral_row_pitch_mm)


def shafts(p: HipJointThighParams) -> list[tuple[float, float]]:
    s = 0.5 * p.shaft_spacing_mm
    return shaft_xz(p.variant, [-s, s], p.thickness_mm, p.lateral_row_pitch_mm)


def validate(p: HipJointThighParams) -> None:
    require(isinstance(p.variant, LegVariant), NAME, "variant", p.variant, "must be a LegVariant")
    require_positive(NAME, p, "width_mm", "thickness_mm", "lateral_row_pitch_mm", "body_length_mm",
                     "lobe_radius_mm", "shaft_spacing_mm", "shaft_diameter_mm",
                     "shaft_bore_depth_mm", "hub_bolt_circle_mm", "hip_shaft_diameter_mm",
                     "bearing_od_mm", "bearing_width_mm", "cf_tube_diameter_mm",
                     "cf_boss_diameter_mm", "belt_passage_width_mm", "belt_passage_depth_mm")
    require_nonneg(NAME, p, "shaft_clearance_mm", "cf_clearance_mm", "flange_diameter_mm",
                   "flange_thickness_mm")
    require_segments(NAME, p)
    require_nonneg(NAME, p, "passage_diameter_mm", "cf_ring_diameter_mm")
    hub = hub_footprint_radius(p.hub_bolt_circle_mm)
    T = part_thickness(p)
    check_hub_patterns(NAME, p, hub)
    require(p.passage_diameter_mm == 0.0 or p.hip_shaft_diameter_mm < p.passage_diameter_mm
            <= p.bearing_od_mm - 1.0, NAME, "passage_diameter_mm", p.passage_diameter_mm,
            "must lie between the shaft and the bearing OD - 1 mm (the bearing's shoulder)")
    require(2 * (p.bearing_width_mm + p.flange_thickness_mm) + 1.0 <= T, NAME, "thickness_mm",
            p.thickness_mm, "the two bearing seats need more thickness")
    require(max(p.bearing_od_mm, p.flange_diameter_mm) + 4.0 <= 2 * p.lobe_radius_mm, NAME,
            "bearing_od_mm", p.bearing_od_mm, "bearing seat leaves < 2 mm wall in lobe_radius_mm")
    require(p.hip_shaft_diameter_mm < p.bearing_od_mm - 2.0, NAME, "hip_shaft_diameter_mm",
            p.hip_shaft_diameter_mm, "must be smaller than the bearing OD")
    require(p.body_length_mm > p.lobe_radius_mm + 2.0, NAME, "body_length_mm", p.body_length_mm,
            "must exceed lobe_radius_mm + 2")
    require(p.shaft_bore_depth_mm + fits.MIN_WALL_MM <= p.body_length_mm, NAME,
            "shaft_bore_depth_mm", p.shaft_bore_depth_mm, "bore deeper than body_length_mm")
    if p.variant is LegVariant.OUTER:
        cf = p.cf_tube_diameter_mm + p.cf_clearance_mm
        require(cf + 2 * 2.0 <= p.cf_boss_diameter_mm, NAME, "cf_tube_diameter_mm",
                p.cf_tube_diameter_mm, "CF seat leaves < 2 mm wall in cf_boss_diameter_mm")
        require(-p.cf_offset_y_mm - 0.5 * cf >= 0.5 * max(p.bearing_od_mm, p.flange_diameter_mm) + 2.0,
                NAME, "cf_offset_y_mm", p.cf_offset_y_mm,
                "CF seat must lie above the hip bearing with >= 2 mm wall")
        if p.cf_ring_diameter_mm > 0.0:
            require(p.cf_ring_diameter_mm > p.cf_tube_diameter_mm, NAME, "cf_ring_diameter_mm",
                    p.cf_ring_diameter_mm, "the clamping ring must be larger than the tube")
            require(-p.cf_offset_y_mm - 0.5 * p.cf_ring_diameter_mm
                    >= 0.5 * max(p.bearing_od_mm, p.flange_diameter_mm) + 2.0, NAME,
                    "cf_offset_y_mm", p.cf_offset_y_mm,
                    "the ring saddle must lie above the hip bearing with >= 2 mm wall")
            require(isinstance(p.cf_clamps, int) and p.cf_clamps >= 1, NAME, "cf_clamps",
                    p.cf_clamps, "must be an int >= 1")
            require(0.5 * p.cf_clamp_screw_spacing_mm - 0.5 * fits.M3_CLEARANCE_MM
                    >= 0.5 * p.cf_ring_diameter_mm + fits.MIN_WALL_MM
                    and 0.5 * p.cf_clamp_screw_spacing_mm + 0.5 * fits.M3_CLEARANCE_MM
                    + fits.MIN_WALL_MM <= 0.5 * p.cf_saddle_width_mm, NAME,
                    "cf_clamp_screw_spacing_mm", p.cf_clamp_screw_spacing_mm,
                    "clamp screws must clear the ring saddle and the ear's ends")
        require(0.5 * p.belt_passage_width_mm + fits.MIN_WALL_MM
                <= 0.5 * p.shaft_spacing_mm - hub, NAME, "belt_passage_width_mm",
                p.belt_passage_width_mm, "belt channel cuts into the hub screw pattern")
        require(p.belt_passage_depth_mm < T - 2 * fits.MIN_WALL_MM, NAME, "belt_passage_depth_mm",
                p.belt_passage_depth_mm, "belt channel deeper than the part")


def _clamp_screws(p: HipJointThighParams) -> list[tuple[float, float]]:
    """(x, z) of the clamp screws through the saddle ear (mm): two per clamp."""
    T, n, s = part_thickness(p), p.cf_clamps, 0.5 * p.cf_clamp_screw_spacing_mm
    return [(x, T * (i + 0.5) / n) for i in range(n) for x in (-s, s)]


def _cuts(p: HipJointThighParams):
    T = part_thickness(p)
    cuts = [bearing_seats("hip", 0.0, 0.0, T, p.bearing_od_mm, p.bearing_width_mm,
                          p.hip_shaft_diameter_mm, p.segments, p.flange_diameter_mm,
                          p.flange_thickness_mm, passage_d=p.passage_diameter_mm)]
    for i, (x, z) in enumerate(shafts(p)):
        cuts.append(hub_shaft_bore(i, x, p.body_length_mm, z, -1, p.shaft_diameter_mm,
                                   p.shaft_clearance_mm, p.shaft_bore_depth_mm,
                                   p.hub_bolt_circle_mm, p.segments))
    return cuts


def build(p: HipJointThighParams) -> Manifold:
    validate(p)
    T = part_thickness(p)
    W, H, r = p.width_mm, p.body_length_mm, p.lobe_radius_mm
    solids = [
        box(-0.5 * W, 0.5 * W, r, H, 0.0, T),
        box(-r, r, 0.0, r + 1.0, 0.0, T),
        box(-0.5 * W, 0.5 * W, 0.5 * r, r + 1.0, 0.0, T),
        cylinder(2 * r, T, "z", (0, 0, 0), p.segments),
    ]
    cutters = list(merge(_cuts(p)).cutters)
    if p.variant is LegVariant.OUTER:
        rb = 0.5 * p.cf_boss_diameter_mm
        y = p.cf_offset_y_mm
        if p.cf_ring_diameter_mm > 0.0:
            # saddle: the ear ends on the plane through the tube axis; the rings lie in a
            # half-channel, the clamps bolt on the ear's face (M3 through holes)
            ws = 0.5 * p.cf_saddle_width_mm
            solids.append(box(-ws, ws, y, 0.0, 0.0, T))
            cutters.append(cylinder(p.cf_ring_diameter_mm + fits.SHAFT_CLEARANCE_MM,
                                    T + 2.0, "z", (0, y, -1.0), p.segments))
            for x, z in _clamp_screws(p):
                cutters.append(cylinder(fits.M3_CLEARANCE_MM, -y + 2.0, "y", (x, y - 1.0, z), 24))
        else:
            solids += [cylinder(p.cf_boss_diameter_mm, T, "z", (0, y, 0), p.segments),
                       box(-min(rb, r), min(rb, r), y, 0.0, 0.0, T)]
            cutters.append(cylinder(p.cf_tube_diameter_mm + p.cf_clearance_mm, T + 2.0, "z",
                                    (0, y, -1.0), p.segments))
        bw = 0.5 * p.belt_passage_width_mm
        cutters.append(box(-bw, bw, r + 1.0, H + 1.0, T - p.belt_passage_depth_mm, T + 1.0))
    return subtract_all(union_all(solids), cutters)


def regions(p: HipJointThighParams) -> dict[str, Region]:
    T = part_thickness(p)
    rs = list(merge(_cuts(p)).regions)
    if p.variant is LegVariant.OUTER:
        if p.cf_ring_diameter_mm > 0.0:
            rs.append(bore("hip.cf_seat", (0, p.cf_offset_y_mm, 0), (0, 0, 1),
                           p.cf_ring_diameter_mm + fits.SHAFT_CLEARANCE_MM, T,
                           p.cf_ring_diameter_mm, RegionKind.SEAT))
        else:
            rs.append(bore("hip.cf_seat", (0, p.cf_offset_y_mm, 0), (0, 0, 1),
                           p.cf_tube_diameter_mm + p.cf_clearance_mm, T, p.cf_tube_diameter_mm,
                           RegionKind.SEAT))
        yc = 0.5 * (p.lobe_radius_mm + 1.0 + p.body_length_mm)
        rs.append(face("hip.belt_passage", (0, yc, T - p.belt_passage_depth_mm), (0, 0, 1),
                       p.body_length_mm - p.lobe_radius_mm - 1.0))
    rs.append(face("thigh.bottom_face", (0, p.body_length_mm, 0.5 * T), (0, 1, 0), p.width_mm))
    return {r.name: r for r in rs}

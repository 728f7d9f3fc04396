"""Knee joint, thigh side: the lower printed piece of a thigh.

Frame: axes parallel to the thigh segment frame (x forward, y distal, z lateral = the knee
axis = print direction); origin on the knee axis (x = y = 0), bed z = 0.
The thigh shafts (Ø6) enter from the top face y = -body_length_mm (going +y), each held by
a 6 mm shaft hub (4 x M3, nut traps). The knee shaft (Ø4) runs in two 604ZZ bearings seated
from both z faces. A stop arm in front of the knee (x > 0, y > 0) rises by stop_lug_height_mm
above the top z face into the shank piece's layer; its stop face carries the TPU knee stop
and is the shank piece's front face rotated by hyperextension_deg (1°) about the knee axis
(hyperextension = the shank's lower end moving forward), offset by the pad thickness.
OUTER: 2 shafts at x = ±shaft_spacing/2, and a belt channel (open on the top z face) along y.
INNER: one piece spanning both inner legs: 4 shafts in two lateral rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import fits
from ._features import bearing_seats, hub_footprint_radius, hub_shaft_bore, merge, shifted_z
from ._geom import (Manifold, box, cylinder, require, require_nonneg, require_positive,
                    require_segments, subtract_all, union_all)
from ._layout import LegVariant, lateral_thickness, shaft_xz
from ._shaft_base import check_hub_patterns
from .regions import Region, face

NAME = "knee_joint_thigh"
SUSPECTS = ("width_mm", "thickness_mm", "shaft_spacing_mm", "body_length_mm", "lobe_radius_mm",
            "stop_lug_depth_mm", "belt_passage_width_mm")


@dataclass(frozen=True)
class KneeJointThighParams:
    """Thigh-side knee piece (mm, deg). Sizes chosen (the thesis has no drawings)."""

    variant: LegVariant = LegVariant.OUTER
    width_mm: float = 60.0               # along x
    thickness_mm: float = 20.0           # along z (outer; inner adds lateral_row_pitch_mm)
    lateral_row_pitch_mm: float = 40.0   # inner: z distance of the two shaft rows
    body_length_mm: float = 34.0         # knee axis -> top face (y)
    lobe_radius_mm: float = 14.0         # round end around the knee axis
    shaft_spacing_mm: float = 40.0       # x distance of the thigh shafts
    shaft_diameter_mm: float = 6.0
    shaft_clearance_mm: float = fits.SHAFT_CLEARANCE_MM
    shaft_bore_depth_mm: float = 18.0
    hub_bolt_circle_mm: float = fits.HUB_BOLT_CIRCLE_MM
    knee_shaft_diameter_mm: float = fits.B604_BORE_MM
    bearing_od_mm: float = fits.B604_OD_MM
    bearing_width_mm: float = fits.B604_WIDTH_MM
    shank_front_x_mm: float = 14.0       # the shank piece's front face x (= its width/2)
    hyperextension_deg: float = 1.0
    stop_pad_thickness_mm: float = 2.0   # TPU knee stop glued on the stop face
    stop_lug_depth_mm: float = 8.0       # arm depth in x beyond the stop face
    stop_lug_length_mm: float = 22.0     # arm reach below the knee axis (y)
    stop_lug_height_mm: float = 10.0     # rise above the top z face (into the shank layer)
    belt_passage_width_mm: float = 20.0  # outer only: channel width (x), centred on x = 0
    belt_passage_depth_mm: float = 8.0   # outer only: channel depth from the top z face
    lobe_thickness_mm: float = 0.0       # the knee lobe's thickness at the top z face (0: the
                                         # full thickness); the rest of the axle, on the bed
                                         # side of the lobe, is free for its collar and spacer
    bearings_per_seat: int = 1           # bearings stacked in each seat
    passage_diameter_mm: float = 0.0     # knee-shaft passage between the seats (0: shaft +
                                         # passage clearance; wider for spacers on the shaft)
    segments: int = 64


def part_thickness(p: KneeJointThighParams) -> float:
    return lateral_thickness(p.variant, p.thickness_mm, p.lateral_row_pitch_mm)


def lobe_thickness(p: KneeJointThighParams) -> float:
    """The knee lobe's thickness (mm), at the top z face."""
    return p.lobe_thickness_mm if p.lobe_thickness_mm > 0.0 else part_thickness(p)


def shafts(p: KneeJointThighParams) -> list[tuple[float, float]]:
    s = 0.5 * p.shaft_spacing_mm
    return shaft_xz(p.variant, [-s, s], p.thickness_mm, p.lateral_row_pitch_mm)


def stop_normal(p: KneeJointThighParams) -> np.ndarray:
    """n' = the shank front-face normal rotated by -hyperextension about z, shape (3,)."""
    t = math.radians(p.hyperextension_deg)
    return np.array([math.cos(t), -math.sin(t), 0.0])


def validate(p: KneeJointThighParams) -> None:
    require(isinstance(p.variant, LegVariant), NAME, "variant", p.variant, "must be a LegVariant")
    require_positive(NAME, p, "width_mm", "thickness_mm", "body_length_mm", "lobe_radius_mm",
                     "shaft_spacing_mm", "shaft_diameter_mm", "shaft_bore_depth_mm",
                     "hub_bolt_circle_mm", "knee_shaft_diameter_mm", "bearing_od_mm",
                     "bearing_width_mm", "shank_front_x_mm", "stop_lug_depth_mm",
                     "stop_lug_length_mm", "stop_lug_height_mm", "lateral_row_pitch_mm",
                     "belt_passage_width_mm", "belt_passage_depth_mm")
    require_nonneg(NAME, p, "shaft_clearance_mm", "hyperextension_deg", "stop_pad_thickness_mm")
    require_segments(NAME, p)
    require_nonneg(NAME, p, "lobe_thickness_mm", "passage_diameter_mm")
    require(isinstance(p.bearings_per_seat, int) and p.bearings_per_seat >= 1, NAME,
            "bearings_per_seat", p.bearings_per_seat, "must be an int >= 1")
    hub = hub_footprint_radius(p.hub_bolt_circle_mm)
    T = part_thickness(p)
    check_hub_patterns(NAME, p, hub)
    require(lobe_thickness(p) <= T, NAME, "lobe_thickness_mm", p.lobe_thickness_mm,
            "must not exceed the part's thickness")
    require(2 * p.bearings_per_seat * p.bearing_width_mm + 1.0 <= lobe_thickness(p), NAME,
            "thickness_mm", p.thickness_mm,
            "the two bearing seats need (lobe) thickness >= 2 x their depth + 1 mm")
    require(p.passage_diameter_mm == 0.0 or p.knee_shaft_diameter_mm < p.passage_diameter_mm
            <= p.bearing_od_mm - 1.0, NAME, "passage_diameter_mm", p.passage_diameter_mm,
            "must lie between the shaft and the bearing OD - 1 mm (the bearing's shoulder)")
    require(p.bearing_od_mm + 2 * 2.0 <= 2 * p.lobe_radius_mm, NAME, "bearing_od_mm",
            p.bearing_od_mm, "bearing seat leaves < 2 mm wall in lobe_radius_mm")
    require(p.knee_shaft_diameter_mm < p.bearing_od_mm - 2.0, NAME, "knee_shaft_diameter_mm",
            p.knee_shaft_diameter_mm, "must be smaller than the bearing OD")
    require(p.shaft_bore_depth_mm + fits.MIN_WALL_MM <= p.body_length_mm, NAME,
            "shaft_bore_depth_mm", p.shaft_bore_depth_mm, "bore deeper than body_length_mm")
    require(p.body_length_mm > p.lobe_radius_mm + 2.0, NAME, "body_length_mm", p.body_length_mm,
            "must exceed lobe_radius_mm + 2")
    stop_x = p.shank_front_x_mm + p.stop_pad_thickness_mm
    require(stop_x + p.stop_lug_depth_mm <= 0.5 * p.width_mm + 1e-9, NAME, "stop_lug_depth_mm",
            p.stop_lug_depth_mm, "stop arm sticks out of the width")
    if p.variant is LegVariant.OUTER:
        require(0.5 * p.belt_passage_width_mm + fits.MIN_WALL_MM
                <= 0.5 * p.shaft_spacing_mm - hub, NAME, "belt_passage_width_mm",
                p.belt_passage_width_mm, "belt channel cuts into the hub screw pattern")
        require(p.belt_passage_depth_mm < T - 2 * fits.MIN_WALL_MM, NAME, "belt_passage_depth_mm",
                p.belt_passage_depth_mm, "belt channel deeper than the part")


def _stop_arm(p: KneeJointThighParams) -> Manifold:
    T = part_thickness(p)
    stop_x = p.shank_front_x_mm + p.stop_pad_thickness_mm
    x1 = stop_x + p.stop_lug_depth_mm
    # from 1 mm inside the body's lower face (no coplanar contact where the lobe is thin)
    arm = box(stop_x - 3.0, x1, -p.lobe_radius_mm - 1.0, p.stop_lug_length_mm, 0.0,
              T + p.stop_lug_height_mm)
    # keep n'.p >= stop_x: half-space cutter = big box rotated by -hyperextension about z
    big = box(-200.0, stop_x, -200.0, 200.0, -1.0, T + p.stop_lug_height_mm + 1.0)
    big = big.rotate((0.0, 0.0, -p.hyperextension_deg))
    return arm - big


def build(p: KneeJointThighParams) -> Manifold:
    validate(p)
    T = part_thickness(p)
    W, H, r = p.width_mm, p.body_length_mm, p.lobe_radius_mm
    body = union_all([
        box(-0.5 * W, 0.5 * W, -H, -r, 0.0, T),
        box(-r, r, -r - 1.0, 0.0, 0.0, T),
        cylinder(2 * r, T, "z", (0, 0, 0), p.segments),
        # fillet-like web from the lobe to the full width
        box(-0.5 * W, 0.5 * W, -r - 1.0, -0.5 * r, 0.0, T),
        _stop_arm(p),
    ])
    z0 = T - lobe_thickness(p)
    if z0 > 0.0:
        # the lobe thinned from the bed side: a recess behind the stop arm, 0.5 mm below
        # the body's lower face (no coplanar faces)
        stop_x = p.shank_front_x_mm + p.stop_pad_thickness_mm
        body = body - box(-0.5 * W - 1.0, stop_x - 3.5, -r + 0.5, r + 1.0, -1.0, z0)
    cut = merge(_cuts(p))
    extra = []
    if p.variant is LegVariant.OUTER:
        bw = 0.5 * p.belt_passage_width_mm
        extra.append(box(-bw, bw, -H - 1.0, -r - 1.0, T - p.belt_passage_depth_mm, T + 1.0))
    return subtract_all(body, list(cut.cutters) + extra)


def _cuts(p: KneeJointThighParams):
    T = part_thickness(p)
    t = lobe_thickness(p)
    cuts = [shifted_z(bearing_seats("knee", 0.0, 0.0, t, p.bearing_od_mm, p.bearing_width_mm,
                                    p.knee_shaft_diameter_mm, p.segments,
                                    passage_d=p.passage_diameter_mm,
                                    depth=p.bearings_per_seat * p.bearing_width_mm), T - t)]
    for i, (x, z) in enumerate(shafts(p)):
        cuts.append(hub_shaft_bore(i, x, -p.body_length_mm, z, +1, p.shaft_diameter_mm,
                                   p.shaft_clearance_mm, p.shaft_bore_depth_mm,
                                   p.hub_bolt_circle_mm, p.segments))
    return cuts


def regions(p: KneeJointThighParams) -> dict[str, Region]:
    T = part_thickness(p)
    rs = list(merge(_cuts(p)).regions)
    n = stop_normal(p)
    stop_x = p.shank_front_x_mm + p.stop_pad_thickness_mm
    yc = 0.5 * p.stop_lug_length_mm
    # point on the stop plane n'.q = stop_x at y = yc
    xc = (stop_x - n[1] * yc) / n[0]
    rs.append(face("knee.stop_face", (xc, yc, T + 0.5 * p.stop_lug_height_mm), -n,
                   extent_mm=p.stop_lug_length_mm))
    rs.append(face("thigh.top_face", (0.0, -p.body_length_mm, 0.5 * T), (0, -1, 0), p.width_mm))
    return {r.name: r for r in rs}

"""Foot-shank piece: the removable circular-segment foot (PETG) with its TPU sole seat.

Frame: origin on the foot-circle centre, x forward, y towards the ground (the arc is
symmetric about +y), z lateral = print direction, bed z = 0 (the foot prints lying flat).
Outline: a circular segment of half-angle arc_half_angle_rad (radius R - sole + seat depth at
the side lips, R - sole in the seat) plus a deck of deck_height_mm above the chord. The sole
seat is a groove between two side lips (sole_lip_width_mm) that holds the TPU sole.
The shank shaft (Ø6, hub-mounted, 4 x M3) enters from the deck top at x = -R sin(eps) +
shaft_offset_x_mm, tilted by shaft_tilt_deg about z (positive: its lower end forward, as in
knee_joint_shank): with the foot origin placed at (R sin eps, L_B - R cos eps) in the shank
frame, the point "foot.shank_end" (on the rolling circle, eps behind the lowest point) lands
at (0, L_B), and the bore mouth at (shaft_offset_x_mm, L_B - R cos eps + deck top y).
IMU pocket (BNO055 + space beneath for damping material) open on the top z face.
INNER: a lateral (z) through hole for the shaft joining the two inner feet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from . import fits
from ._features import hub_footprint_radius, hub_shaft_bore, tilted_about_z
from ._geom import (Manifold, arc_points, box, cylinder, extrude_polygon, require,
                    require_nonneg, require_positive, require_segments, subtract_all)
from .regions import Region, RegionKind, bore, face, point

NAME = "foot"
SUSPECTS = ("arc_half_angle_rad", "deck_height_mm", "width_mm", "imu_pocket_x_mm", "shaft_offset_x_mm",
            "shaft_tilt_deg",
            "cross_shaft_x_mm", "eps_rad")


class FootVariant(Enum):
    OUTER = "outer"
    INNER = "inner"   # with the lateral through hole for the shaft joining the inner feet


@dataclass(frozen=True)
class FootParams:
    """Foot (mm, rad). R and eps from the thesis (Table 3-2); other sizes chosen."""

    variant: FootVariant = FootVariant.OUTER
    radius_mm: float = 120.0              # rolling radius R (sole outer surface)
    eps_rad: float = 0.3662               # shank end: eps behind the lowest point
    arc_half_angle_rad: float = 0.5       # printed arc ±0.5 rad (covers eps with 0.13 rad margin)
    width_mm: float = 24.0                # z
    deck_height_mm: float = 16.0          # body above the chord
    sole_thickness_mm: float = 3.0
    sole_seat_depth_mm: float = 1.5       # lip height above the seat
    sole_lip_width_mm: float = 2.0
    shaft_diameter_mm: float = 6.0
    shaft_clearance_mm: float = fits.SHAFT_CLEARANCE_MM
    shaft_bore_depth_mm: float = 12.0
    shaft_offset_x_mm: float = 0.0        # bore mouth x from the shank axis (forward +)
    shaft_tilt_deg: float = 0.0           # bore tilt about z (positive: lower end forward)
    hub_bolt_circle_mm: float = fits.HUB_BOLT_CIRCLE_MM
    imu_pocket_length_mm: float = 27.5    # x (BNO055 board 26.7 x 20.3 + clearance)
    imu_pocket_height_mm: float = 21.0    # y
    imu_pocket_depth_mm: float = 8.0      # z, from the top face (board 4 mm + damping space)
    imu_pocket_x_mm: float = 14.0         # pocket centre x
    cross_shaft_diameter_mm: float = 6.0  # inner only
    cross_shaft_clearance_mm: float = fits.SHAFT_CLEARANCE_MM
    cross_shaft_x_mm: float = -14.0
    segments: int = 256                   # per full circle (arc); holes use the same count


def seat_radius(p: FootParams) -> float:
    return p.radius_mm - p.sole_thickness_mm


def lip_radius(p: FootParams) -> float:
    return seat_radius(p) + p.sole_seat_depth_mm


def deck_top_y(p: FootParams) -> float:
    return lip_radius(p) * math.cos(p.arc_half_angle_rad) - p.deck_height_mm


def hub_x(p: FootParams) -> float:
    """x of the shank-shaft bore mouth on the deck top, mm, foot frame."""
    return -p.radius_mm * math.sin(p.eps_rad) + p.shaft_offset_x_mm


def _bore_drift(p: FootParams) -> float:
    """|x shift| of the bore bottom from its mouth caused by the tilt, mm."""
    return p.shaft_bore_depth_mm * abs(math.sin(math.radians(p.shaft_tilt_deg)))


def profile(p: FootParams) -> np.ndarray:
    """CCW outline (lip radius) in the x-y plane, shape (n, 2), mm."""
    a, rl = p.arc_half_angle_rad, lip_radius(p)
    arc = arc_points(rl, a, -a, p.segments)
    y0 = deck_top_y(p)
    pts = np.vstack([arc, [[arc[-1, 0], y0], [arc[0, 0], y0]]])
    x, y = pts[:, 0], pts[:, 1]
    area2 = np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)
    return pts if area2 > 0 else pts[::-1]


def _imu_box(p: FootParams):
    x0 = p.imu_pocket_x_mm - 0.5 * p.imu_pocket_length_mm
    x1 = x0 + p.imu_pocket_length_mm
    y0 = deck_top_y(p) + 2.0
    return x0, x1, y0, y0 + p.imu_pocket_height_mm


def validate(p: FootParams) -> None:
    require(isinstance(p.variant, FootVariant), NAME, "variant", p.variant, "must be a FootVariant")
    require_positive(NAME, p, "radius_mm", "eps_rad", "arc_half_angle_rad", "width_mm",
                     "deck_height_mm", "sole_thickness_mm", "sole_lip_width_mm",
                     "shaft_diameter_mm", "shaft_bore_depth_mm", "hub_bolt_circle_mm",
                     "imu_pocket_length_mm", "imu_pocket_height_mm", "imu_pocket_depth_mm",
                     "cross_shaft_diameter_mm")
    require_nonneg(NAME, p, "sole_seat_depth_mm", "shaft_clearance_mm", "cross_shaft_clearance_mm")
    require_segments(NAME, p)
    require(p.arc_half_angle_rad < 0.5 * math.pi, NAME, "arc_half_angle_rad",
            p.arc_half_angle_rad, "must be < pi/2")
    require(p.eps_rad < p.arc_half_angle_rad, NAME, "eps_rad", p.eps_rad,
            "shank end must lie on the printed arc (eps < arc_half_angle_rad)")
    require(p.sole_thickness_mm + p.deck_height_mm < p.radius_mm, NAME, "sole_thickness_mm",
            p.sole_thickness_mm, "too thick for radius_mm")
    require(p.sole_seat_depth_mm < p.sole_thickness_mm, NAME, "sole_seat_depth_mm",
            p.sole_seat_depth_mm, "must be < sole_thickness_mm")
    require(2 * p.sole_lip_width_mm + 2.0 < p.width_mm, NAME, "sole_lip_width_mm",
            p.sole_lip_width_mm, "lips leave no sole seat")
    hub = hub_footprint_radius(p.hub_bolt_circle_mm)
    half_chord = lip_radius(p) * math.sin(p.arc_half_angle_rad)
    require(abs(p.shaft_tilt_deg) <= 15.0, NAME, "shaft_tilt_deg", p.shaft_tilt_deg,
            "must be within ±15°")
    # The hub pattern (centred on the bore mouth, x = -R sin(eps) + shaft_offset_x_mm) must
    # stay on the deck: |hub_x| + hub + wall <= half chord. R and eps come from Table 3-2,
    # so the free choice it constrains is shaft_offset_x_mm; with no room at all, the arc.
    room = half_chord - hub - fits.MIN_WALL_MM
    require(room >= 0.0, NAME, "arc_half_angle_rad", p.arc_half_angle_rad,
            f"the deck (half chord {half_chord:.4g} mm) is too short for the hub pattern "
            f"(radius {hub:.4g} mm + {fits.MIN_WALL_MM} mm wall)")
    centre = p.radius_mm * math.sin(p.eps_rad)
    require(abs(hub_x(p)) <= room, NAME, "shaft_offset_x_mm", p.shaft_offset_x_mm,
            f"the hub pattern runs off the deck: with radius_mm = {p.radius_mm:g}, eps_rad = "
            f"{p.eps_rad:g} and arc_half_angle_rad = {p.arc_half_angle_rad:g} it must lie in "
            f"[{centre - room:.4g}, {centre + room:.4g}] mm")
    require(hub + fits.MIN_WALL_MM <= 0.5 * p.width_mm, NAME, "width_mm", p.width_mm,
            "hub screw pattern does not fit in the width")
    # shaft bore bottom must stay inside the body above the seat
    xb = hub_x(p)
    t = math.radians(p.shaft_tilt_deg)
    x_bot = xb + p.shaft_bore_depth_mm * math.sin(t)
    y_seat = math.sqrt(max(seat_radius(p) ** 2 - (abs(x_bot) + 3.5) ** 2, 0.0))
    require(deck_top_y(p) + p.shaft_bore_depth_mm * math.cos(t) + 2.0 <= y_seat, NAME,
            "shaft_bore_depth_mm", p.shaft_bore_depth_mm, "shaft bore reaches the sole seat")
    keep = hub + 1.0 + _bore_drift(p)      # half-width of the hub pattern's keep-out in x
    require(p.imu_pocket_depth_mm <= p.width_mm - 2.0, NAME, "imu_pocket_depth_mm",
            p.imu_pocket_depth_mm, "pocket deeper than the foot")
    x0, x1, y0, y1 = _imu_box(p)
    for xc in (x0, x1):
        require(math.hypot(xc, y1) + 1.5 <= seat_radius(p), NAME, "imu_pocket_height_mm",
                p.imu_pocket_height_mm, "IMU pocket breaks through the sole seat")
        require(abs(xc) + 1.5 <= seat_radius(p) * math.sin(p.arc_half_angle_rad), NAME,
                "imu_pocket_x_mm", p.imu_pocket_x_mm, "IMU pocket runs off the deck")
    require(x0 > xb + keep or x1 < xb - keep, NAME, "imu_pocket_x_mm", p.imu_pocket_x_mm,
            "IMU pocket overlaps the hub pattern")
    if p.variant is FootVariant.INNER:
        d = p.cross_shaft_diameter_mm + p.cross_shaft_clearance_mm
        xc, yc = p.cross_shaft_x_mm, _cross_y(p)
        clear_hub = abs(xc - xb) > keep + 0.5 * d
        clear_imu = xc + 0.5 * d + 1.0 < x0 or xc - 0.5 * d - 1.0 > x1
        require(clear_hub and clear_imu, NAME, "cross_shaft_x_mm",
                p.cross_shaft_x_mm, "cross-shaft hole overlaps the hub pattern or the IMU pocket")
        require(yc - 0.5 * d >= deck_top_y(p) + 2.0 and
                math.hypot(abs(xc) + 0.5 * d, yc + 0.5 * d) + 1.5 <= seat_radius(p), NAME,
                "cross_shaft_diameter_mm", p.cross_shaft_diameter_mm, "cross-shaft hole breaks out")


def _cross_y(p: FootParams) -> float:
    return deck_top_y(p) + 0.5 * p.deck_height_mm


def _hub(p: FootParams):
    c = hub_shaft_bore(0, hub_x(p), deck_top_y(p), 0.5 * p.width_mm, +1, p.shaft_diameter_mm,
                       p.shaft_clearance_mm, p.shaft_bore_depth_mm, p.hub_bolt_circle_mm, 64,
                       spot_face_d=(fits.HUB_OD_MM + fits.SPOT_FACE_ALLOWANCE_MM
                                    if p.shaft_tilt_deg else 0.0))
    return tilted_about_z(c, hub_x(p), deck_top_y(p), p.shaft_tilt_deg)


def build(p: FootParams) -> Manifold:
    validate(p)
    w, a = p.width_mm, p.arc_half_angle_rad
    body = extrude_polygon(profile(p), w)
    # sole seat groove: annular sector between seat radius and beyond the lip, between the lips
    rs, rl = seat_radius(p), lip_radius(p) + 1.0
    groove = np.vstack([arc_points(rl, a + 0.05, -a - 0.05, p.segments),
                        arc_points(rs, -a - 0.05, a + 0.05, p.segments)])
    x, y = groove[:, 0], groove[:, 1]
    if np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) < 0:
        groove = groove[::-1]
    cutters = [extrude_polygon(groove, w - 2 * p.sole_lip_width_mm, p.sole_lip_width_mm)]
    cutters += list(_hub(p).cutters)
    x0, x1, y0, y1 = _imu_box(p)
    cutters.append(box(x0, x1, y0, y1, w - p.imu_pocket_depth_mm, w + 1.0))
    if p.variant is FootVariant.INNER:
        d = p.cross_shaft_diameter_mm + p.cross_shaft_clearance_mm
        cutters.append(cylinder(d, w + 2.0, "z", (p.cross_shaft_x_mm, _cross_y(p), -1.0), 64))
    return subtract_all(body, cutters)


def regions(p: FootParams) -> dict[str, Region]:
    w, a, R = p.width_mm, p.arc_half_angle_rad, p.radius_mm
    rs = list(_hub(p).regions)
    rs.append(face("foot.contact_arc", (0, 0, 0.5 * w), (0, 0, 1), 2 * a * R, radius_mm=R))
    rs.append(Region("foot.sole_seat", RegionKind.SEAT, (0.0, 0.0, 0.5 * w), (0.0, 0.0, 1.0),
                     seat_radius(p), w - 2 * p.sole_lip_width_mm))
    rs.append(face("foot.hub_face", (hub_x(p), deck_top_y(p), 0.5 * w), (0, -1, 0),
                   p.hub_bolt_circle_mm))
    x0, x1, y0, y1 = _imu_box(p)
    rs.append(Region("foot.imu_pocket", RegionKind.SEAT,
                     (0.5 * (x0 + x1), 0.5 * (y0 + y1), w - 0.5 * p.imu_pocket_depth_mm),
                     (0.0, 0.0, 1.0), None, p.imu_pocket_depth_mm))
    rs.append(point("foot.shank_end", (-R * math.sin(p.eps_rad), R * math.cos(p.eps_rad), 0.5 * w)))
    rs.append(point("foot.arc_rear_end", (-R * math.sin(a), R * math.cos(a), 0.5 * w)))
    rs.append(point("foot.arc_front_end", (R * math.sin(a), R * math.cos(a), 0.5 * w)))
    if p.variant is FootVariant.INNER:
        d = p.cross_shaft_diameter_mm + p.cross_shaft_clearance_mm
        rs.append(bore("foot.cross_shaft_bore", (p.cross_shaft_x_mm, _cross_y(p), 0.0), (0, 0, 1),
                       d, w, p.cross_shaft_diameter_mm))
    return {r.name: r for r in rs}

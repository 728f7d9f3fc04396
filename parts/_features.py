"""Reusable cut features: hub-mounted shaft bores, bearing seats (mm, pure)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import fits
from ._geom import Manifold, cylinder, hex_prism, hub_screw_offsets, nut_trap_af, nut_trap_t
from .regions import Region, RegionKind, bore


@dataclass(frozen=True)
class Cut:
    """Solids to subtract and the regions they create."""

    cutters: tuple[Manifold, ...]
    regions: tuple[Region, ...]


def hub_shaft_bore(index: int, x: float, y_face: float, z: float, into: int,
                   shaft_d: float, clearance: float, depth: float, bolt_circle: float,
                   segments: int, screw_depth: float = fits.HUB_SCREW_DEPTH_MM,
                   spot_face_d: float = 0.0) -> Cut:
    """Blind Ø(shaft+clearance) bore along y from the face y = y_face into the part.

    ``into`` = +1: the part lies at y > y_face; -1: at y < y_face. Around the bore, the 4 M3
    screw holes of a 6 mm shaft hub (bolt circle ``bolt_circle``, 45 deg pattern in x-z),
    ``screw_depth`` deep, each with an embedded M3 nut trap (inserted at a print pause) at its
    bottom. ``spot_face_d`` > 0 adds a Ø``spot_face_d`` cutter just outside the face, on the
    bore axis: it removes nothing from a straight bore, and once the cut is tilted (see
    :func:`tilted_about_z`) it is the spot face square to the bore on which the hub's flange
    seats. Regions: shaft_bore_{index}, hub_screw_{index}_{j}, nut_trap_{index}_{j}.
    """
    d = shaft_d + clearance
    # each cutter extends 1 mm out of the face so the mouth is clean (one solid: no slivers)
    y0 = y_face - 1.0 if into > 0 else y_face - depth
    cutters = [cylinder(d, depth + 1.0, "y", (x, y0, z), segments)]
    regs = [bore(f"shaft_bore_{index}", (x, y_face, z), (0, into, 0), d, depth, shaft_d)]
    if spot_face_d > 0.0:
        # 0.05 mm into the part: the tilted spot face then meets the face along no edge
        ys = y_face - 3.0 if into > 0 else y_face - 0.05
        cutters.append(cylinder(spot_face_d, 3.05, "y", (x, ys, z), segments))
    af, nt = nut_trap_af(fits.M3_NUT_AF_MM), nut_trap_t(fits.M3_NUT_T_MM)
    for j, (du, dv) in enumerate(hub_screw_offsets(bolt_circle)):
        sx, sz = x + du, z + dv
        ys = y_face - 1.0 if into > 0 else y_face - screw_depth
        cutters.append(cylinder(fits.M3_CLEARANCE_MM, screw_depth + 1.0, "y", (sx, ys, sz), 16))
        y_nut = y_face + into * (screw_depth - nt - 1.0)
        yn0 = y_nut if into > 0 else y_nut - nt
        cutters.append(hex_prism(af, nt, "y", (sx, yn0, sz)))
        regs.append(bore(f"hub_screw_{index}_{j}", (sx, y_face, sz), (0, into, 0),
                         fits.M3_CLEARANCE_MM, screw_depth, fits.M3_D_MM))
        regs.append(bore(f"nut_trap_{index}_{j}", (sx, yn0 if into > 0 else yn0 + nt, sz),
                         (0, into, 0), af, nt, fits.M3_NUT_AF_MM, kind=RegionKind.SEAT))
    return Cut(tuple(cutters), tuple(regs))


def hub_footprint_radius(bolt_circle: float) -> float:
    """Half-extent (mm) in x and z of the hub screw pattern incl. the nut traps."""
    d = 0.5 * bolt_circle / 2 ** 0.5
    return d + 0.5 * nut_trap_af(fits.M3_NUT_AF_MM) / (3 ** 0.5 / 2)


def bearing_seats(prefix: str, x: float, y: float, thickness: float, od: float, width: float,
                  shaft_d: float, segments: int, flange_d: float = 0.0,
                  flange_t: float = 0.0, passage_d: float = 0.0, depth: float = 0.0) -> Cut:
    """Two bearing seats along z at (x, y): one from z = 0 and one from z = thickness, a shaft
    passage between them, and (if flange_d > 0) flange counterbores. Regions
    {prefix}.bearing_seat_0/1, {prefix}.shaft_passage, {prefix}.flange_seat_0/1."""
    sd = od + fits.BEARING_SEAT_ALLOWANCE_MM
    pd = passage_d if passage_d > 0.0 else shaft_d + fits.SHAFT_PASSAGE_CLEARANCE_MM
    width = depth if depth > 0.0 else width
    T = thickness
    cutters = [
        cylinder(sd, width + 1.0, "z", (x, y, -1.0), segments),
        cylinder(sd, width + 1.0, "z", (x, y, T - width), segments),
        cylinder(pd, T + 2.0, "z", (x, y, -1.0), segments),
    ]
    regs = [
        bore(f"{prefix}.bearing_seat_0", (x, y, 0.0), (0, 0, 1), sd, width, od, RegionKind.SEAT),
        bore(f"{prefix}.bearing_seat_1", (x, y, T), (0, 0, -1), sd, width, od, RegionKind.SEAT),
        bore(f"{prefix}.shaft_passage", (x, y, 0.0), (0, 0, 1), pd, T, shaft_d),
    ]
    if flange_d > 0:
        fd = flange_d + fits.FLANGE_ALLOWANCE_MM
        ft = flange_t + fits.FLANGE_DEPTH_ALLOWANCE_MM
        cutters += [cylinder(fd, ft + 1.0, "z", (x, y, -1.0), segments),
                    cylinder(fd, ft + 1.0, "z", (x, y, T - ft), segments)]
        regs += [bore(f"{prefix}.flange_seat_0", (x, y, 0.0), (0, 0, 1), fd, ft, flange_d,
                      RegionKind.SEAT),
                 bore(f"{prefix}.flange_seat_1", (x, y, T), (0, 0, -1), fd, ft, flange_d,
                      RegionKind.SEAT)]
    return Cut(tuple(cutters), tuple(regs))


def merge(cuts) -> Cut:
    cs, rs = [], []
    for c in cuts:
        cs += list(c.cutters)
        rs += list(c.regions)
    return Cut(tuple(cs), tuple(rs))


def shifted_z(cut: Cut, dz: float) -> Cut:
    """``cut`` (cutters and regions) moved by ``dz`` (mm) along z."""
    if dz == 0.0:
        return cut
    cutters = tuple(k.translate((0.0, 0.0, dz)) for k in cut.cutters)
    regs = tuple(replace(r, centre_mm=tuple(float(v) for v in r.centre_array() + (0.0, 0.0, dz)))
                 for r in cut.regions)
    return Cut(cutters, regs)


def tilted_about_z(cut: Cut, x: float, y: float, tilt_deg: float) -> Cut:
    """``cut`` (cutters and regions) rotated by ``-tilt_deg`` about the z axis through (x, y).

    The sign matches the shank convention: a bore along +y (downwards, distal) with
    ``tilt_deg > 0`` has its lower (+y) end moved forward (+x); a bore along -y from a
    bottom face has its upper end moved backward, i.e. the shaft's lower end forward.
    """
    if tilt_deg == 0.0:
        return cut
    t = math.radians(-tilt_deg)
    c, s = math.cos(t), math.sin(t)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    o = np.array([x, y, 0.0])
    cutters = tuple(k.translate((-x, -y, 0.0)).rotate((0.0, 0.0, -tilt_deg)).translate((x, y, 0.0))
                    for k in cut.cutters)
    regs = tuple(replace(r, centre_mm=tuple(float(v) for v in rot @ (r.centre_array() - o) + o),
                         axis=tuple(float(v) for v in rot @ r.axis_array()))
                 for r in cut.regions)
    return Cut(cutters, regs)

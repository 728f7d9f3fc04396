"""Planar walker parameters (:mod:`pipeline.model`) from the segments' mass properties.

Each planar leg is a physical pair: ``outer`` = OUTER_THIGH + OUTER_SHANK, ``inner`` =
INNER_THIGH + INNER_SHANK; the two legs are kept separate. From a segment (segment frame,
origin on the proximal joint axis, x forward, y distal, z the joint axis):

- mass  m = segment mass [kg]
- I     = I_zz about the segment CoM [kg m^2] (the sagittal axis)
- l     = CoM · y [m] (along the axis, from the proximal joint)
- l_X   = CoM · x [m] (across the axis, positive forward)
- L     = the segment's length from the BOM [m]

The shank's foot gives R and ε; the knee stop gives k, d and the stop angle. The hip is
the HIP segment: M = its mass, I_H = its I_zz about the hip axis (the frame origin), as
pipeline/model.py defines it. The planar model has the hip mass on the hip axis; the hip
CoM's offset from the axis is reported (:attr:`PlanarDerivation.hip_com_m`), not modelled.

Mass convention (:class:`LegConvention`). ``PAIR``: a planar leg carries the mass and
inertia of the whole physical pair and M the whole hip; k, d are then the pair's (two
physical stops in parallel). ``PHYSICAL_LEG``: the "half robot" — every mass and inertia
(legs, M, I_H) halved, k and d per physical stop. The two give the same motion (the
Lagrangian and the stop torques scale by the same factor). Which one Table 3-2 uses is
not stated in the thesis. We use ``PAIR``: the inner thigh carries four shafts "to match
the outer pair's mass", and Table 3-2's legs with a reduced hip give the as-built 3.7 kg
(README, "How close the default design is to Table 3-2").
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from pipeline.core.errors import ValidationError
from pipeline.core.units import GRAVITY_M_S2
from pipeline.design.bom import Bom, FootGeometry, KneeStop, SegmentName
from pipeline.design.segments import SegmentProps
from pipeline.model import LEG_NAMES, PlanarLeg, PlanarWalker

LEG_SEGMENTS: dict[str, tuple[SegmentName, SegmentName]] = {
    "outer": (SegmentName.OUTER_THIGH, SegmentName.OUTER_SHANK),
    "inner": (SegmentName.INNER_THIGH, SegmentName.INNER_SHANK),
}


class LegConvention(enum.Enum):
    """How the physical pairs map to planar masses (module docstring)."""

    PAIR = "pair"
    PHYSICAL_LEG = "physical_leg"

    @property
    def mass_scale(self) -> float:
        """Factor applied to every segment mass and inertia."""
        return 1.0 if self is LegConvention.PAIR else 0.5


DEFAULT_CONVENTION = LegConvention.PAIR  # the module docstring says why


@dataclass(frozen=True)
class SegmentPlanar:
    """Planar view of one segment (SI): mass, I_zz at the CoM, CoM (x across, y along)."""

    mass_kg: float
    inertia_zz_com_kg_m2: float
    com_along_m: float
    com_across_m: float
    com_lateral_m: float


def segment_planar(seg: SegmentProps) -> SegmentPlanar:
    """Planar quantities of a segment (see the module docstring)."""
    p = seg.props
    return SegmentPlanar(p.mass_kg, float(p.inertia_com_kg_m2[2, 2]), float(p.com_m[1]),
                         float(p.com_m[0]), float(p.com_m[2]))


def planar_leg(thigh: SegmentProps, shank: SegmentProps, foot: FootGeometry | None,
               knee: KneeStop, mass_scale: float = 1.0) -> PlanarLeg:
    """One planar leg from its thigh and shank segments, the shank's foot and the knee stop.

    ``mass_scale`` multiplies masses and inertias (:class:`LegConvention`).
    """
    problems = []
    for seg in (thigh, shank):
        if seg.length_m is None or not seg.length_m > 0:
            problems.append(f"segment {seg.name.value}: length must be > 0, got {seg.length_m!r}")
        if not seg.props.mass_kg > 0:
            problems.append(f"segment {seg.name.value}: has no mass (no parts placed?)")
    if foot is None:
        problems.append(f"segment {shank.name.value}: a shank needs a foot (radius, eps)")
    if problems:
        raise ValidationError(problems)
    u, b, f = segment_planar(thigh), segment_planar(shank), mass_scale
    return PlanarLeg(
        m_U=f * u.mass_kg, I_U=f * u.inertia_zz_com_kg_m2, L_U=float(thigh.length_m),
        l_U=u.com_along_m, l_UX=u.com_across_m,
        m_B=f * b.mass_kg, I_B=f * b.inertia_zz_com_kg_m2, L_B=float(shank.length_m),
        l_B=b.com_along_m,
        l_BX=b.com_across_m,
        R=float(foot.radius_m), eps=float(foot.eps_rad),
        foot_arc=float(foot.arc_half_rad) if foot.arc_half_rad is not None else 0.0,
        k=float(knee.stiffness_nm_per_rad), d=float(knee.damping_nms_per_rad),
        knee_stop=float(knee.hyperextension_rad),
    )


@dataclass(frozen=True, eq=False)
class PlanarDerivation:
    """The planar walker and the numbers behind it."""

    walker: PlanarWalker
    hip_com_m: np.ndarray  # (3,) hip CoM in the hip frame [m]
    total_mass_kg: float   # sum of all segments (the whole physical robot) [kg]
    convention: LegConvention = DEFAULT_CONVENTION


def planar_walker(bom: Bom, segments: Mapping[SegmentName, SegmentProps],
                  g: float = GRAVITY_M_S2,
                  convention: LegConvention = DEFAULT_CONVENTION) -> PlanarDerivation:
    """The :class:`pipeline.model.PlanarWalker` of a composed BOM (legs kept separate)."""
    f = convention.mass_scale
    missing = [n.value for n in SegmentName if n not in segments]
    if missing:
        raise ValidationError([f"assembly: segment {m} is missing" for m in missing])
    legs = {}
    for leg in LEG_NAMES:
        thigh_name, shank_name = LEG_SEGMENTS[leg]
        legs[leg] = planar_leg(segments[thigh_name], segments[shank_name],
                               bom.segments[shank_name].foot, bom.knee_stop, f)
    hip = segments[SegmentName.HIP].props
    i_h = float(hip.about(np.zeros(3))[2, 2]) if hip.mass_kg > 0 else 0.0
    walker = PlanarWalker(outer=legs["outer"], inner=legs["inner"], M=f * hip.mass_kg,
                          I_H=f * i_h, g=g)
    mass = sum(s.props.mass_kg for s in segments.values())
    return PlanarDerivation(walker, np.array(hip.com_m), mass, convention)


__all__ = ["DEFAULT_CONVENTION", "LEG_SEGMENTS", "LegConvention", "PlanarDerivation",
           "SegmentPlanar", "planar_leg", "planar_walker", "segment_planar"]

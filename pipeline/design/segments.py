"""Compose each BOM segment's placed parts into the segment's mass properties.

Frames (:mod:`pipeline.design.bom.types`): a segment frame has its origin on the proximal joint
axis, x forward, y along the segment pointing distally, z = x × y (the joint axis). A
placement maps part → segment: ``p_segment = R p_part + position``. A mirrored copy
(``mirror_z``) is the reflection of the placed part through the segment's z = 0 plane:
``p_segment = M (R p_part + position)``, ``M = diag(1, 1, -1)``.

Everything is SI; each segment's result is the :class:`pipeline.design.massprops.MassProps`
of the whole segment (CoM and inertia about the CoM, segment axes, frame label
``"segment:<name>"``) plus every placement line's contribution for the report.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from pipeline.core.errors import ValidationError
from pipeline.design.bom import AXIS_ROTATION, Bom, BoughtPart, PartKind, PrimitiveKind, Segment, SegmentName
from pipeline.design.massprops import MassProps, box, cylinder, point_mass, total, tube

MIRROR_Z = np.diag([1.0, 1.0, -1.0])


def segment_frame(name: SegmentName) -> str:
    """Frame label of a segment's mass properties."""
    return f"segment:{name.value}"


def part_frame(name: str) -> str:
    """Frame label of a part's own mass properties (part frame, z = print direction)."""
    return f"part:{name}"


@dataclass(frozen=True, eq=False)
class Contribution:
    """One placement line in a segment: ``copies`` units of ``part`` (mirrored copies
    included), their combined mass properties in the segment frame."""

    label: str
    part: str
    kind: PartKind
    copies: int
    props: MassProps


@dataclass(frozen=True, eq=False)
class SegmentProps:
    """A segment's mass properties (segment frame, SI) and its contributions."""

    name: SegmentName
    props: MassProps
    contributions: tuple[Contribution, ...]
    length_m: float | None


def bought_props(part: BoughtPart) -> MassProps:
    """One unit of a bought part: uniform density over its primitive, part frame."""
    g, m, frame = part.geometry, part.mass_kg, part_frame(part.name)
    kind = g.kind
    if kind is PrimitiveKind.POINT:
        return point_mass(m, frame)
    if kind is PrimitiveKind.CYLINDER:
        return cylinder(m, g.diameter_m, g.length_m, frame)
    if kind is PrimitiveKind.TUBE:
        return tube(m, g.outer_diameter_m, g.inner_diameter_m, g.length_m, frame)
    if kind is PrimitiveKind.BOX:
        if not g.bores:
            return box(m, g.size_m, frame)
        # uniform density over the box less its bores: the box's props minus each bore's
        rho = m / g.volume_m3
        props = box(rho * g.solid_volume_m3, g.size_m, frame)
        for b in g.bores:
            c = cylinder(rho * g.bore_volume_m3(b), b.diameter_m, g.size_m[b.axis.index], frame)
            props = props - c.transformed(AXIS_ROTATION[b.axis], np.asarray(b.at_m), frame)
        return props
    raise ValueError(f"{part.name}: unknown primitive kind {kind!r}")


def place(props: MassProps, rotation: np.ndarray, position_m: np.ndarray, mirrored: bool,
          quantity: int, frame: str) -> MassProps:
    """``quantity`` copies of a part (part frame) at one pose, in the segment frame.

    ``rotation``/``position_m`` are the pose as given by ``Placement.poses()``: for a
    mirrored pose they are already reflected (``M R M``, ``M p``) and the solid is the
    reflected one, so the part is first reflected through its own z = 0.
    """
    if mirrored:
        props = props.transformed(MIRROR_Z, np.zeros(3))
    return props.transformed(rotation, position_m, frame).scaled(float(quantity))


def compose_segment(segment: Segment, part_props: Mapping[str, MassProps]) -> SegmentProps:
    """Mass properties of one segment from the per-unit properties of its parts.

    Parameters
    ----------
    segment : pipeline.design.bom.Segment
    part_props : mapping part name → MassProps of one unit in its part frame (SI).
    """
    frame = segment_frame(segment.name)
    contributions = []
    for pl in segment.placements:
        if pl.part not in part_props:
            raise ValidationError([f"segment {segment.name.value}: placement {pl.label!r}: "
                                   f"no mass properties for part {pl.part!r}"])
        unit = part_props[pl.part]
        line = total((place(unit, r, p, mirrored, pl.quantity, frame)
                      for p, r, mirrored in pl.poses()), frame)
        contributions.append(Contribution(pl.label, pl.part, pl.part_kind, pl.copies, line))
    seg_total = total((c.props for c in contributions), frame)
    return SegmentProps(segment.name, seg_total, tuple(contributions), segment.length_m)


def compose_segments(bom: Bom, printed_props: Mapping[str, MassProps]
                     ) -> dict[SegmentName, SegmentProps]:
    """Every segment of ``bom``; ``printed_props``: one unit of each printed part."""
    props: dict[str, MassProps] = {n: bought_props(p) for n, p in bom.bought.items()}
    props.update(printed_props)
    return {name: compose_segment(seg, props) for name, seg in bom.segments.items()}


def robot_mass_kg(segments: Mapping[SegmentName, SegmentProps]) -> float:
    """Total mass of all segments [kg]."""
    return sum(s.props.mass_kg for s in segments.values())


__all__ = [
    "Contribution", "SegmentProps", "bought_props", "compose_segment", "compose_segments",
    "part_frame", "place", "robot_mass_kg", "segment_frame",
]

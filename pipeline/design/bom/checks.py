"""Checks across the BOM files: one name per part, every unit of a part placed (or
spare), and each foot's radius and printed arc agreeing with its foot part."""

from __future__ import annotations

from dataclasses import is_dataclass, replace
from typing import Any, Mapping

from pipeline.core.units import MM
from pipeline.core.yamlsrc import YamlSource
from pipeline.design.bom.types import PrintedPart, Segment, SegmentName


def check_unique_names(bought_names: set[str], printed_names: set[str],
                       printed_src: YamlSource) -> None:
    """A part name may be used in bought.yaml or printed.yaml, not both."""
    for name in sorted(bought_names & printed_names):
        printed_src.problem(("parts", name), f"part name {name!r} is also used in bought.yaml "
                            "(names must be unique across bought and printed parts)")


def check_quantities(parts: Mapping[str, Any], src: YamlSource, counts: dict[str, int],
                     skip: set[str] | None, placed_lines: dict[str, list[int]],
                     asm: YamlSource) -> None:
    """placed + spare = quantity for every part of ``parts`` (listed in ``src``), except
    those in ``skip`` (an invalid placement of theirs was reported; None: all)."""
    if skip is None:
        return
    for name, part in parts.items():
        if name in skip:
            continue
        placed = counts.get(name, 0)
        if placed + part.spare != part.quantity:
            where = placed_lines.get(name)
            at = (f"placed in {asm.display} line(s) " + ", ".join(map(str, where))) if where \
                else f"not placed in {asm.display}"
            src.problem(("parts", name, "quantity"),
                        f"quantity mismatch for {name!r}: the BOM lists {part.quantity} but "
                        f"{placed} are placed + {part.spare} spare = {placed + part.spare} ({at}); "
                        "placed + spare must equal quantity", value_line=True)


def check_feet(segments: dict[SegmentName, Segment], printed: Mapping[str, PrintedPart],
               asm: YamlSource) -> None:
    """A foot generator's radius parameter (if it has one) must equal the segment's foot R;
    the printed arc (``arc_half_angle_rad``) of the segment's foot parts is stored in its
    foot (all foot parts of a segment must agree, and the arc must reach the shank end).
    ``segments`` is updated in place."""
    for key, seg in list(segments.items()):
        if seg.foot is None:
            continue
        arcs = {getattr(printed[p.part].params, "arc_half_angle_rad", None) for p in seg.placements
                if p.part in printed and printed[p.part].generator == "foot"}
        arcs.discard(None)
        if len(arcs) > 1:
            asm.problem(("segments", seg.name.value, "placements"),
                        f"the foot parts of {seg.name.value} have different printed arcs "
                        f"(arc_half_angle_rad {sorted(arcs)}); one leg has one foot shape")
        elif arcs:
            a = float(arcs.pop())
            if not a > abs(seg.foot.eps_rad):
                asm.problem(("segments", seg.name.value, "foot", "eps_rad"),
                            f"eps {seg.foot.eps_rad:g} rad is not on the printed arc "
                            f"(arc_half_angle_rad {a:g} of the foot part)", value_line=True)
            else:
                segments[key] = replace(seg, foot=replace(seg.foot, arc_half_rad=a))
        for p in seg.placements:
            part = printed.get(p.part)
            if part is None or part.generator != "foot" or not is_dataclass(part.params):
                continue
            r_mm = getattr(part.params, "radius_mm", None)
            if isinstance(r_mm, (int, float)) and abs(r_mm * MM - seg.foot.radius_m) > 1e-9:
                asm.problem(("segments", seg.name.value, "foot", "radius_mm"),
                            f"{seg.foot.radius_m / MM:g} mm differs from the radius_mm = {r_mm:g} "
                            f"of its foot part {p.part!r} (printed.yaml)", value_line=True)


__all__ = ["check_feet", "check_quantities", "check_unique_names"]

"""``assembly.yaml``: the knee stop and the five segments, each with its length, foot and
placements of bought and printed parts (mm and degrees in the file, m and rad here)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pipeline.core.units import MM
from pipeline.core.validate import YamlMap, close_match, is_number, top_mapping, unknown_name
from pipeline.core.yamlsrc import YamlSource
from parts.fits import FitKind
from pipeline.design.bom.types import (IDENTITY, SHANKS, Adjustable, FitDeclaration,
                                       FootGeometry, KneeStop, Mat3, PartKind, Placement,
                                       Segment, SegmentName, Vec3)

SEGMENT_KEYS = ("length_mm", "lateral_mm", "foot", "placements")
PLACEMENT_KEYS = ("part", "label", "quantity", "position_mm", "axis", "rotation_deg", "mirror_z",
                  "adjustable")
ADJUSTABLE_KEYS = ("direction", "min_mm", "max_mm")
KNEE_STOP_KEYS = ("stiffness_nm_per_rad", "damping_nms_per_rad", "hyperextension_deg")
FIT_KEYS = ("inner", "outer", "kind")


def _unit(v: tuple[float, ...]) -> Vec3:
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def rotation_from_axis(axis: Vec3) -> Mat3:
    """Rotation (segment ← part) taking the part's local z onto ``axis`` (normalised).
    The part's x goes to ``normalize(ref × axis)`` with ref = segment z, or segment x when
    ``axis`` is within ~26° of ±z; for axis = ±z exactly: identity / rotation by π about x."""
    a = np.array(_unit(axis))
    if np.allclose(a, (0, 0, 1)):
        return IDENTITY
    if np.allclose(a, (0, 0, -1)):
        return ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))
    ref = np.array((0.0, 0.0, 1.0)) if abs(a[2]) < 0.9 else np.array((1.0, 0.0, 0.0))
    x = np.cross(ref, a)
    x /= np.linalg.norm(x)
    y = np.cross(a, x)
    r = np.column_stack((x, y, a))
    return tuple(tuple(float(c) for c in row) for row in r)


def rotation_from_euler_deg(angles_deg: Vec3) -> Mat3:
    """R = Rz(c) @ Ry(b) @ Rx(a) for ``angles_deg = (a, b, c)``: rotate the part about the
    segment's x, then y, then z (extrinsic), angles in degrees."""
    a, b, c = (math.radians(t) for t in angles_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    ry = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rz = np.array([[math.cos(c), -math.sin(c), 0], [math.sin(c), math.cos(c), 0], [0, 0, 1]])
    r = rz @ ry @ rx
    return tuple(tuple(float(v) for v in row) for row in r)


def load_placement(src: YamlSource, path: tuple, body: Any, bought: set[str], printed: set[str],
                   placed_lines: dict[str, list[int]]) -> Placement | None:
    """One placement line; the line number of a placement of a known part is added to
    ``placed_lines`` (for the quantity check's message)."""
    m = YamlMap(src, path, body, PLACEMENT_KEYS, what="a placement mapping")
    if not m.ok:
        return None
    part = m.text("part")
    kind = None
    if part is not None:
        if part in bought:
            kind = PartKind.BOUGHT
        elif part in printed:
            kind = PartKind.PRINTED
        else:
            close = close_match(part, bought | printed)
            hint = f"did you mean {close!r}?" if close else "see bought.yaml and printed.yaml"
            src.problem(m.sub("part"), f"part {part!r} is not defined in bought.yaml or "
                        f"printed.yaml ({hint})", value_line=True)
    label = m.text("label", required=False, default=part or "")
    quantity = m.integer("quantity", required=False, default=1, minimum=1)
    position = m.vector("position_mm")
    mirror = m.boolean("mirror_z")
    rotation: Mat3 | None = IDENTITY
    if m.has("axis") and m.has("rotation_deg"):
        src.problem(m.sub("rotation_deg"), "give either axis or rotation_deg, not both")
        rotation = None
    elif m.has("axis"):
        axis = m.vector("axis", nonzero=True)
        rotation = None if axis is None else rotation_from_axis(axis)
    elif m.has("rotation_deg"):
        ang = m.vector("rotation_deg")
        rotation = None if ang is None else rotation_from_euler_deg(ang)
    adjustable = None
    adj_ok = True
    if m.has("adjustable") and m.d["adjustable"] is not None:
        a = YamlMap(src, m.sub("adjustable"), m.d["adjustable"], ADJUSTABLE_KEYS,
                    what="an adjustable mapping (direction, min_mm, max_mm)")
        direction = a.vector("direction", nonzero=True) if a.ok else None
        lo, hi = (a.number("min_mm"), a.number("max_mm")) if a.ok else (None, None)
        adj_ok = None not in (direction, lo, hi)
        if adj_ok and lo > hi:
            a.reject("max_mm", hi, f"must be >= min_mm = {lo}")
            adj_ok = False
        if adj_ok:
            d = _unit(direction)
            adjustable = Adjustable(direction=d, min_m=lo * MM, max_m=hi * MM)
            if position is not None:
                s = sum(p * q for p, q in zip(position, d))
                if not (lo - 1e-9 <= s <= hi + 1e-9):
                    src.problem(m.sub("position_mm"),
                                f"{list(position)} is outside its adjustable range: coordinate "
                                f"{s:.6g} mm along {list(direction)} must lie in [{lo}, {hi}] mm",
                                value_line=True)
                    adj_ok = False
    if part is not None and kind is not None and quantity is not None:
        placed_lines.setdefault(part, []).append(src.line(path))
    if None in (part, kind, quantity, position, rotation, label) or not adj_ok:
        return None
    return Placement(part=part, part_kind=kind, quantity=quantity,
                     position_m=tuple(p * MM for p in position), rotation=rotation,
                     mirror_z=mirror, adjustable=adjustable, label=label)


def _load_knee_stop(src: YamlSource, top: YamlMap) -> KneeStop | None:
    present, kb = top.get("knee_stop")
    if not present:
        return None
    k = YamlMap(src, ("knee_stop",), kb, KNEE_STOP_KEYS, what="a knee-stop mapping")
    if not k.ok:
        return None
    vals = (k.number("stiffness_nm_per_rad", positive=True),
            k.number("damping_nms_per_rad", nonneg=True),
            k.number("hyperextension_deg", lo=0.0, hi=20.0))
    if None in vals:
        return None
    return KneeStop(vals[0], vals[1], math.radians(vals[2]))


def _check_labels(src: YamlSource, seg_name: SegmentName, placements_body: list) -> None:
    """A placement label names one line of its segment (fits and the 3D model use it)."""
    seen: dict[str, int] = {}
    for i, body in enumerate(placements_body):
        if not isinstance(body, dict):
            continue
        label = body.get("label", body.get("part"))
        if not isinstance(label, str):
            continue
        if label in seen:
            src.problem(("segments", seg_name.value, "placements", i, "label"),
                        f"label {label!r} is already used by placement {seen[label]} of "
                        f"segment {seg_name.value!r}: each line of a segment needs its own "
                        "label", value_line=True)
        else:
            seen[label] = i


def _load_fits(src: YamlSource, top: YamlMap) -> tuple[FitDeclaration, ...]:
    """The ``fits`` list: each names two placement lines ``"<segment>/<label>"``."""
    present, body = top.get("fits", required=False)
    if not present or body is None:
        return ()
    if not isinstance(body, list):
        top.reject("fits", body, "must be a list of fits {inner, outer, kind}")
        return ()
    # the labels written, valid placements or not: a placement with an error of its own is
    # reported there, not again here
    labels = set()
    segs = top.d.get("segments") if isinstance(top.d.get("segments"), dict) else {}
    for seg_name, seg_body in segs.items():
        lines = seg_body.get("placements") if isinstance(seg_body, dict) else None
        for line in lines if isinstance(lines, list) else ():
            if isinstance(line, dict):
                label = line.get("label", line.get("part"))
                if isinstance(label, str):
                    labels.add(f"{seg_name}/{label}")
    kinds = [k.value for k in FitKind]
    fits = []
    for i, entry in enumerate(body):
        path = ("fits", i)
        m = YamlMap(src, path, entry, FIT_KEYS, what="a fit mapping {inner, outer, kind}")
        if not m.ok:
            continue
        inner, outer, kind = m.text("inner"), m.text("outer"), m.text("kind")
        ok = None not in (inner, outer, kind)
        for key, name in (("inner", inner), ("outer", outer)):
            if name is not None and labels and name not in labels:
                close = close_match(name, labels)
                hint = (f"did you mean {close!r}?" if close else
                        "give '<segment>/<placement label>'")
                src.problem(m.sub(key), f"{name!r} is not a placement of the assembly ({hint})",
                            value_line=True)
                ok = False
        if kind is not None and kind not in kinds:
            src.problem(m.sub("kind"), unknown_name("fit kind", kind, kinds), value_line=True)
            ok = False
        if ok and inner == outer:
            src.problem(m.sub("outer"), "a fit needs two different placements", value_line=True)
            ok = False
        if ok:
            fits.append(FitDeclaration(inner, outer, FitKind(kind), src.line(path)))
    return tuple(fits)


def load_assembly(src: YamlSource, bought: set[str], printed: set[str]):
    """(segments, knee stop, counts, skip, placed_lines, fits).

    ``counts``: copies placed per part name; ``skip``: part names whose count is unknown
    because a placement of theirs is invalid (None: every count is unknown);
    ``placed_lines``: the lines placing each part.
    """
    top = top_mapping(src, ("knee_stop", "segments", "fits"))
    knee = _load_knee_stop(src, top)
    segments: dict[SegmentName, Segment] = {}
    counts: dict[str, int] = {}
    skip: set[str] | None = set()
    placed_lines: dict[str, list[int]] = {}
    entries = top.entries("segments", "segment")
    if not entries:
        skip = None
    valid_names = [s.value for s in SegmentName]
    for key in entries:
        if key not in valid_names:
            src.problem(("segments", key), unknown_name("segment", key, valid_names))
    if top.ok and top.has("segments") and isinstance(top.d["segments"], dict):
        for name in valid_names:
            if name not in entries:
                src.problem(("segments",), f"missing segment {name!r}")
                skip = None
    for seg_name in SegmentName:
        if seg_name.value not in entries:
            continue
        path = ("segments", seg_name.value)
        s = YamlMap(src, path, entries[seg_name.value], SEGMENT_KEYS, what="a segment mapping")
        if not s.ok:
            skip = None
            continue
        if seg_name is SegmentName.HIP:
            length = s.number("length_mm", required=False, positive=True, nullable=True)
        else:
            length = s.number("length_mm", positive=True)
        lateral = ()
        if s.has("lateral_mm"):
            lv = s.d["lateral_mm"]
            if not isinstance(lv, list) or not all(is_number(x) and math.isfinite(x) for x in lv):
                s.reject("lateral_mm", lv, "must be a list of numbers (mm)")
            elif all(s.check.plausible(s.sub("lateral_mm") + (i,), float(x)) is not None
                     for i, x in enumerate(lv)):
                lateral = tuple(float(x) * MM for x in lv)
        foot = None
        if seg_name in SHANKS:
            present, fb = s.get("foot")
            if present:
                f = YamlMap(src, s.sub("foot"), fb, ("radius_mm", "eps_rad"), what="a foot mapping")
                if f.ok:
                    r = f.number("radius_mm", positive=True)
                    e = f.number("eps_rad", lo=-1.5, hi=1.5)
                    if None not in (r, e):
                        foot = FootGeometry(r * MM, e)
        elif s.has("foot"):
            src.problem(s.sub("foot"), "a foot is only allowed on outer_shank and inner_shank")
        present, pb = s.get("placements")
        placements = []
        if present:
            if not isinstance(pb, list):
                s.reject("placements", pb, "must be a list of placements")
                skip = None
            else:
                _check_labels(src, seg_name, pb)
                for i, body in enumerate(pb):
                    p = load_placement(src, path + ("placements", i), body, bought, printed,
                                       placed_lines)
                    if p is None:
                        if isinstance(body, dict) and isinstance(body.get("part"), str):
                            if skip is not None:  # the part, or the one it was meant to be
                                skip.add(body["part"])
                                close = close_match(body["part"], bought | printed)
                                if close:
                                    skip.add(close)
                        else:
                            skip = None
                        continue
                    placements.append(p)
                    counts[p.part] = counts.get(p.part, 0) + p.copies
        if ((seg_name is not SegmentName.HIP and length is None)
                or (seg_name in SHANKS and foot is None)):
            continue
        segments[seg_name] = Segment(name=seg_name,
                                     length_m=None if length is None else length * MM,
                                     placements=tuple(placements), foot=foot, lateral_m=lateral)
    fits = _load_fits(src, top) if top.ok else ()
    return segments, knee, counts, skip, placed_lines, fits


__all__ = ["ADJUSTABLE_KEYS", "FIT_KEYS", "KNEE_STOP_KEYS", "PLACEMENT_KEYS", "SEGMENT_KEYS", "load_assembly",
           "load_placement", "rotation_from_axis", "rotation_from_euler_deg"]

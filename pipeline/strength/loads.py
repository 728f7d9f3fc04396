"""The fall-load cases of ``bom/loads.yaml``: typed, validated, resolved to
``pipeline.strength.fea`` selectors and beam positions.

``load_cases(bom)`` reads ``loads.yaml`` beside the BOM's files (``bom.source_files``)
with :mod:`pipeline.core.yamlsrc` and raises
:class:`ValidationError` with ``"<file>:<line>: <key path>: <problem>"`` per problem
(unknown part or region with a did-you-mean, share outside (0, 1], bad vectors, ...).
The file's format is documented in its header comment. Cases carry no load magnitude:
``share`` of the fall load F, which the stress stage takes from the design.

Units: the YAML gives mm (``*_mm``) and MPa (``*_mpa``); the dataclasses keep region
names and unit vectors (part frame) and SI positions (m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from parts.registry import GENERATORS
from pipeline.core.errors import ValidationError
from pipeline.core.units import MM
from pipeline.core.validate import Validator, did_you_mean
from pipeline.core.yamlsrc import load_yaml_source
from pipeline.design.bom import Bom
from pipeline.design.build import bom_dir_of
from pipeline.strength import fea

LOADS_FILE = "loads.yaml"

_SETTINGS_DEFAULTS: dict[str, Any] = {
    "printed_strength_knockdown": 0.6, "tpu_allowable_strain": 0.10, "refine_levels": 2,
    "refine_factor": 0.5, "convergence_tolerance": 0.10, "target_elements": 1500,
    "preserve_surface": True, "min_ratio": 2.0, "min_dihedral_deg": 0.0,
    "selector_tolerance_mm": 0.3, "plots": 3,
}
_TOP_KEYS = ("settings", "fea", "beams")
_FEA_KEYS = ("table", "part", "fixed", "load")
_LOAD_KEYS = ("at", "direction", "toward", "radius_mm", "share")
_BEAM_KEYS = ("table", "shaft", "axial_share", "supports", "loads")
_REF_KEYS = ("part", "region", "segment", "mirror", "share")
_TABLE_KEYS = ("part", "component", "thesis_mpa")
ORIGIN = "origin"


# --------------------------------------------------------------------------- data
@dataclass(frozen=True)
class Settings:
    """Analysis settings (see bom/loads.yaml). ``printed_strength_knockdown`` in (0, 1];
    ``tpu_allowable_strain`` (-); refinement: ``refine_levels`` >= 2 meshes, volume bound ×
    ``refine_factor`` per level, converged when the robust peak changes < tolerance."""

    printed_strength_knockdown: float
    tpu_allowable_strain: float
    refine_levels: int
    refine_factor: float
    convergence_tolerance: float
    target_elements: int
    preserve_surface: bool
    min_ratio: float
    min_dihedral_deg: float
    selector_tolerance_mm: float
    plots: int


@dataclass(frozen=True)
class TableRow:
    """Where a case goes in Table 4-1: part, component and the thesis's peak (MPa, or None)."""

    part: str
    component: str
    thesis_mpa: float | None


@dataclass(frozen=True)
class FeaCase:
    """A printed part's case: clamp ``fixed``, push ``share`` × F along ``direction`` (unit,
    part frame) spread over ``loaded``."""

    name: str
    table: TableRow
    part: str
    fixed: fea.FacetSelector
    loaded: fea.FacetSelector
    direction: tuple[float, float, float]
    share: float
    fixed_names: tuple[str, ...]
    loaded_names: tuple[str, ...]


@dataclass(frozen=True)
class BeamPoint:
    """A point along a joint shaft: ``z_m`` (segment z, m), the share of F (loads only)."""

    label: str
    z_m: float
    share: float = 0.0


@dataclass(frozen=True)
class BeamCase:
    """A shaft: ``axial_share`` × F along its axis, and transverse point loads between or
    beyond two supports (both optional)."""

    name: str
    table: TableRow
    shaft: str
    axial_share: float
    supports: tuple[BeamPoint, ...]
    loads: tuple[BeamPoint, ...]


@dataclass(frozen=True)
class LoadCases:
    settings: Settings
    fea: tuple[FeaCase, ...]
    beams: tuple[BeamCase, ...]
    source: Path
    raw: bytes


def _settings(ctx: Validator, body) -> Settings:
    vals = dict(_SETTINGS_DEFAULTS)
    if body is not None:
        body = ctx.mapping(("settings",), body, tuple(_SETTINGS_DEFAULTS)) or {}
        for k, v in body.items():
            if k not in vals:
                continue
            p = ("settings", k)
            d = _SETTINGS_DEFAULTS[k]
            if isinstance(d, bool):
                if isinstance(v, bool):
                    vals[k] = v
                else:
                    ctx.bad(p, f"{v!r} must be true or false")
            elif isinstance(d, int):
                if isinstance(v, bool) or not isinstance(v, int) or v < (2 if k == "refine_levels" else 0):
                    ctx.bad(p, f"{v!r} must be an integer >= {2 if k == 'refine_levels' else 0}")
                else:
                    vals[k] = v
            else:
                hi = 1.0 if k in ("printed_strength_knockdown", "refine_factor") else math.inf
                x = ctx.number(p, v, 0.0, hi, lo_open=(k != "min_dihedral_deg"),
                               hi_open=(k == "refine_factor"))
                if x is not None:
                    vals[k] = x
    return Settings(**vals)


def _table(ctx: Validator, path, body) -> TableRow | None:
    body = ctx.mapping(path, body, _TABLE_KEYS)
    if body is None:
        return None
    part, comp = body.get("part"), body.get("component")
    if not isinstance(part, str) or not isinstance(comp, str):
        ctx.bad(path, "needs text `part` and `component`")
        return None
    th = body.get("thesis_mpa")
    if th is not None:
        th = ctx.number(path + ("thesis_mpa",), th, 0.0, lo_open=True)
    return TableRow(part, comp, th)


def merged_selector(regions: list, tolerance_mm: float) -> fea.FacetSelector:
    """One selector for one region, or for several coaxial bores/seats of one radius (a
    cylinder spanning them all). Raises ValueError when they cannot be merged."""
    if len(regions) == 1:
        return fea.selector_for_region(regions[0], tolerance_mm)
    r0 = regions[0]
    a = np.asarray(r0.axis, dtype=float)
    c0 = np.asarray(r0.centre_mm, dtype=float)
    lo, hi = math.inf, -math.inf
    for r in regions:
        kind = getattr(r.kind, "value", r.kind)
        if kind not in ("bore", "seat") or r.radius_mm is None or r.extent_mm is None:
            raise ValueError(f"region {r.name!r} is a {kind}: only bores/seats can be combined")
        ar = np.asarray(r.axis, dtype=float)
        c = np.asarray(r.centre_mm, dtype=float)
        d = c - c0
        if (np.linalg.norm(np.cross(a, ar)) > 1e-6 or np.linalg.norm(d - (d @ a) * a) > 1e-6
                or abs(r.radius_mm - r0.radius_mm) > 1e-6):
            raise ValueError(f"regions {r0.name!r} and {r.name!r} are not coaxial bores/seats"
                             " of one radius")
        t = d @ a
        lo, hi = min(lo, t - 0.5 * r.extent_mm), max(hi, t + 0.5 * r.extent_mm)
    centre = c0 + 0.5 * (lo + hi) * a
    return fea.CylinderSelector(tuple(float(x) for x in centre), tuple(float(x) for x in a),
                                float(r0.radius_mm), float(0.5 * (hi - lo)), tolerance_mm)


def _selector(ctx: Validator, path, names, regions: Mapping, settings: Settings, part: str,
              radius_mm: float | None = None):
    """Selector of a list of region names (or one plane ``AXIS=min|max``)."""
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        ctx.bad(path, f"{names!r} must be a list of region names (or a plane like y=max)")
        return None, ()
    if len(names) == 1 and "=" in names[0]:
        try:
            return fea.PlaneSelector.parse(names[0]), tuple(names)
        except ValidationError as e:
            ctx.bad(path + (0,), e.problems[0])
            return None, ()
    found = []
    for i, n in enumerate(names):
        if n not in regions:
            ctx.bad(path + (i,), f"part {part!r} has no region {n!r}{did_you_mean(n, regions)}")
        else:
            found.append(regions[n])
    if len(found) != len(names):
        return None, ()
    if radius_mm is not None:
        if len(found) != 1:
            ctx.bad(path, "radius_mm goes with exactly one region")
            return None, ()
        return fea.BallSelector(found[0].centre_mm, radius_mm), tuple(names)
    try:
        return merged_selector(found, settings.selector_tolerance_mm), tuple(names)
    except (ValueError, ValidationError) as e:
        ctx.bad(path, str(e.problems[0] if isinstance(e, ValidationError) else e))
        return None, ()


def _fea_case(ctx: Validator, name, body, bom, settings, generators) -> FeaCase | None:
    path = ("fea", name)
    body = ctx.mapping(path, body, _FEA_KEYS)
    if body is None:
        return None
    for k in ("table", "part", "fixed", "load"):
        if k not in body:
            ctx.bad(path, f"missing key {k!r}")
            return None
    table = _table(ctx, path + ("table",), body["table"])
    part = body["part"]
    if not isinstance(part, str) or part not in bom.printed:
        ctx.bad(path + ("part",), f"{part!r} is not a printed part of printed.yaml"
                f"{did_you_mean(part, bom.printed)}")
        return None
    pp = bom.printed[part]
    regions = generators[pp.generator].regions(pp.params)
    fixed, fixed_names = _selector(ctx, path + ("fixed",), body["fixed"], regions, settings, part)
    load = ctx.mapping(path + ("load",), body["load"], _LOAD_KEYS)
    if load is None:
        return None
    lp = path + ("load",)
    radius = None
    if "radius_mm" in load:
        radius = ctx.number(lp + ("radius_mm",), load["radius_mm"], 0.0, lo_open=True)
    loaded, loaded_names = _selector(ctx, lp + ("at",), load.get("at"), regions, settings, part,
                                     radius)
    share = ctx.number(lp + ("share",), load.get("share", 1.0), 0.0, 1.0, lo_open=True)
    direction = None
    if ("direction" in load) == ("toward" in load):
        ctx.bad(lp, "give exactly one of `direction` (vector) and `toward` (region name)")
    elif "direction" in load:
        direction = ctx.unit_vector(lp + ("direction",), load["direction"])
    else:
        tw = load["toward"]
        if not isinstance(tw, str) or tw not in regions:
            ctx.bad(lp + ("toward",), f"part {part!r} has no region {tw!r}{did_you_mean(tw, regions)}")
        elif loaded is not None and loaded_names:
            start = np.mean([regions[n].centre_mm for n in loaded_names], axis=0)
            direction = ctx.unit_vector(lp + ("toward",), list(np.asarray(regions[tw].centre_mm) - start))
    if None in (table, fixed, loaded, share, direction):
        return None
    return FeaCase(name, table, part, fixed, loaded, direction, share, fixed_names, loaded_names)


def _placement(bom, part: str, segment: str | None):
    for seg_name, seg in bom.segments.items():
        if segment is not None and seg_name.value != segment:
            continue
        for pl in seg.placements:
            if pl.part == part:
                return pl
    return None


def _beam_point(ctx: Validator, path, body, bom, generators, with_share: bool) -> BeamPoint | None:
    body = ctx.mapping(path, body, _REF_KEYS)
    if body is None:
        return None
    part, region = body.get("part"), body.get("region")
    segment, mirror = body.get("segment"), body.get("mirror", False)
    if not isinstance(part, str) or not (part in bom.printed or part in bom.bought):
        ctx.bad(path + ("part",), f"{part!r} is not a part of the BOM"
                f"{did_you_mean(part, list(bom.printed) + list(bom.bought))}")
        return None
    if not isinstance(mirror, bool):
        ctx.bad(path + ("mirror",), f"{mirror!r} must be true or false")
        return None
    segs = [s.value for s in bom.segments]
    if segment is not None and segment not in segs:
        ctx.bad(path + ("segment",), f"unknown segment {segment!r}{did_you_mean(segment, segs)}")
        return None
    pl = _placement(bom, part, segment)
    if pl is None:
        ctx.bad(path + ("part",), f"{part!r} is not placed in assembly.yaml"
                + (f" segment {segment!r}" if segment else ""))
        return None
    if region == ORIGIN:
        local = np.zeros(3)
    else:
        known = (generators[bom.printed[part].generator].regions(bom.printed[part].params)
                 if part in bom.printed else {})
        if region not in known:
            ctx.bad(path + ("region",), f"part {part!r} has no region {region!r}"
                    f"{did_you_mean(region, list(known) + [ORIGIN])}")
            return None
        local = np.asarray(known[region].centre_mm, dtype=float) * MM
    z = float((pl.rotation_matrix @ local + pl.position)[2])
    share = 0.0
    if with_share:
        share = ctx.number(path + ("share",), body.get("share"), 0.0, 1.0, lo_open=True)
        if share is None:
            return None
    elif "share" in body:
        ctx.bad(path + ("share",), "a support takes no share")
    label = f"{part}.{region}" + (" (mirror)" if mirror else "")
    return BeamPoint(label, -z if mirror else z, share)


def _beam_case(ctx: Validator, name, body, bom, generators) -> BeamCase | None:
    path = ("beams", name)
    body = ctx.mapping(path, body, _BEAM_KEYS)
    if body is None:
        return None
    if "table" not in body or "shaft" not in body:
        ctx.bad(path, "needs `table` and `shaft`")
        return None
    table = _table(ctx, path + ("table",), body["table"])
    shaft = body["shaft"]
    if not isinstance(shaft, str) or shaft not in bom.bought:
        ctx.bad(path + ("shaft",), f"{shaft!r} is not a bought part{did_you_mean(shaft, bom.bought)}")
        return None
    kind = bom.bought[shaft].geometry.kind.value
    if kind not in ("cylinder", "tube") or bom.bought[shaft].material is None:
        ctx.bad(path + ("shaft",), f"{shaft!r} must be a cylinder or tube with a material (is {kind})")
        return None
    axial = 0.0
    if "axial_share" in body:
        axial = ctx.number(path + ("axial_share",), body["axial_share"], 0.0, 1.0)
    sup_body, load_body = body.get("supports"), body.get("loads")
    supports: list = []
    loads: list = []
    if (sup_body is None) != (load_body is None):
        ctx.bad(path, "bending needs both `supports` (two) and `loads`")
        return None
    if sup_body is not None:
        if not isinstance(sup_body, list) or len(sup_body) != 2:
            ctx.bad(path + ("supports",), "must list exactly two supports")
            return None
        if not isinstance(load_body, list) or not load_body:
            ctx.bad(path + ("loads",), "must list at least one load")
            return None
        supports = [_beam_point(ctx, path + ("supports", i), b, bom, generators, False)
                    for i, b in enumerate(sup_body)]
        loads = [_beam_point(ctx, path + ("loads", i), b, bom, generators, True)
                 for i, b in enumerate(load_body)]
        if None not in supports and abs(supports[0].z_m - supports[1].z_m) < 1e-9:
            ctx.bad(path + ("supports",), "the two supports coincide")
            return None
    elif axial in (None, 0.0):
        ctx.bad(path, "no load: give `axial_share` and/or `supports` + `loads`")
        return None
    if None in (table, axial) or None in supports or None in loads:
        return None
    return BeamCase(name, table, shaft, axial, tuple(supports), tuple(loads))


def loads_path(bom: Bom) -> Path:
    """``loads.yaml`` of the folder the BOM's files were read from."""
    return bom_dir_of(bom) / LOADS_FILE


def load_cases(bom: Bom, generators: Mapping | None = None) -> LoadCases:
    """Read and validate :func:`loads_path` against ``bom`` (regions from ``generators``,
    default ``parts.registry.GENERATORS``). Raises ValidationError (file:line: key: problem)."""
    if generators is None:
        generators = GENERATORS
    path = loads_path(bom)
    src = load_yaml_source(path, display=str(path))
    fea_cases: list = []
    beam_cases: list = []
    settings = Settings(**_SETTINGS_DEFAULTS)
    if not src.problems:
        ctx = Validator(src)
        data = ctx.mapping((), src.data if src.data is not None else {}, _TOP_KEYS) or {}
        settings = _settings(ctx, data.get("settings"))
        for key, fn in (("fea", _fea_case), ("beams", _beam_case)):
            body = data.get(key) or {}
            if not isinstance(body, dict):
                ctx.bad((key,), "must be a mapping of case name -> case")
                continue
            for name, case in body.items():
                ctx.name((key, name), name)  # a case name becomes a file name (its plot)
                if key == "fea":
                    c = fn(ctx, name, case, bom, settings, generators)
                    fea_cases.append(c)
                else:
                    beam_cases.append(fn(ctx, name, case, bom, generators))
        if not fea_cases and not beam_cases and not src.problems:
            ctx.bad((), "no load cases (need `fea` and/or `beams`)")
    if src.problems:
        raise ValidationError(list(src.problems))
    return LoadCases(settings, tuple(fea_cases), tuple(beam_cases), path, src.raw)

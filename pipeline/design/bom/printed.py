"""``printed.yaml``: the printer, the print profiles and the printed parts, each made by a
generator of ``parts.registry`` from its params dataclass (mm, as the generators build; print
settings and the printer in mm in the file, m here)."""

from __future__ import annotations

import enum
import math
import typing
from dataclasses import fields
from typing import Any, Mapping

from parts.registry import ParameterError
from pipeline.core.units import GRAM_KG, MM
from pipeline.core.validate import YamlMap, did_you_mean, is_number, top_mapping
from pipeline.core.yamlsrc import YamlSource
from pipeline.design.bom.materials import material_ref
from pipeline.design.bom.types import (DEFAULT_PRINTER, Material, PrintedPart, Printer,
                                       PrintSettings)

TOP_KEYS = ("printer", "print_profiles", "parts")
PRINTER_KEYS = ("name", "bed_mm", "nozzle_mm", "filament_diameter_mm", "print_speed_mm_s",
                "margin_mm")
# Upper bounds of the printer's numbers: beyond them the value is a unit slip, not a printer.
PRINTER_LIMITS_MM = {"nozzle_mm": 2.0, "filament_diameter_mm": 5.0, "margin_mm": 100.0}
PRINT_SPEED_MAX_MM_S = 1000.0
# A print profile's line width must lie within these multiples of the printer's nozzle
# diameter (our choice: narrower lines under-extrude, wider ones do not bond reliably).
LINE_WIDTH_PER_NOZZLE = (0.75, 2.0)
PROFILE_KEYS = ("perimeters", "line_width_mm", "layer_height_mm", "top_layers", "bottom_layers",
                "infill_fraction")
PRINTED_KEYS = ("description", "generator", "params", "material", "print", "quantity",
                "weighed_mass_g", "spare")
# A generator parameter ``*_mm`` whose name has one of these words is a dimension (> 0).
DIMENSION_WORDS = ("diameter", "radius", "length", "width", "thickness", "height", "wall",
                   "depth", "size")


def load_profile(src: YamlSource, path: tuple, body: Any,
                 nozzle_m: float | None = None) -> PrintSettings | None:
    """Print settings from a profile mapping (of ``print_profiles`` or inline); with
    ``nozzle_m`` (the printer's nozzle [m]) the line width must lie within
    :data:`LINE_WIDTH_PER_NOZZLE` times it."""
    m = YamlMap(src, path, body, PROFILE_KEYS, what="a print-settings mapping")
    if not m.ok:
        return None
    vals = dict(perimeters=m.integer("perimeters", minimum=1),
                line_width_mm=m.number("line_width_mm", positive=True, hi=3.0),
                layer_height_mm=m.number("layer_height_mm", positive=True, hi=1.0),
                top_layers=m.integer("top_layers", minimum=0),
                bottom_layers=m.integer("bottom_layers", minimum=0),
                infill_fraction=m.number("infill_fraction", lo=0.0, hi=1.0))
    if any(v is None for v in vals.values()):
        return None
    if vals["layer_height_mm"] > vals["line_width_mm"]:
        m.reject("layer_height_mm", vals["layer_height_mm"],
                 f"must not exceed line_width_mm = {vals['line_width_mm']}")
        return None
    if nozzle_m is not None:
        lo, hi = (k * nozzle_m / MM for k in LINE_WIDTH_PER_NOZZLE)
        if not lo - 1e-9 <= vals["line_width_mm"] <= hi + 1e-9:
            m.reject("line_width_mm", vals["line_width_mm"],
                     f"must lie in [{lo:g}, {hi:g}] mm, {LINE_WIDTH_PER_NOZZLE[0]:g} to "
                     f"{LINE_WIDTH_PER_NOZZLE[1]:g} times the printer's {nozzle_m / MM:g} mm "
                     "nozzle (printer.nozzle_mm)")
            return None
    return PrintSettings(perimeters=vals["perimeters"],
                         line_width_m=vals["line_width_mm"] * MM,
                         layer_height_m=vals["layer_height_mm"] * MM,
                         top_layers=vals["top_layers"], bottom_layers=vals["bottom_layers"],
                         infill_fraction=vals["infill_fraction"])


def load_printer(src: YamlSource) -> Printer | None:
    """The ``printer:`` mapping of printed.yaml as a :class:`Printer` (SI), the
    :data:`DEFAULT_PRINTER` when the file has none, None (after reporting) when it is bad.

    Keys: ``name`` (text), ``bed_mm`` (x, y, z, each > 0), ``nozzle_mm``,
    ``filament_diameter_mm``, ``print_speed_mm_s`` (each > 0) and the optional ``margin_mm``
    (>= 0, the strip kept clear along each bed edge; default 5 mm).
    """
    data = src.data
    if not isinstance(data, dict) or "printer" not in data:
        return DEFAULT_PRINTER
    m = YamlMap(src, ("printer",), data["printer"], PRINTER_KEYS, what="a printer mapping")
    if not m.ok:
        return None
    vals = dict(
        name=m.text("name"),
        bed=m.vector("bed_mm", 3, positive=True),
        nozzle=m.number("nozzle_mm", positive=True, hi=PRINTER_LIMITS_MM["nozzle_mm"]),
        filament=m.number("filament_diameter_mm", positive=True,
                          hi=PRINTER_LIMITS_MM["filament_diameter_mm"]),
        speed=m.number("print_speed_mm_s", positive=True, hi=PRINT_SPEED_MAX_MM_S),
        margin=m.number("margin_mm", required=False, default=DEFAULT_PRINTER.margin_m / MM,
                        nonneg=True, hi=PRINTER_LIMITS_MM["margin_mm"]))
    if any(v is None for v in vals.values()):
        return None
    bed, margin = vals["bed"], vals["margin"]
    if 2 * margin >= min(bed[0], bed[1]):
        m.reject("margin_mm", margin, f"twice the margin must be less than the bed's x and y, "
                                      f"{bed[0]:g} x {bed[1]:g} mm")
        return None
    return Printer(name=vals["name"], bed_m=tuple(b * MM for b in bed),
                   nozzle_m=vals["nozzle"] * MM, filament_diameter_m=vals["filament"] * MM,
                   print_speed_m_s=vals["speed"] * MM, margin_m=margin * MM)


def _field_types(params_type: type) -> dict[str, Any]:
    try:
        return typing.get_type_hints(params_type)
    except Exception:  # annotations that do not resolve: use them as written
        return {f.name: f.type for f in fields(params_type)}


def _check_param(m: YamlMap, key: str, value: Any, hint: Any) -> tuple[bool, Any]:
    """(ok, converted) for one generator parameter against its dataclass field type."""
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        for e in hint:
            if e.value == value or e.name == value:
                return True, e
        m.reject(key, value, "must be one of " + ", ".join(str(e.value) for e in hint))
        return False, None
    if hint is bool or hint == "bool":
        if isinstance(value, bool):
            return True, value
        m.reject(key, value, "must be true or false")
        return False, None
    if hint is int or hint == "int":
        if isinstance(value, int) and not isinstance(value, bool):
            return True, value
        m.reject(key, value, "must be a whole number")
        return False, None
    if hint is float or hint == "float":
        if is_number(value) and math.isfinite(value):
            v = float(value)
            if key.endswith("_mm") and any(w in key for w in DIMENSION_WORDS) and v <= 0:
                m.reject(key, value, "a dimension must be > 0")
                return False, None
            if m.check.plausible(m.sub(key), v) is None:
                return False, None
            return True, v
        m.reject(key, value, "must be a finite number (mm)" if key.endswith("_mm")
                 else "must be a finite number")
        return False, None
    if hint is str or hint == "str":
        if isinstance(value, str):
            return True, value
        m.reject(key, value, "must be text")
        return False, None
    return True, value  # other types: the dataclass itself validates


def load_params(src: YamlSource, path: tuple, body: Any, gen_name: str, generator: Any) -> Any:
    """The generator's params dataclass instance from its ``params`` mapping."""
    if body is None:
        body = {}
    ptype = generator.params_type
    names = tuple(f.name for f in fields(ptype))
    m = YamlMap(src, path, body, names, what=f"a mapping of {gen_name} parameters")
    if not m.ok:
        return None
    hints = _field_types(ptype)
    kwargs, ok = {}, True
    for key, value in m.d.items():
        if key not in names:
            ok = False
            continue
        good, conv = _check_param(m, key, value, hints.get(key))
        ok &= good
        kwargs[key] = conv
    if not ok:
        return None
    try:
        params = ptype(**kwargs)
    except Exception as exc:  # the params dataclass's own checks
        src.problem(path, f"{gen_name} parameters rejected: {exc}", value_line=True)
        return None
    try:
        generator.check(params)
    except ParameterError as exc:  # the generator's rules, at the parameter responsible
        given = exc.param in m.d
        src.problem(path + (exc.param,),
                    f"{exc.value!r} is not allowed by generator {gen_name!r}: {exc.why}"
                    + ("" if given else " (the generator's default; set it in params)"),
                    value_line=given)
        return None
    return params


def load_printed(src: YamlSource, materials: dict[str, Material], declared_materials: set[str],
                 generators: Mapping[str, Any], printer: Printer | None = DEFAULT_PRINTER
                 ) -> tuple[dict[str, PrintedPart], set[str]]:
    """(the valid printed parts by name, every name listed); ``generators``: name →
    ``parts.registry.Generator``; ``printer``: the line widths are checked against its
    nozzle (None: not checked, the printer declaration being bad)."""
    nozzle_m = None if printer is None else printer.nozzle_m
    top = top_mapping(src, TOP_KEYS)
    profiles: dict[str, PrintSettings] = {}
    profile_entries = top.entries("print_profiles", "print profile")
    for name, body in profile_entries.items():
        ps = load_profile(src, ("print_profiles", name), body, nozzle_m)
        if ps is not None:
            profiles[name] = ps
    gen_names = tuple(sorted(generators))
    out: dict[str, PrintedPart] = {}
    entries = top.entries("parts", "printed part")
    for name, body in entries.items():
        m = YamlMap(src, ("parts", name), body, PRINTED_KEYS, what="a printed-part mapping")
        if not m.ok:
            continue
        description = m.text("description")
        quantity = m.integer("quantity", minimum=1)
        spare = m.integer("spare", required=False, default=0, minimum=0)
        mat_ok, material = material_ref(m, "material", materials, declared_materials,
                                        nullable=False)
        weighed = m.number("weighed_mass_g", required=False, positive=True, nullable=True)
        weighed_ok = (weighed is not None or not m.has("weighed_mass_g")
                      or m.d["weighed_mass_g"] is None)
        gen_name = m.text("generator")
        params = None
        if gen_name is not None:
            if gen_name not in gen_names:
                m.reject("generator", gen_name, "unknown generator, must be one of "
                         + ", ".join(gen_names) + did_you_mean(gen_name, gen_names))
                gen_name = None
            else:
                params = load_params(src, m.sub("params"), m.d.get("params"), gen_name,
                                     generators[gen_name])
        settings = None
        present, pv = m.get("print")
        if present:
            if isinstance(pv, str):
                settings = profiles.get(pv)
                if settings is None and pv not in profile_entries:
                    m.reject("print", pv, "must name a print profile of print_profiles ("
                             + ", ".join(sorted(profile_entries)) + ")"
                             + did_you_mean(pv, profile_entries) + " or be a mapping")
            else:
                settings = load_profile(src, m.sub("print"), pv, nozzle_m)
        if quantity is not None and spare is not None and spare > quantity:
            m.reject("spare", spare, f"must be <= quantity = {quantity}")
            spare = None
        if (None in (description, quantity, spare, gen_name, params, settings)
                or not mat_ok or not weighed_ok):
            continue
        out[name] = PrintedPart(name=name, description=description, generator=gen_name,
                                params=params, material=material, print=settings,
                                quantity=quantity,
                                weighed_mass_kg=None if weighed is None else weighed * GRAM_KG,
                                spare=spare,
                                print_profile=pv if isinstance(pv, str) else f"{name}:inline")
    return out, set(entries)


__all__ = ["DIMENSION_WORDS", "LINE_WIDTH_PER_NOZZLE", "PRINTED_KEYS", "PRINTER_KEYS",
           "PRINTER_LIMITS_MM", "PRINT_SPEED_MAX_MM_S", "PROFILE_KEYS", "TOP_KEYS", "load_params",
           "load_printed", "load_printer", "load_profile"]

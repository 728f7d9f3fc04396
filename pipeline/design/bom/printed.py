"""``printed.yaml``: the print profiles and the printed parts, each made by a generator of
``parts.registry`` from its params dataclass (mm, as the generators build; print
settings in mm in the file, m here)."""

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
from pipeline.design.bom.types import Material, PrintedPart, PrintSettings

PROFILE_KEYS = ("perimeters", "line_width_mm", "layer_height_mm", "top_layers", "bottom_layers",
                "infill_fraction")
PRINTED_KEYS = ("description", "generator", "params", "material", "print", "quantity",
                "weighed_mass_g", "spare")
# A generator parameter ``*_mm`` whose name has one of these words is a dimension (> 0).
DIMENSION_WORDS = ("diameter", "radius", "length", "width", "thickness", "height", "wall",
                   "depth", "size")


def load_profile(src: YamlSource, path: tuple, body: Any) -> PrintSettings | None:
    """Print settings from a profile mapping (of ``print_profiles`` or inline)."""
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
    return PrintSettings(perimeters=vals["perimeters"],
                         line_width_m=vals["line_width_mm"] * MM,
                         layer_height_m=vals["layer_height_mm"] * MM,
                         top_layers=vals["top_layers"], bottom_layers=vals["bottom_layers"],
                         infill_fraction=vals["infill_fraction"])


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
                 generators: Mapping[str, Any]) -> tuple[dict[str, PrintedPart], set[str]]:
    """(the valid printed parts by name, every name listed); ``generators``: name →
    ``parts.registry.Generator``."""
    top = top_mapping(src, ("print_profiles", "parts"))
    profiles: dict[str, PrintSettings] = {}
    profile_entries = top.entries("print_profiles", "print profile")
    for name, body in profile_entries.items():
        ps = load_profile(src, ("print_profiles", name), body)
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
                settings = load_profile(src, m.sub("print"), pv)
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


__all__ = ["DIMENSION_WORDS", "PRINTED_KEYS", "PROFILE_KEYS", "load_params", "load_printed",
           "load_profile"]

"""``bought.yaml``: the off-the-shelf parts, each with a mass and a primitive solid for its
inertia (mm and g in the file, m and kg here)."""

from __future__ import annotations

import math
from typing import Any

from pipeline.core.units import GRAM_KG, MM
from pipeline.core.validate import YamlMap, is_number, top_mapping
from pipeline.core.yamlsrc import YamlSource
from pipeline.design.bom.materials import material_ref
from pipeline.design.bom.types import (Axis, BeltLoop, BoughtPart, BoxBore, BoxPrimitive, CylinderPrimitive, MassSource,
                                       Material, PointPrimitive, Primitive, PrimitiveKind,
                                       TubePrimitive)

BOUGHT_KEYS = ("description", "quantity", "mass_g", "mass_source", "source_note", "material",
               "geometry", "spare", "assembly_shape")
# ``assembly_shape``: the solid ``pdw assembly`` places instead of ``geometry`` (the mass
# model keeps ``geometry``); kind ``belt_loop`` only.
ASSEMBLY_SHAPE_KEYS = ("kind", "pulley_diameter_mm", "centre_distance_mm", "thickness_mm",
                       "width_mm")
BELT_LOOP = "belt_loop"
GEOMETRY_KEYS = {
    PrimitiveKind.POINT: ("kind",),
    PrimitiveKind.CYLINDER: ("kind", "diameter_mm", "length_mm"),
    PrimitiveKind.TUBE: ("kind", "outer_diameter_mm", "inner_diameter_mm", "length_mm"),
    PrimitiveKind.BOX: ("kind", "size_mm", "bores"),
}
BORE_KEYS = ("axis", "diameter_mm", "at_mm")
# ``mass_g: from_density``: the mass is the material's density × the primitive's volume.
FROM_DENSITY = "from_density"


def load_primitive(src: YamlSource, path: tuple, body: Any) -> Primitive | None:
    """The primitive solid of a ``geometry`` mapping (its keys depend on its ``kind``)."""
    probe = YamlMap(src, path, body, ("kind",), what="a geometry mapping", free_keys=True)
    if not probe.ok:
        return None
    kind = probe.enum("kind", PrimitiveKind)
    if kind is None:
        return None
    m = YamlMap(src, path, body, GEOMETRY_KEYS[kind])
    if kind is PrimitiveKind.POINT:
        return PointPrimitive()
    if kind is PrimitiveKind.CYLINDER:
        d, length = m.number("diameter_mm", positive=True), m.number("length_mm", positive=True)
        return None if d is None or length is None else CylinderPrimitive(d * MM, length * MM)
    if kind is PrimitiveKind.TUBE:
        od = m.number("outer_diameter_mm", positive=True)
        idia = m.number("inner_diameter_mm", nonneg=True)
        length = m.number("length_mm", positive=True)
        if od is None or idia is None or length is None:
            return None
        if idia >= od:
            m.reject("inner_diameter_mm", idia, f"must be smaller than outer_diameter_mm = {od}")
            return None
        return TubePrimitive(od * MM, idia * MM, length * MM)
    size = m.vector("size_mm", positive=True)
    if size is None:
        return None
    present, raw = m.get("bores", required=False)
    bores: list[BoxBore] = []
    if present:
        if not isinstance(raw, list):
            m.reject("bores", raw, "must be a list of {axis, diameter_mm, at_mm} mappings")
            return None
        for i, body_i in enumerate(raw):
            b = YamlMap(src, m.sub("bores") + (i,), body_i, BORE_KEYS, what="a bore mapping")
            if not b.ok:
                return None
            axis, d = b.enum("axis", Axis), b.number("diameter_mm", positive=True)
            at = b.vector("at_mm")
            if axis is None or d is None or at is None:
                return None
            k = axis.index
            if at[k] != 0.0:
                b.reject("at_mm", list(at), f"its {axis.value} component must be 0 (the bore "
                                            f"runs along {axis.value})")
                return None
            half = [0.5 * s for j, s in enumerate(size) if j != k]
            off = [abs(a) + 0.5 * d for j, a in enumerate(at) if j != k]
            if any(o >= h for o, h in zip(off, half)):
                b.reject("at_mm", list(at), f"the Ø{d:g} bore must lie inside the box "
                                            f"{list(size)} mm")
                return None
            bores.append(BoxBore(axis, d * MM, tuple(a * MM for a in at)))
    return BoxPrimitive(tuple(s * MM for s in size), tuple(bores))


def load_assembly_shape(src: YamlSource, path: tuple, body: Any) -> BeltLoop | None:
    """The ``assembly_shape`` mapping of a bought part (kind ``belt_loop``)."""
    m = YamlMap(src, path, body, ASSEMBLY_SHAPE_KEYS, what="an assembly-shape mapping")
    if not m.ok:
        return None
    present, kind = m.get("kind")
    if present and kind != BELT_LOOP:
        m.reject("kind", kind, f"must be {BELT_LOOP!r}")
        return None
    vals = [m.number(k, positive=True) for k in ASSEMBLY_SHAPE_KEYS[1:]]
    if None in vals:
        return None
    d, c, t, w = vals
    if c <= d + 2 * t:
        m.reject("centre_distance_mm", c, "the two pulleys' loops overlap")
        return None
    return BeltLoop(d * MM, c * MM, t * MM, w * MM)


def load_bought(src: YamlSource, materials: dict[str, Material],
                declared_materials: set[str]) -> tuple[dict[str, BoughtPart], set[str]]:
    """(the valid bought parts by name, every name listed)."""
    top = top_mapping(src, ("parts",))
    out: dict[str, BoughtPart] = {}
    entries = top.entries("parts", "bought part")
    for name, body in entries.items():
        m = YamlMap(src, ("parts", name), body, BOUGHT_KEYS, what="a bought-part mapping")
        if not m.ok:
            continue
        description = m.text("description")
        quantity = m.integer("quantity", minimum=1)
        spare = m.integer("spare", required=False, default=0, minimum=0)
        source = m.enum("mass_source", MassSource)
        note = m.text("source_note")
        mat_ok, material = material_ref(m, "material", materials, declared_materials, nullable=True)
        geo_present, geo_body = m.get("geometry")
        geometry = load_primitive(src, m.sub("geometry"), geo_body) if geo_present else None
        shape_present, shape_body = m.get("assembly_shape", required=False)
        shape = (load_assembly_shape(src, m.sub("assembly_shape"), shape_body)
                 if shape_present else None)
        if shape_present and shape is None:
            continue
        mass_kg = None
        present, raw = m.get("mass_g")
        if present and raw == FROM_DENSITY:
            if source is not None and source is not MassSource.ESTIMATE:
                m.reject("mass_source", source.value,
                         f"must be 'estimate' when mass_g is {FROM_DENSITY}")
            elif m.has("material") and m.d["material"] is None:
                m.reject("mass_g", raw, f"{FROM_DENSITY} needs a material (material is null)")
            elif geometry is not None and geometry.volume_m3 <= 0:
                m.reject("mass_g", raw, f"{FROM_DENSITY} needs a solid geometry, not a point")
            elif material is not None and geometry is not None:
                mass_kg = material.density_kg_m3 * geometry.volume_m3
        elif present:
            if not is_number(raw) or not math.isfinite(raw):
                m.reject("mass_g", raw, f"must be a number of grams > 0 or {FROM_DENSITY!r}")
            else:
                v = m.number("mass_g", positive=True)
                mass_kg = None if v is None else v * GRAM_KG
        if quantity is not None and spare is not None and spare > quantity:
            m.reject("spare", spare, f"must be <= quantity = {quantity}")
            spare = None
        if None in (description, quantity, spare, source, note, geometry, mass_kg) or not mat_ok:
            continue
        out[name] = BoughtPart(name=name, description=description, quantity=quantity,
                               mass_kg=mass_kg, mass_source=source, source_note=note,
                               material=material, geometry=geometry, spare=spare,
                               assembly_shape=shape)
    return out, set(entries)


__all__ = ["ASSEMBLY_SHAPE_KEYS", "BELT_LOOP", "BOUGHT_KEYS", "FROM_DENSITY", "GEOMETRY_KEYS", "load_assembly_shape", "load_bought", "load_primitive"]

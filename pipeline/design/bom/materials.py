"""``materials.yaml``: the isotropic materials by name (MPa in the file, Pa here)."""

from __future__ import annotations

from pipeline.core.units import MPA
from pipeline.core.validate import YamlMap, did_you_mean, top_mapping
from pipeline.core.yamlsrc import YamlSource
from pipeline.design.bom.types import Material

MATERIAL_KEYS = ("density_kg_m3", "youngs_modulus_mpa", "poisson", "tensile_strength_mpa",
                 "yield_strength_mpa", "source")


def load_materials(src: YamlSource) -> dict[str, Material]:
    """The valid materials of ``src`` by name (problems recorded in ``src``)."""
    top = top_mapping(src, ("materials",))
    out: dict[str, Material] = {}
    for name, body in top.entries("materials", "material").items():
        m = YamlMap(src, ("materials", name), body, MATERIAL_KEYS, what="a material mapping")
        if not m.ok:
            continue
        vals = dict(
            density_kg_m3=m.number("density_kg_m3", positive=True),
            youngs_modulus_pa=m.number("youngs_modulus_mpa", positive=True),
            poisson=m.number("poisson", lo=0.0, hi=0.5),
            tensile_strength_pa=m.number("tensile_strength_mpa", positive=True),
            source=m.text("source"),
        )
        ys = m.number("yield_strength_mpa", required=False, positive=True, nullable=True)
        if any(v is None for v in vals.values()) or (m.has("yield_strength_mpa") and ys is None
                                                     and m.d.get("yield_strength_mpa") is not None):
            continue
        out[name] = Material(name=name, density_kg_m3=vals["density_kg_m3"],
                             youngs_modulus_pa=vals["youngs_modulus_pa"] * MPA,
                             poisson=vals["poisson"],
                             tensile_strength_pa=vals["tensile_strength_pa"] * MPA,
                             yield_strength_pa=None if ys is None else ys * MPA,
                             source=vals["source"])
    return out


def material_ref(m: YamlMap, key: str, materials: dict[str, Material], declared: set[str], *,
                 nullable: bool) -> tuple[bool, Material | None]:
    """(ok, material) for the material named at ``key`` of ``m``; an undefined name is
    reported (a declared but invalid one was reported in materials.yaml already)."""
    present, name = m.get(key)
    if not present:
        return False, None
    if name is None and nullable:
        return True, None
    if not isinstance(name, str) or not name:
        m.reject(key, name, "must name a material of materials.yaml"
                 + (" or be null" if nullable else ""))
        return False, None
    if name in materials:
        return True, materials[name]
    if name in declared:
        return False, None
    m.src.problem(m.sub(key), f"material {name!r} is not defined in materials.yaml (defined: "
                  + ", ".join(sorted(declared)) + did_you_mean(name, declared) + ")",
                  value_line=True)
    return False, None


__all__ = ["MATERIAL_KEYS", "load_materials", "material_ref"]

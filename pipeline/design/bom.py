"""The robot as data: typed, frozen view of ``bom/*.yaml`` (contract: docs/CONTRACT_ISSUE2.md).

``load_bom(bom_dir)`` reads ``materials.yaml``, ``bought.yaml``, ``printed.yaml``,
``assembly.yaml`` and ``targets.yaml`` and returns a :class:`Bom`, or raises
:class:`pipeline.core.errors.ValidationError` with one message per problem, each
``"<file>:<line>: <key path>: <what was found> (<what is allowed>)"``.

Units: the YAML files give lengths in mm (keys ``*_mm``), masses in g (``*_g``), moduli and
strengths in MPa (``*_mpa``), angles in degrees (``*_deg``); everything here is SI (m, kg,
Pa, rad) and converted once at load. Exceptions, said in the name: incline angles of the
targets are kept in degrees (``*_deg``, with ``*_rad`` properties), and the parameters of a
printed part are the generator's own params dataclass instance (mm, as parts/ builds).

Frames (contract): a segment frame has its origin on the proximal joint axis, x forward, y
along the segment pointing distally, z = x × y (the robot's left, the joint axis). A
placement maps the part frame into the segment frame: ``p_segment = rotation @ p_part +
position_m``. A primitive's axis is its local z and it is centred at its local origin.
"""

from __future__ import annotations

import difflib
import enum
import hashlib
import math
from dataclasses import replace, dataclass, field, fields, is_dataclass, MISSING
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Mapping, Union

import numpy as np

from pipeline.core.errors import ValidationError
from pipeline.design.massprops import FdmSettings
from pipeline.model import SPECS
from pipeline.core.yamlsrc import YamlSource, format_path, load_yaml_source

BOM_FILES = ("materials.yaml", "bought.yaml", "printed.yaml", "assembly.yaml", "targets.yaml")

MM = 1e-3
G = 1e-3
MPA = 1e6

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
IDENTITY: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


# --------------------------------------------------------------------------- enums
class MassSource(enum.Enum):
    """Where a bought part's mass comes from (nothing is weighed yet: estimate/catalogue)."""

    MEASURED = "measured"
    CATALOGUE = "catalogue"
    ESTIMATE = "estimate"


class PrimitiveKind(enum.Enum):
    """Simple solid used for a bought part's inertia (uniform density, axis = local z)."""

    POINT = "point"
    CYLINDER = "cylinder"
    TUBE = "tube"
    BOX = "box"


class SegmentName(enum.Enum):
    """Rigid segments of the planar-equivalent robot (each leg segment = a physical pair)."""

    HIP = "hip"
    OUTER_THIGH = "outer_thigh"
    OUTER_SHANK = "outer_shank"
    INNER_THIGH = "inner_thigh"
    INNER_SHANK = "inner_shank"


class PartKind(enum.Enum):
    """Which list a placed part comes from."""

    BOUGHT = "bought"
    PRINTED = "printed"


# --------------------------------------------------------------------------- materials
@dataclass(frozen=True)
class Material:
    """An isotropic material (SI). ``yield_strength_pa`` is None for polymers/composites
    where only a tensile strength is quoted. ``source``: the datasheet/typical-value citation."""

    name: str
    density_kg_m3: float
    youngs_modulus_pa: float
    poisson: float
    tensile_strength_pa: float
    yield_strength_pa: float | None
    source: str

    @property
    def strength_pa(self) -> float:
        """Allowable reference stress: yield if given, else tensile strength [Pa]."""
        return self.yield_strength_pa if self.yield_strength_pa is not None else self.tensile_strength_pa


# --------------------------------------------------------------------------- primitives
@dataclass(frozen=True)
class PointPrimitive:
    """A point mass at the local origin (no own inertia)."""

    kind: ClassVar[PrimitiveKind] = PrimitiveKind.POINT

    @property
    def volume_m3(self) -> float:
        return 0.0


@dataclass(frozen=True)
class CylinderPrimitive:
    """Solid cylinder, axis local z, centred at the origin [m]."""

    diameter_m: float
    length_m: float
    kind: ClassVar[PrimitiveKind] = PrimitiveKind.CYLINDER

    @property
    def volume_m3(self) -> float:
        return math.pi / 4 * self.diameter_m ** 2 * self.length_m


@dataclass(frozen=True)
class TubePrimitive:
    """Hollow cylinder (ring, collar, bearing, hub, tube), axis local z, centred [m]."""

    outer_diameter_m: float
    inner_diameter_m: float
    length_m: float
    kind: ClassVar[PrimitiveKind] = PrimitiveKind.TUBE

    @property
    def volume_m3(self) -> float:
        return math.pi / 4 * (self.outer_diameter_m ** 2 - self.inner_diameter_m ** 2) * self.length_m


@dataclass(frozen=True)
class BoxPrimitive:
    """Solid box with edge lengths ``size_m`` = (x, y, z) along the local axes, centred [m]."""

    size_m: Vec3
    kind: ClassVar[PrimitiveKind] = PrimitiveKind.BOX

    @property
    def volume_m3(self) -> float:
        return self.size_m[0] * self.size_m[1] * self.size_m[2]


Primitive = Union[PointPrimitive, CylinderPrimitive, TubePrimitive, BoxPrimitive]


# --------------------------------------------------------------------------- parts
@dataclass(frozen=True)
class BoughtPart:
    """A bought (off-the-shelf) part: ``quantity`` units for the whole robot, of which
    ``spare`` are not placed; ``mass_kg`` per unit; ``geometry`` gives its inertia
    (uniform density over the primitive, mass = ``mass_kg``)."""

    name: str
    description: str
    quantity: int
    mass_kg: float
    mass_source: MassSource
    source_note: str
    material: Material | None
    geometry: Primitive
    spare: int = 0


@dataclass(frozen=True)
class PrintSettings(FdmSettings):
    """FDM print settings of a printed part: :class:`pipeline.design.massprops.FdmSettings` (lengths
    in m, infill in [0, 1]) with the profile's ``name`` ("" for an inline mapping)."""

    name: str = ""


@dataclass(frozen=True)
class PrintedPart:
    """A printed part family: ``generator`` names ``parts.registry.GENERATORS[...]``;
    ``params`` is that generator's params dataclass instance (mm, part frame, z = print
    direction); ``weighed_mass_kg`` None until weighed; ``spare`` copies are not placed."""

    name: str
    description: str
    generator: str
    params: Any
    material: Material
    print: PrintSettings
    quantity: int
    weighed_mass_kg: float | None = None
    spare: int = 0


# --------------------------------------------------------------------------- assembly
@dataclass(frozen=True)
class Adjustable:
    """A position that may be moved along ``direction`` (unit vector, segment frame): the
    coordinate ``dot(position_m, direction)`` must lie in [min_m, max_m]."""

    direction: Vec3
    min_m: float
    max_m: float


@dataclass(frozen=True)
class Placement:
    """``quantity`` copies of ``part`` (all at the same pose) in a segment frame.
    ``rotation`` maps part → segment (row-major 3×3 tuple; :attr:`rotation_matrix` gives an
    ndarray). ``mirror_z``: also place the same number of copies reflected through the
    segment's z = 0 plane (position (x, y, -z), rotation diag(1,1,-1) @ R @ diag(1,1,-1),
    the reflected solid). ``copies`` = total units this line uses."""

    part: str
    part_kind: PartKind
    quantity: int
    position_m: Vec3
    rotation: Mat3
    mirror_z: bool
    adjustable: Adjustable | None
    label: str

    @property
    def copies(self) -> int:
        return self.quantity * (2 if self.mirror_z else 1)

    @property
    def rotation_matrix(self) -> np.ndarray:
        """Rotation segment ← part, shape (3, 3)."""
        return np.array(self.rotation, dtype=float)

    @property
    def position(self) -> np.ndarray:
        """Position of the part origin in the segment frame [m], shape (3,)."""
        return np.array(self.position_m, dtype=float)

    def poses(self) -> tuple[tuple[np.ndarray, np.ndarray, bool], ...]:
        """Each distinct pose as (position (3,), rotation (3, 3), mirrored); ``quantity``
        copies sit at each. The mirrored pose is the reflection through z = 0."""
        p, r = self.position, self.rotation_matrix
        out = [(p, r, False)]
        if self.mirror_z:
            m = np.diag([1.0, 1.0, -1.0])
            out.append((m @ p, m @ r @ m, True))
        return tuple(out)


@dataclass(frozen=True)
class FootGeometry:
    """Circular foot of a shank: the shank end (L_B from the knee along y) lies on the
    circle of ``radius_m``, ``eps_rad`` behind its lowest point (FACTS section 7).
    ``arc_half_rad``: the printed contact arc spans ±arc_half_rad about the foot axis (the
    shank direction through the circle centre), taken from the segment's foot part
    (``arc_half_angle_rad`` of the ``foot`` generator); None when no foot part is placed."""

    radius_m: float
    eps_rad: float
    arc_half_rad: float | None = None

    def centre_m(self, length_m: float) -> Vec3:
        """Foot-circle centre in the shank frame [m]: (R sin ε, L_B − R cos ε, 0)."""
        return (self.radius_m * math.sin(self.eps_rad),
                length_m - self.radius_m * math.cos(self.eps_rad), 0.0)


@dataclass(frozen=True)
class Segment:
    """One rigid segment. ``length_m``: proximal joint to distal joint (shank: knee to the
    shank end on the foot circle; None for the hip). ``lateral_m``: z of each physical
    leg's mid-plane in this segment (informative, for the 3D model)."""

    name: SegmentName
    length_m: float | None
    placements: tuple[Placement, ...]
    foot: FootGeometry | None = None
    lateral_m: tuple[float, ...] = ()


@dataclass(frozen=True)
class KneeStop:
    """One-sided compliant knee stop (both planar knees)."""

    stiffness_nm_per_rad: float
    damping_nms_per_rad: float
    hyperextension_rad: float


# --------------------------------------------------------------------------- targets
@dataclass(frozen=True)
class ParameterTarget:
    """A planar parameter (name and SI unit of pipeline/model.py): thesis nominal, map
    range and step (None if not swept) and the margin the design must keep from the edge
    of its stable interval (same unit)."""

    name: str
    unit: str
    nominal: float
    range: tuple[float, float] | None
    step: float | None
    margin: float


@dataclass(frozen=True)
class InclineAxis:
    """Incline axis of the stability maps [deg] (negative = downhill): start, stop, step."""

    start_deg: float
    stop_deg: float
    step_deg: float

    def values_deg(self) -> np.ndarray:
        """All incline values [deg], shape (n,), start and stop included."""
        n = int(round((self.stop_deg - self.start_deg) / self.step_deg))
        return self.start_deg + self.step_deg * np.arange(n + 1)

    def values_rad(self) -> np.ndarray:
        """Same in rad, shape (n,)."""
        return np.radians(self.values_deg())


@dataclass(frozen=True)
class Targets:
    """Design targets: Table 3-2 parameters, the incline interval the robot must walk
    (``walk_incline_deg`` = (gentlest, steepest), both ≤ 0), the maps' incline axis, the
    fall-load factor (peak load = factor × weight), the required stress safety factor
    (strength / peak stress) and the total-mass target."""

    parameters: Mapping[str, ParameterTarget]
    walk_incline_deg: tuple[float, float]
    map_incline: InclineAxis
    fall_load_factor: float
    stress_safety_factor: float
    total_mass_kg: float
    # pdw robust: the least acceptable P(walk on every required incline) of the robot as
    # printed under bom/tolerances.yaml (None: not gated)
    min_walk_probability: float | None = None

    @property
    def walk_incline_rad(self) -> tuple[float, float]:
        return (math.radians(self.walk_incline_deg[0]), math.radians(self.walk_incline_deg[1]))


# --------------------------------------------------------------------------- whole BOM
@dataclass(frozen=True, eq=False)
class Bom:
    """The whole robot. ``hash``: sha256 (hex) of the raw bytes of the five files, in
    :data:`BOM_FILES` order, for caching. Mappings are read-only."""

    materials: Mapping[str, Material]
    bought: Mapping[str, BoughtPart]
    printed: Mapping[str, PrintedPart]
    segments: Mapping[SegmentName, Segment]
    knee_stop: KneeStop
    targets: Targets
    source_files: tuple[Path, ...]
    hash: str

    def part(self, name: str) -> BoughtPart | PrintedPart:
        """The bought or printed part called ``name`` (KeyError if none)."""
        if name in self.bought:
            return self.bought[name]
        return self.printed[name]

    def placed_copies(self) -> dict[str, int]:
        """Units placed per part name (all segments)."""
        out: dict[str, int] = {}
        for seg in self.segments.values():
            for p in seg.placements:
                out[p.part] = out.get(p.part, 0) + p.copies
        return out


# =========================================================================== loading
_UNIT_SUFFIXES = {
    "mm": "millimetres", "m": "metres", "cm": "centimetres", "um": "micrometres",
    "g": "grams", "kg": "kilograms", "mg": "milligrams",
    "mpa": "MPa", "gpa": "GPa", "pa": "Pa", "kpa": "kPa",
    "deg": "degrees", "rad": "radians", "kg_m3": "kg/m³", "g_cm3": "g/cm³",
    "nm_per_rad": "N·m/rad", "nms_per_rad": "N·m·s/rad", "n": "newtons",
}
# longest first so "kg_m3" wins over "m3"
_SUFFIX_ORDER = sorted(_UNIT_SUFFIXES, key=len, reverse=True)


def _split_unit(key: str) -> tuple[str, str | None]:
    for suf in _SUFFIX_ORDER:
        if key.endswith("_" + suf) and len(key) > len(suf) + 1:
            return key[: -len(suf) - 1], suf
    return key, None


def _describe(value: Any) -> str:
    if value is None:
        return "null (empty)"
    if isinstance(value, bool):
        return f"{value!r} (true/false)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class _Map:
    """A mapping in a YAML file with its allowed keys; reports unknown keys at once."""

    def __init__(self, src: YamlSource, path: tuple, value: Any, allowed: tuple[str, ...],
                 what: str = "a mapping", free_keys: bool = False):
        self.src, self.path, self.allowed = src, tuple(path), tuple(allowed)
        self.ok = isinstance(value, dict)
        self.d: dict = value if self.ok else {}
        self.suggested: set[str] = set()
        if not self.ok:
            src.problem(self.path, f"expected {what}, found {_describe(value)}", value_line=True)
            return
        if free_keys:
            return
        for key in self.d:
            if key not in self.allowed:
                self.src.problem(self.path + (key,), self._unknown(key))

    def _unknown(self, key: str) -> str:
        stem, unit = _split_unit(key)
        allowed_list = ", ".join(self.allowed)
        for a in self.allowed:
            a_stem, a_unit = _split_unit(a)
            if a_unit and a_stem == stem and unit and unit != a_unit and a not in self.d:
                self.suggested.add(a)
                return (f"unknown key {key!r}: wrong unit, this file gives {a_stem} in "
                        f"{_UNIT_SUFFIXES[a_unit]} as {a!r} (allowed keys: {allowed_list})")
        close = difflib.get_close_matches(key, self.allowed, n=1, cutoff=0.6)
        if close and close[0] not in self.d:
            self.suggested.add(close[0])
            return f"unknown key {key!r}: did you mean {close[0]!r}? (allowed keys: {allowed_list})"
        return f"unknown key {key!r} (allowed keys: {allowed_list})"

    def has(self, key: str) -> bool:
        return key in self.d

    def sub(self, key: str) -> tuple:
        return self.path + (key,)

    def get(self, key: str, required: bool = True, default: Any = None) -> tuple[bool, Any]:
        """(present, value); a missing required key is reported (unless a typo was seen)."""
        if key in self.d:
            return True, self.d[key]
        if required and self.ok and key not in self.suggested:
            self.src.problem(self.path, f"missing key {key!r}")
        return False, default

    def bad(self, key: str, value: Any, allowed: str) -> None:
        self.src.problem(self.sub(key), f"{_describe(value)} is not allowed ({allowed})",
                         value_line=True)

    # typed getters: return None (after reporting) when bad
    def number(self, key: str, *, required: bool = True, default: float | None = None,
               positive: bool = False, nonneg: bool = False, lo: float | None = None,
               hi: float | None = None, nullable: bool = False) -> float | None:
        present, v = self.get(key, required, default)
        if not present:
            return default
        if v is None and nullable:
            return None
        if not _is_number(v) or not math.isfinite(v):
            self.bad(key, v, "must be a finite number" + (" or null" if nullable else ""))
            return None
        v = float(v)
        if positive and not v > 0:
            self.bad(key, v, "must be > 0")
            return None
        if nonneg and v < 0:
            self.bad(key, v, "must be >= 0")
            return None
        if lo is not None and v < lo or hi is not None and v > hi:
            self.bad(key, v, f"must lie in [{lo}, {hi}]")
            return None
        return v

    def integer(self, key: str, *, required: bool = True, default: int | None = None,
                minimum: int = 0) -> int | None:
        present, v = self.get(key, required, default)
        if not present:
            return default
        if isinstance(v, bool) or not isinstance(v, int):
            if _is_number(v) and float(v).is_integer():
                v = int(v)
            else:
                self.bad(key, v, "must be a whole number")
                return None
        if v < minimum:
            self.bad(key, v, f"must be >= {minimum}")
            return None
        return v

    def text(self, key: str, *, required: bool = True, default: str | None = None,
             nonempty: bool = True, nullable: bool = False) -> str | None:
        present, v = self.get(key, required, default)
        if not present:
            return default
        if v is None and nullable:
            return None
        if not isinstance(v, str) or (nonempty and not v.strip()):
            self.bad(key, v, "must be non-empty text" + (" or null" if nullable else ""))
            return None
        return v

    def boolean(self, key: str, *, default: bool = False) -> bool:
        present, v = self.get(key, False, default)
        if not present:
            return default
        if not isinstance(v, bool):
            self.bad(key, v, "must be true or false")
            return default
        return v

    def enum(self, key: str, cls: type[enum.Enum], *, required: bool = True):
        present, v = self.get(key, required)
        if not present:
            return None
        choices = [e.value for e in cls]
        if isinstance(v, str):
            for e in cls:
                if e.value == v:
                    return e
        hint = ""
        if isinstance(v, str):
            close = difflib.get_close_matches(v, choices, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        self.bad(key, v, "must be one of " + ", ".join(choices) + hint)
        return None

    def vector(self, key: str, n: int = 3, *, required: bool = True, positive: bool = False,
               nonzero: bool = False) -> tuple[float, ...] | None:
        present, v = self.get(key, required)
        if not present:
            return None
        if (not isinstance(v, list) or len(v) != n
                or not all(_is_number(x) and math.isfinite(x) for x in v)):
            self.bad(key, v, f"must be a list of {n} finite numbers")
            return None
        out = tuple(float(x) for x in v)
        if positive and not all(x > 0 for x in out):
            self.bad(key, v, "every entry must be > 0")
            return None
        if nonzero and not any(x != 0 for x in out):
            self.bad(key, v, "must not be the zero vector")
            return None
        return out


def _top(src: YamlSource, allowed: tuple[str, ...]) -> _Map:
    data = src.data
    if data is None and not src.problems:
        src.problem((), "the file is empty (expected keys " + ", ".join(allowed) + ")")
        return _Map(src, (), {}, allowed)
    if data is None:
        return _Map(src, (), {}, allowed)
    return _Map(src, (), data, allowed, what="a mapping with keys " + ", ".join(allowed))


def _named_entries(m: _Map, key: str, what: str) -> dict[str, Any]:
    present, v = m.get(key)
    if not present:
        return {}
    if not isinstance(v, dict):
        m.bad(key, v, f"must be a mapping of {what} by name")
        return {}
    if not v:
        m.bad(key, v, f"must list at least one {what}")
    return v


# --------------------------------------------------------------------------- materials
_MATERIAL_KEYS = ("density_kg_m3", "youngs_modulus_mpa", "poisson", "tensile_strength_mpa",
                  "yield_strength_mpa", "source")


def _load_materials(src: YamlSource) -> dict[str, Material]:
    top = _top(src, ("materials",))
    out: dict[str, Material] = {}
    for name, body in _named_entries(top, "materials", "material").items():
        m = _Map(src, ("materials", name), body, _MATERIAL_KEYS, what="a material mapping")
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


def _material_ref(m: _Map, key: str, materials: dict[str, Material], declared: set[str], *,
                  nullable: bool) -> tuple[bool, Material | None]:
    """(ok, material) for a reference by name; undefined names are reported."""
    present, name = m.get(key)
    if not present:
        return False, None
    if name is None and nullable:
        return True, None
    if not isinstance(name, str) or not name:
        m.bad(key, name, "must name a material of materials.yaml" + (" or be null" if nullable else ""))
        return False, None
    if name in materials:
        return True, materials[name]
    if name in declared:  # defined but invalid: already reported in materials.yaml
        return False, None
    close = difflib.get_close_matches(name, sorted(declared), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    m.src.problem(m.sub(key), f"material {name!r} is not defined in materials.yaml (defined: "
                  + ", ".join(sorted(declared)) + hint + ")", value_line=True)
    return False, None


# --------------------------------------------------------------------------- bought
_BOUGHT_KEYS = ("description", "quantity", "mass_g", "mass_source", "source_note", "material",
                "geometry", "spare")
_GEOMETRY_KEYS = {
    PrimitiveKind.POINT: ("kind",),
    PrimitiveKind.CYLINDER: ("kind", "diameter_mm", "length_mm"),
    PrimitiveKind.TUBE: ("kind", "outer_diameter_mm", "inner_diameter_mm", "length_mm"),
    PrimitiveKind.BOX: ("kind", "size_mm"),
}
FROM_DENSITY = "from_density"


def _load_primitive(src: YamlSource, path: tuple, body: Any) -> Primitive | None:
    probe = _Map(src, path, body, ("kind",), what="a geometry mapping", free_keys=True)
    if not probe.ok:
        return None
    kind = probe.enum("kind", PrimitiveKind)
    if kind is None:
        return None
    m = _Map(src, path, body, _GEOMETRY_KEYS[kind])
    if kind is PrimitiveKind.POINT:
        return PointPrimitive()
    if kind is PrimitiveKind.CYLINDER:
        d, l = m.number("diameter_mm", positive=True), m.number("length_mm", positive=True)
        return None if d is None or l is None else CylinderPrimitive(d * MM, l * MM)
    if kind is PrimitiveKind.TUBE:
        od = m.number("outer_diameter_mm", positive=True)
        idia = m.number("inner_diameter_mm", nonneg=True)
        l = m.number("length_mm", positive=True)
        if od is None or idia is None or l is None:
            return None
        if idia >= od:
            m.bad("inner_diameter_mm", idia, f"must be smaller than outer_diameter_mm = {od}")
            return None
        return TubePrimitive(od * MM, idia * MM, l * MM)
    size = m.vector("size_mm", positive=True)
    return None if size is None else BoxPrimitive(tuple(s * MM for s in size))


def _load_bought(src: YamlSource, materials: dict[str, Material],
                 declared_materials: set[str]) -> tuple[dict[str, BoughtPart], set[str]]:
    top = _top(src, ("parts",))
    out: dict[str, BoughtPart] = {}
    entries = _named_entries(top, "parts", "bought part")
    for name, body in entries.items():
        m = _Map(src, ("parts", name), body, _BOUGHT_KEYS, what="a bought-part mapping")
        if not m.ok:
            continue
        description = m.text("description")
        quantity = m.integer("quantity", minimum=1)
        spare = m.integer("spare", required=False, default=0, minimum=0)
        source = m.enum("mass_source", MassSource)
        note = m.text("source_note")
        mat_ok, material = _material_ref(m, "material", materials, declared_materials, nullable=True)
        geo_present, geo_body = m.get("geometry")
        geometry = _load_primitive(src, m.sub("geometry"), geo_body) if geo_present else None
        mass_kg = None
        present, raw = m.get("mass_g")
        if present and raw == FROM_DENSITY:
            if source is not None and source is not MassSource.ESTIMATE:
                m.bad("mass_source", source.value, f"must be 'estimate' when mass_g is {FROM_DENSITY}")
            elif m.has("material") and m.d["material"] is None:
                m.bad("mass_g", raw, f"{FROM_DENSITY} needs a material (material is null)")
            elif geometry is not None and geometry.volume_m3 <= 0:
                m.bad("mass_g", raw, f"{FROM_DENSITY} needs a solid geometry, not a point")
            elif material is not None and geometry is not None:
                mass_kg = material.density_kg_m3 * geometry.volume_m3
        elif present:
            if not _is_number(raw) or not math.isfinite(raw):
                m.bad("mass_g", raw, f"must be a number of grams > 0 or {FROM_DENSITY!r}")
            else:
                v = m.number("mass_g", positive=True)
                mass_kg = None if v is None else v * G
        if quantity is not None and spare is not None and spare > quantity:
            m.bad("spare", spare, f"must be <= quantity = {quantity}")
            spare = None
        if None in (description, quantity, spare, source, note, geometry, mass_kg) or not mat_ok:
            continue
        out[name] = BoughtPart(name=name, description=description, quantity=quantity,
                               mass_kg=mass_kg, mass_source=source, source_note=note,
                               material=material, geometry=geometry, spare=spare)
    return out, set(entries)


# --------------------------------------------------------------------------- printed
# Generator names of the contract (used only when parts.registry cannot be imported).
CONTRACT_GENERATORS = ("foot", "knee_joint_thigh", "knee_joint_shank", "hip_joint_thigh", "clamp",
                       "idler_base", "imu_base", "imu_counterweight", "spacer", "sole",
                       "clamping_ring", "knee_stop")
_PROFILE_KEYS = ("perimeters", "line_width_mm", "layer_height_mm", "top_layers", "bottom_layers",
                 "infill_fraction")
_PRINTED_KEYS = ("description", "generator", "params", "material", "print", "quantity",
                 "weighed_mass_g", "spare")


def _load_profile(src: YamlSource, path: tuple, name: str, body: Any) -> PrintSettings | None:
    m = _Map(src, path, body, _PROFILE_KEYS, what="a print-settings mapping")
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
        m.bad("layer_height_mm", vals["layer_height_mm"],
              f"must not exceed line_width_mm = {vals['line_width_mm']}")
        return None
    return PrintSettings(name=name, perimeters=vals["perimeters"],
                         line_width_m=vals["line_width_mm"] * MM,
                         layer_height_m=vals["layer_height_mm"] * MM,
                         top_layers=vals["top_layers"], bottom_layers=vals["bottom_layers"],
                         infill_fraction=vals["infill_fraction"])


def _field_types(params_type: type) -> dict[str, Any]:
    import typing
    try:
        return typing.get_type_hints(params_type)
    except Exception:  # unresolved annotations: fall back to the raw ones
        return {f.name: f.type for f in fields(params_type)}


def _check_param(m: _Map, key: str, value: Any, hint: Any) -> tuple[bool, Any]:
    """(ok, converted) for one generator parameter against its dataclass field type."""
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        for e in hint:
            if e.value == value or e.name == value:
                return True, e
        m.bad(key, value, "must be one of " + ", ".join(str(e.value) for e in hint))
        return False, None
    if hint is bool or hint == "bool":
        if isinstance(value, bool):
            return True, value
        m.bad(key, value, "must be true or false")
        return False, None
    if hint is int or hint == "int":
        if isinstance(value, int) and not isinstance(value, bool):
            return True, value
        m.bad(key, value, "must be a whole number")
        return False, None
    if hint is float or hint == "float":
        if _is_number(value) and math.isfinite(value):
            v = float(value)
            if key.endswith("_mm") and any(w in key for w in _DIMENSION_WORDS) and v <= 0:
                m.bad(key, value, "a dimension must be > 0")
                return False, None
            return True, v
        m.bad(key, value, "must be a finite number (mm)" if key.endswith("_mm") else "must be a finite number")
        return False, None
    if hint is str or hint == "str":
        if isinstance(value, str):
            return True, value
        m.bad(key, value, "must be text")
        return False, None
    return True, value  # other types: the dataclass itself validates


_DIMENSION_WORDS = ("diameter", "radius", "length", "width", "thickness", "height", "wall",
                    "depth", "size")


def _load_params(src: YamlSource, path: tuple, body: Any, gen_name: str, generator: Any) -> Any:
    """The generator's params dataclass instance (or a read-only mapping without registry)."""
    if body is None:
        body = {}
    if generator is None:
        m = _Map(src, path, body, (), what="a mapping of generator parameters", free_keys=True)
        return MappingProxyType(dict(m.d)) if m.ok else None
    ptype = generator.params_type
    names = tuple(f.name for f in fields(ptype))
    m = _Map(src, path, body, names, what=f"a mapping of {gen_name} parameters")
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
        return ptype(**kwargs)
    except Exception as exc:  # the params dataclass's own checks
        src.problem(path, f"{gen_name} parameters rejected: {exc}", value_line=True)
        return None


def _load_printed(src: YamlSource, materials: dict[str, Material], declared_materials: set[str],
                  generators: Mapping[str, Any] | None) -> tuple[dict[str, PrintedPart], set[str]]:
    top = _top(src, ("print_profiles", "parts"))
    profiles: dict[str, PrintSettings] = {}
    profile_entries = _named_entries(top, "print_profiles", "print profile")
    for name, body in profile_entries.items():
        ps = _load_profile(src, ("print_profiles", name), name, body)
        if ps is not None:
            profiles[name] = ps
    gen_names = tuple(sorted(generators)) if generators is not None else CONTRACT_GENERATORS
    out: dict[str, PrintedPart] = {}
    entries = _named_entries(top, "parts", "printed part")
    for name, body in entries.items():
        m = _Map(src, ("parts", name), body, _PRINTED_KEYS, what="a printed-part mapping")
        if not m.ok:
            continue
        description = m.text("description")
        quantity = m.integer("quantity", minimum=1)
        spare = m.integer("spare", required=False, default=0, minimum=0)
        mat_ok, material = _material_ref(m, "material", materials, declared_materials, nullable=False)
        weighed = m.number("weighed_mass_g", required=False, positive=True, nullable=True)
        weighed_ok = weighed is not None or not m.has("weighed_mass_g") or m.d["weighed_mass_g"] is None
        gen_name = m.text("generator")
        params = None
        if gen_name is not None:
            if gen_name not in gen_names:
                close = difflib.get_close_matches(gen_name, gen_names, n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                m.bad("generator", gen_name, "unknown generator, must be one of "
                      + ", ".join(gen_names) + hint)
                gen_name = None
            else:
                gen = generators[gen_name] if generators is not None else None
                params = _load_params(src, m.sub("params"), m.d.get("params"), gen_name, gen)
        settings = None
        present, pv = m.get("print")
        if present:
            if isinstance(pv, str):
                settings = profiles.get(pv)
                if settings is None and pv not in profile_entries:
                    close = difflib.get_close_matches(pv, sorted(profile_entries), n=1, cutoff=0.6)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    m.bad("print", pv, "must name a print profile of print_profiles ("
                          + ", ".join(sorted(profile_entries)) + ")" + hint + " or be a mapping")
            else:
                settings = _load_profile(src, m.sub("print"), f"{name}:inline", pv)
        if quantity is not None and spare is not None and spare > quantity:
            m.bad("spare", spare, f"must be <= quantity = {quantity}")
            spare = None
        if (None in (description, quantity, spare, gen_name, params, settings)
                or not mat_ok or not weighed_ok):
            continue
        out[name] = PrintedPart(name=name, description=description, generator=gen_name,
                                params=params, material=material, print=settings,
                                quantity=quantity,
                                weighed_mass_kg=None if weighed is None else weighed * G,
                                spare=spare)
    return out, set(entries)


# --------------------------------------------------------------------------- assembly
_SEGMENT_KEYS = ("length_mm", "lateral_mm", "foot", "placements")
_PLACEMENT_KEYS = ("part", "label", "quantity", "position_mm", "axis", "rotation_deg", "mirror_z",
                   "adjustable")
_ADJ_KEYS = ("direction", "min_mm", "max_mm")
_SHANKS = (SegmentName.OUTER_SHANK, SegmentName.INNER_SHANK)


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


def _load_placement(src: YamlSource, path: tuple, body: Any, bought: set[str], printed: set[str],
                    placed_lines: dict[str, list[int]]) -> Placement | None:
    m = _Map(src, path, body, _PLACEMENT_KEYS, what="a placement mapping")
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
            names = sorted(bought | printed)
            close = difflib.get_close_matches(part, names, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}?" if close else "see bought.yaml and printed.yaml"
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
        a = _Map(src, m.sub("adjustable"), m.d["adjustable"], _ADJ_KEYS,
                 what="an adjustable mapping (direction, min_mm, max_mm)")
        direction = a.vector("direction", nonzero=True) if a.ok else None
        lo, hi = (a.number("min_mm"), a.number("max_mm")) if a.ok else (None, None)
        adj_ok = None not in (direction, lo, hi)
        if adj_ok and lo > hi:
            a.bad("max_mm", hi, f"must be >= min_mm = {lo}")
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


def _load_assembly(src: YamlSource, bought: set[str], printed: set[str]):
    """(segments, knee stop, counts {part: copies placed}, skip, placed_lines): ``skip`` =
    part names whose count is unknown because a placement of theirs is invalid (None = all)."""
    top = _top(src, ("knee_stop", "segments"))
    knee = None
    present, kb = top.get("knee_stop")
    if present:
        k = _Map(src, ("knee_stop",), kb,
                 ("stiffness_nm_per_rad", "damping_nms_per_rad", "hyperextension_deg"),
                 what="a knee-stop mapping")
        if k.ok:
            vals = (k.number("stiffness_nm_per_rad", positive=True),
                    k.number("damping_nms_per_rad", nonneg=True),
                    k.number("hyperextension_deg", lo=0.0, hi=20.0))
            if None not in vals:
                knee = KneeStop(vals[0], vals[1], math.radians(vals[2]))
    segments: dict[SegmentName, Segment] = {}
    counts: dict[str, int] = {}
    skip: set[str] | None = set()
    placed_lines: dict[str, list[int]] = {}
    entries = _named_entries(top, "segments", "segment")
    if not entries:
        skip = None
    valid_names = [s.value for s in SegmentName]
    for key in entries:
        if key not in valid_names:
            close = difflib.get_close_matches(key, valid_names, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}? " if close else ""
            src.problem(("segments", key), f"unknown segment {key!r} ({hint}allowed: "
                        + ", ".join(valid_names) + ")")
    if top.ok and top.has("segments") and isinstance(top.d["segments"], dict):
        for name in valid_names:
            if name not in entries:
                src.problem(("segments",), f"missing segment {name!r}")
                skip = None
    for seg_name in SegmentName:
        if seg_name.value not in entries:
            continue
        path = ("segments", seg_name.value)
        s = _Map(src, path, entries[seg_name.value], _SEGMENT_KEYS, what="a segment mapping")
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
            if not isinstance(lv, list) or not all(_is_number(x) and math.isfinite(x) for x in lv):
                s.bad("lateral_mm", lv, "must be a list of numbers (mm)")
            else:
                lateral = tuple(float(x) * MM for x in lv)
        foot = None
        if seg_name in _SHANKS:
            present, fb = s.get("foot")
            if present:
                f = _Map(src, s.sub("foot"), fb, ("radius_mm", "eps_rad"), what="a foot mapping")
                if f.ok:
                    r, e = f.number("radius_mm", positive=True), f.number("eps_rad", lo=-1.5, hi=1.5)
                    if None not in (r, e):
                        foot = FootGeometry(r * MM, e)
        elif s.has("foot"):
            src.problem(s.sub("foot"), "a foot is only allowed on outer_shank and inner_shank")
        present, pb = s.get("placements")
        placements = []
        if present:
            if not isinstance(pb, list):
                s.bad("placements", pb, "must be a list of placements")
                skip = None
            else:
                for i, body in enumerate(pb):
                    p = _load_placement(src, path + ("placements", i), body, bought, printed,
                                        placed_lines)
                    if p is None:
                        if isinstance(body, dict) and isinstance(body.get("part"), str):
                            if skip is not None:  # the part, or the one it was meant to be
                                skip.add(body["part"])
                                skip.update(difflib.get_close_matches(
                                    body["part"], sorted(bought | printed), n=1, cutoff=0.6))
                        else:
                            skip = None
                        continue
                    placements.append(p)
                    counts[p.part] = counts.get(p.part, 0) + p.copies
        if (seg_name is not SegmentName.HIP and length is None) or (seg_name in _SHANKS and foot is None):
            continue
        segments[seg_name] = Segment(name=seg_name, length_m=None if length is None else length * MM,
                                     placements=tuple(placements), foot=foot, lateral_m=lateral)
    return segments, knee, counts, skip, placed_lines


# --------------------------------------------------------------------------- targets
REQUIRED_TARGETS = ("m_U", "I_U", "L_U", "l_U", "m_B", "I_B", "L_B", "l_B", "l_BX", "k", "d",
                    "I_H", "M", "R", "eps")
_TARGET_KEYS = ("parameters", "margin_fraction_of_range", "walk_incline_deg", "map_incline_deg",
                "fall_load_factor", "stress_safety_factor", "total_mass_kg",
                "min_walk_probability")


def _load_targets(src: YamlSource) -> Targets | None:
    top = _top(src, _TARGET_KEYS)
    frac = top.number("margin_fraction_of_range", lo=0.0, hi=0.5)
    params: dict[str, ParameterTarget] = {}
    ok = True
    entries = _named_entries(top, "parameters", "parameter")
    names = sorted(SPECS)
    for name, body in entries.items():
        path = ("parameters", name)
        if name not in SPECS:
            close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}? " if close else ""
            src.problem(path, f"unknown parameter {name!r} ({hint}allowed: {', '.join(names)})")
            ok = False
            continue
        m = _Map(src, path, body, ("unit", "nominal", "range", "step", "margin"),
                 what="a parameter mapping")
        if not m.ok:
            ok = False
            continue
        unit = m.text("unit")
        if unit is not None and unit != SPECS[name].unit:
            m.bad("unit", unit, f"{name} is in {SPECS[name].unit!r} (pipeline/model.py)")
            unit = None
        nominal = m.number("nominal")
        rng = None
        good = unit is not None and nominal is not None
        if m.has("range") and m.d["range"] is not None:
            rng = m.vector("range", n=2)
            if rng is None:
                good = False
            elif not rng[0] < rng[1]:
                m.bad("range", list(rng), "must be [low, high] with low < high")
                good = False
            elif nominal is not None and not rng[0] <= nominal <= rng[1]:
                m.bad("nominal", nominal, f"must lie in its range {list(rng)}")
                good = False
        step = m.number("step", required=False, positive=True, nullable=True)
        if rng is not None and step is None and m.d.get("step") is None:
            m.get("step")  # required with a range
            good = False
        if rng is not None and step is not None and step > rng[1] - rng[0]:
            m.bad("step", step, f"must not exceed the range width {rng[1] - rng[0]:.6g}")
            good = False
        margin = m.number("margin", required=False, nonneg=True)
        if margin is None and m.has("margin"):
            good = False
        if not good:
            ok = False
            continue
        if margin is None:
            margin = (frac or 0.0) * (rng[1] - rng[0]) if rng is not None else 0.0
        params[name] = ParameterTarget(name, unit, nominal, rng, step, margin)
    if top.ok and top.has("parameters") and isinstance(top.d["parameters"], dict):
        missing = [n for n in REQUIRED_TARGETS if n not in entries]
        if missing:
            src.problem(("parameters",), "missing parameters: " + ", ".join(missing))
            ok = False
    walk = top.vector("walk_incline_deg", n=2)
    if walk is not None and not (walk[0] <= 0 and walk[1] < walk[0]):
        top.bad("walk_incline_deg", list(walk),
                "must be [gentlest, steepest] in degrees with 0 >= gentlest > steepest")
        walk = None
    axis = None
    present, ab = top.get("map_incline_deg")
    if present:
        a = _Map(src, ("map_incline_deg",), ab, ("start", "stop", "step"),
                 what="a mapping with start, stop, step (deg)")
        if a.ok:
            st, sp, dt = a.number("start", hi=0.0), a.number("stop", hi=0.0), a.number("step")
            if None not in (st, sp, dt):
                n = (sp - st) / dt if dt != 0 else -1
                if dt == 0 or n < 1 or abs(n - round(n)) > 1e-6 * max(1.0, abs(n)):
                    a.bad("step", dt, f"must go from start {st} to stop {sp} in a whole number of steps")
                else:
                    axis = InclineAxis(st, sp, dt)
    if axis is not None and walk is not None:
        lo, hi = min(axis.start_deg, axis.stop_deg), max(axis.start_deg, axis.stop_deg)
        if not (lo <= walk[1] and walk[0] <= hi):
            top.bad("walk_incline_deg", list(walk), f"must lie inside the map axis [{lo}, {hi}] deg")
            walk = None
    fall = top.number("fall_load_factor", positive=True)
    sf = top.number("stress_safety_factor", lo=1.0, hi=100.0)
    total = top.number("total_mass_kg", positive=True)
    # pdw robust's gate (optional)
    p_walk = top.number("min_walk_probability", required=False, lo=0.0, hi=1.0, nullable=True)
    if p_walk is None and top.has("min_walk_probability") and top.d["min_walk_probability"] is not None:
        return None
    if not ok or None in (frac, walk, axis, fall, sf, total):
        return None
    return Targets(parameters=MappingProxyType(params), walk_incline_deg=walk, map_incline=axis,
                   fall_load_factor=fall, stress_safety_factor=sf, total_mass_kg=total,
                   min_walk_probability=p_walk)


# --------------------------------------------------------------------------- top level
def _registry() -> Mapping[str, Any] | None:
    """``parts.registry.GENERATORS`` or None while parts/ has no registry."""
    try:
        from parts.registry import GENERATORS
    except ImportError:
        return None
    return GENERATORS


def _check_quantities(parts: Mapping[str, Any], src: YamlSource, counts: dict[str, int],
                      skip: set[str] | None, placed_lines: dict[str, list[int]],
                      asm: YamlSource) -> None:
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


def _check_feet(segments: Mapping[SegmentName, Segment], printed: Mapping[str, PrintedPart],
                asm: YamlSource) -> None:
    """A foot generator's radius parameter (if it has one) must equal the segment's foot R;
    the printed arc (``arc_half_angle_rad``) of the segment's foot parts is stored in its
    foot (all foot parts of a segment must agree, and the arc must reach the shank end)."""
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
        for i, p in enumerate(seg.placements):
            part = printed.get(p.part)
            if part is None or part.generator != "foot" or not is_dataclass(part.params):
                continue
            r_mm = getattr(part.params, "radius_mm", None)
            if isinstance(r_mm, (int, float)) and abs(r_mm * MM - seg.foot.radius_m) > 1e-9:
                asm.problem(("segments", seg.name.value, "foot", "radius_mm"),
                            f"{seg.foot.radius_m / MM:g} mm differs from the radius_mm = {r_mm:g} "
                            f"of its foot part {p.part!r} (printed.yaml)", value_line=True)


def load_bom(bom_dir: Path | str, generators: Mapping[str, Any] | None = None) -> Bom:
    """Load and validate ``bom_dir``'s five YAML files (see the module docstring).

    Parameters
    ----------
    bom_dir : directory holding :data:`BOM_FILES`.
    generators : name → Generator (``params_type`` is used); default
        ``parts.registry.GENERATORS`` (when parts/ has no registry yet, params stay a
        read-only mapping of the YAML values and only generator names are checked).

    Raises
    ------
    ValidationError
        with one message per problem, ``"<file>:<line>: <key path>: <problem>"``.
    """
    bom_dir = Path(bom_dir)
    if generators is None:
        generators = _registry()
    srcs = {name: load_yaml_source(bom_dir / name, display=str(bom_dir / name))
            for name in BOM_FILES}
    mat_src, bought_src, printed_src, asm_src, tgt_src = (srcs[n] for n in BOM_FILES)

    def entry_names(src: YamlSource, key: str) -> set[str]:
        d = src.data.get(key) if isinstance(src.data, dict) else None
        return set(d) if isinstance(d, dict) else set()

    materials = _load_materials(mat_src) if not mat_src.problems else {}
    declared_materials = entry_names(mat_src, "materials")
    bought, bought_names = ({}, entry_names(bought_src, "parts"))
    if not bought_src.problems:
        bought, bought_names = _load_bought(bought_src, materials, declared_materials)
    printed, printed_names = ({}, entry_names(printed_src, "parts"))
    if not printed_src.problems:
        printed, printed_names = _load_printed(printed_src, materials, declared_materials, generators)
    both = bought_names & printed_names
    for name in sorted(both):
        printed_src.problem(("parts", name), f"part name {name!r} is also used in bought.yaml "
                            "(names must be unique across bought and printed parts)")
    segments, knee, counts, skip = {}, None, {}, None
    placed_lines: dict[str, list[int]] = {}
    if not asm_src.problems:
        segments, knee, counts, skip, placed_lines = _load_assembly(asm_src, bought_names, printed_names)
    targets = _load_targets(tgt_src) if not tgt_src.problems else None
    _check_quantities(bought, bought_src, counts, skip, placed_lines, asm_src)
    _check_quantities(printed, printed_src, counts, skip, placed_lines, asm_src)
    _check_feet(segments, printed, asm_src)
    problems = [p for n in BOM_FILES for p in srcs[n].problems]
    if problems:
        raise ValidationError(problems)
    digest = hashlib.sha256()
    for name in BOM_FILES:
        digest.update(name.encode() + b"\0" + srcs[name].raw + b"\0")
    return Bom(materials=MappingProxyType(materials), bought=MappingProxyType(bought),
               printed=MappingProxyType(printed), segments=MappingProxyType(segments),
               knee_stop=knee, targets=targets,
               source_files=tuple(bom_dir / n for n in BOM_FILES), hash=digest.hexdigest())

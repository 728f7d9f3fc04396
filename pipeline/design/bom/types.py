"""The typed, frozen view of the BOM: every class a loader of ``bom/*.yaml`` returns.

Units: SI (m, kg, Pa, rad) everywhere, converted once at load; the exceptions say so in
their names (incline angles of the targets in degrees, ``*_deg``, with ``*_rad``
properties; a printed part's ``params`` are its generator's own dataclass, in mm).

Frames: a segment frame has its origin on the proximal joint axis, x forward, y along the
segment pointing distally, z = x × y (the robot's left, the joint axis). A placement maps
the part frame into the segment frame: ``p_segment = rotation @ p_part + position_m``. A
primitive's axis is its local z and it is centred at its local origin.
"""

from __future__ import annotations

import copyreg
import enum
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Mapping, Union

import numpy as np

from parts.fits import FitKind
from pipeline.core.axes import Axis
from pipeline.core.yamlsrc import YamlSource, format_path


def read_only(d: dict) -> Mapping:
    """``d`` as a read-only mapping (how the frozen BOM holds its mappings)."""
    return MappingProxyType(d)


def _reduce_read_only_mapping(m: MappingProxyType) -> tuple:
    return read_only, (dict(m),)


# The frozen BOM holds its mappings read-only (MappingProxyType), which pickle does not
# know: registered here so that a Bom (and a Design) crosses to a worker process whole and
# comes back read-only.
copyreg.pickle(MappingProxyType, _reduce_read_only_mapping)

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
IDENTITY: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


# --------------------------------------------------------------------------- enums
class MassSource(enum.Enum):
    """Where a bought part's mass comes from."""

    MEASURED = "measured"
    CATALOGUE = "catalogue"
    ESTIMATE = "estimate"


class PrimitiveKind(enum.Enum):
    """Simple solid used for a bought part's inertia (uniform density, axis = local z)."""

    POINT = "point"
    CYLINDER = "cylinder"
    TUBE = "tube"
    BOX = "box"


# A rotation taking the local z axis (a cylinder's axis) to each local axis.
AXIS_ROTATION: Mapping[Axis, np.ndarray] = MappingProxyType({
    Axis.X: np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    Axis.Y: np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    Axis.Z: np.eye(3),
})


class SegmentName(enum.Enum):
    """Rigid segments of the planar-equivalent robot (each leg segment = a physical pair)."""

    HIP = "hip"
    OUTER_THIGH = "outer_thigh"
    OUTER_SHANK = "outer_shank"
    INNER_THIGH = "inner_thigh"
    INNER_SHANK = "inner_shank"


SHANKS = (SegmentName.OUTER_SHANK, SegmentName.INNER_SHANK)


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
        if self.yield_strength_pa is not None:
            return self.yield_strength_pa
        return self.tensile_strength_pa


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
        return (math.pi / 4 * (self.outer_diameter_m ** 2 - self.inner_diameter_m ** 2)
                * self.length_m)


@dataclass(frozen=True)
class BoxBore:
    """A through bore of a box: diameter ``diameter_m``, along the local ``axis``, its axis
    through ``at_m`` (local frame, m; the component along ``axis`` is 0)."""

    axis: Axis
    diameter_m: float
    at_m: Vec3


@dataclass(frozen=True)
class BoxPrimitive:
    """Solid box with edge lengths ``size_m`` = (x, y, z) along the local axes, centred [m],
    less its through ``bores`` (e.g. a block that slides on shafts)."""

    size_m: Vec3
    bores: tuple[BoxBore, ...] = ()
    kind: ClassVar[PrimitiveKind] = PrimitiveKind.BOX

    @property
    def solid_volume_m3(self) -> float:
        """The box's volume without its bores [m^3]."""
        return self.size_m[0] * self.size_m[1] * self.size_m[2]

    def bore_volume_m3(self, b: BoxBore) -> float:
        """One bore's volume [m^3] (through the box along its axis)."""
        return math.pi / 4 * b.diameter_m ** 2 * self.size_m[b.axis.index]

    @property
    def volume_m3(self) -> float:
        return self.solid_volume_m3 - sum(self.bore_volume_m3(b) for b in self.bores)


Primitive = Union[PointPrimitive, CylinderPrimitive, TubePrimitive, BoxPrimitive]


@dataclass(frozen=True)
class BeltLoop:
    """A closed belt's shape in the assembly (not its mass model): the loop around two
    pulleys of diameter ``pulley_diameter_m`` whose centres lie ``centre_distance_m`` apart
    on the local y axis (at ±half of it), belt ``thickness_m`` outside the pulleys'
    circles, ``width_m`` along local z, centred [m]."""

    pulley_diameter_m: float
    centre_distance_m: float
    thickness_m: float
    width_m: float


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
    assembly_shape: BeltLoop | None = None   # the solid `pdw assembly` places, if not geometry


@dataclass(frozen=True)
class PrintSettings:
    """The FDM print settings that set a printed part's density distribution.

    Lengths in m; ``infill_fraction`` in [0, 1]; ``perimeters``, ``top_layers`` and
    ``bottom_layers`` >= 0 (counts of lines and layers printed at full density).
    """

    perimeters: int
    line_width_m: float
    layer_height_m: float
    top_layers: int
    bottom_layers: int
    infill_fraction: float

    def __post_init__(self) -> None:
        if not (0.0 <= self.infill_fraction <= 1.0):
            raise ValueError(f"infill_fraction must be in [0, 1], got {self.infill_fraction}")
        if not (self.line_width_m > 0 and self.layer_height_m > 0):
            raise ValueError("line_width_m and layer_height_m must be > 0")
        if min(self.perimeters, self.top_layers, self.bottom_layers) < 0:
            raise ValueError("perimeters, top_layers and bottom_layers must be >= 0")

    @property
    def wall_m(self) -> float:
        """Horizontal wall thickness t_w = perimeters × line width [m]."""
        return self.perimeters * self.line_width_m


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
    print_profile: str = ""  # the print profile's name, "<part>:inline" for an inline mapping


@dataclass(frozen=True)
class Printer:
    """The FDM printer the parts are printed on (``printer:`` of printed.yaml), SI units.

    ``bed_m``: the build volume (x, y, z) [m], z up = the parts' print direction;
    ``nozzle_m``: the nozzle diameter; ``filament_diameter_m``: the filament's diameter;
    ``print_speed_m_s``: a rough mean extrusion speed, for the rough print time only;
    ``margin_m``: the strip kept clear along each bed edge (skirt, brim, clips) [m].
    """

    name: str
    bed_m: Vec3
    nozzle_m: float
    filament_diameter_m: float
    print_speed_m_s: float
    margin_m: float = 0.005

    def __post_init__(self) -> None:
        if not (len(self.bed_m) == 3 and all(b > 0 for b in self.bed_m)):
            raise ValueError(f"bed_m must be three lengths > 0, got {self.bed_m}")
        if min(self.nozzle_m, self.filament_diameter_m, self.print_speed_m_s) <= 0:
            raise ValueError("nozzle_m, filament_diameter_m and print_speed_m_s must be > 0")
        if not (0 <= 2 * self.margin_m < min(self.bed_m[0], self.bed_m[1])):
            raise ValueError(f"margin_m {self.margin_m} leaves no room on the bed {self.bed_m}")

    @property
    def usable_m(self) -> Vec3:
        """The build volume less the margin along each bed edge (x, y, z) [m]."""
        return (self.bed_m[0] - 2 * self.margin_m, self.bed_m[1] - 2 * self.margin_m,
                self.bed_m[2])


# A common 220 x 220 x 250 mm bed printer with a 0.4 mm nozzle and 1.75 mm filament: the
# printer of a printed.yaml without a ``printer:`` declaration.
DEFAULT_PRINTER = Printer(name="generic 220 x 220 x 250 mm bed", bed_m=(0.220, 0.220, 0.250),
                          nozzle_m=0.4e-3, filament_diameter_m=1.75e-3, print_speed_m_s=0.060,
                          margin_m=0.005)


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
    circle of ``radius_m``, ``eps_rad`` behind its lowest point (the thesis's foot, R and
    ε of Table 3-2). ``arc_half_rad``: the printed contact arc spans ±arc_half_rad about
    the foot axis (the shank direction through the circle centre), taken from the
    segment's foot part (``arc_half_angle_rad`` of the ``foot`` generator); None when no
    foot part is placed."""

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
class FitDeclaration:
    """A fit declared in ``assembly.yaml``: ``inner`` (a bought cylinder or tube: a shaft,
    a bearing's outer ring) sits in ``outer`` with a clearance of ``kind``'s band
    (:data:`parts.fits.FIT_CLEARANCE_MM`). Both are ``"<segment>/<placement label>"``; the
    fit holds for every pose of the two lines (a mirrored copy with its mirrored partner)."""

    inner: str
    outer: str
    kind: FitKind
    line: int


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
    (strength / peak stress), the total-mass target, and the parameters whose design
    value must lie inside their range (``in_range_required``; Table 3-2's ranges are the
    thesis's sweep ranges, not requirements, so none by default)."""

    parameters: Mapping[str, ParameterTarget]
    walk_incline_deg: tuple[float, float]
    map_incline: InclineAxis
    fall_load_factor: float
    stress_safety_factor: float
    total_mass_kg: float
    in_range_required: tuple[str, ...] = ()
    # the least acceptable P(walk on every required incline) of the robot as printed under
    # bom/tolerances.yaml (``pdw robust``; None: not gated)
    min_walk_probability: float | None = None
    # the least 3D clearances along the gait [mm] (pipeline.assembly.clearance; None: not
    # gated): between any part of the inner and of the outer legs, and of the swing shank
    # above the slope at mid-swing
    min_leg_clearance_mm: float | None = None
    min_foot_ground_clearance_mm: float | None = None
    # the least step down [mm] and hip push (the smaller of forward and backward) [N s] the
    # planar gait survives on every required incline (pipeline.stability.disturbance;
    # None: reported only)
    min_step_down_mm: float | None = None
    min_push_ns: float | None = None

    @property
    def walk_incline_rad(self) -> tuple[float, float]:
        return (math.radians(self.walk_incline_deg[0]), math.radians(self.walk_incline_deg[1]))


# --------------------------------------------------------------------------- whole BOM
@dataclass(frozen=True, eq=False)
class Bom:
    """The whole robot. ``hash``: sha256 (hex) of the raw bytes of the five files, in
    :data:`pipeline.design.bom.BOM_FILES` order, for caching. Mappings are read-only."""

    materials: Mapping[str, Material]
    bought: Mapping[str, BoughtPart]
    printed: Mapping[str, PrintedPart]
    segments: Mapping[SegmentName, Segment]
    knee_stop: KneeStop
    targets: Targets
    source_files: tuple[Path, ...]
    hash: str
    # the parsed files by name (``"printed.yaml"``), for messages about a value found
    # wrong after loading (a part that cannot be built, a weighed mass far from its model)
    sources: Mapping[str, YamlSource] = field(default_factory=lambda: MappingProxyType({}))
    fits: tuple[FitDeclaration, ...] = ()
    # the printer of printed.yaml's ``printer:`` (DEFAULT_PRINTER when not declared)
    printer: Printer = DEFAULT_PRINTER

    def problem_at(self, file_name: str, path: tuple, message: str, *,
                   value_line: bool = False) -> str:
        """``"<file>:<line>: <key path>: <message>"`` for ``path`` of BOM file
        ``file_name``; without the line when the BOM was not read from files."""
        src = self.sources.get(file_name)
        if src is None:
            return f"{file_name}: {format_path(path)}: {message}"
        return src.message(path, message, value_line=value_line)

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


__all__ = [
    "Adjustable", "Bom", "BoughtPart", "BoxPrimitive", "CylinderPrimitive", "DEFAULT_PRINTER",
    "FitDeclaration", "FootGeometry", "IDENTITY", "InclineAxis", "KneeStop", "Mat3",
    "MassSource", "Material", "ParameterTarget", "PartKind", "Placement", "PointPrimitive",
    "Primitive", "PrimitiveKind", "PrintSettings", "PrintedPart", "Printer", "SHANKS",
    "Segment", "SegmentName", "Targets", "TubePrimitive", "Vec3",
]

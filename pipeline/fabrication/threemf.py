"""Slicer-ready 3MF files: one per print profile the design uses, every copy on the bed.

:func:`threemf_files` maps ``print/<profile>.3mf`` to its bytes. Each file holds every
printed part of that profile in its BOM quantity of copies (spares included), laid out on
the bed of printed.yaml's ``printer:`` by :func:`pack`: a deterministic shelf packing inside
the bed less its margin, :data:`GAP_MM` between copies, each copy with its long side along
x when it fits so (else turned 90° about z). When the copies of a profile do not fit on one
bed they go to numbered plates, one file each: ``print/<profile>-1.3mf``,
``print/<profile>-2.3mf``, ...; a part that does not fit the bed at all is an error
(:class:`ThreeMFError`, naming the part and its size).

Every copy is its own 3MF object (its mesh in the part frame, mm; the build item's
transform turns and places it), named ``<part>-<k>``, and carries the profile's settings
twice, as each slicer reads per-object settings:

- PrusaSlicer: ``Metadata/Slic3r_PE_model.config``, ``<config><object id=".."
  instances_count="1">`` with ``<metadata type="object" key=".." value=".."/>`` and one
  ``<volume firstid="0" lastid="..">`` spanning the object's triangles; the model carries
  ``<metadata name="slic3rpe:Version3mf">1</metadata>`` so the build transforms are kept as
  instance transforms. Followed: PrusaSlicer ``src/libslic3r/Format/3mf.cpp``
  (``_3MF_Exporter::_add_model_config_file_to_archive``, ``_add_model_file_to_archive``, and
  the importer's ``_handle_start_config_*`` / ``_generate_volumes``).
- OrcaSlicer: ``Metadata/model_settings.config``, ``<config><object id="..">`` with
  ``<metadata key=".." value=".."/>`` (no type) and one ``<part id=".."
  subtype="normal_part">`` naming the object that holds the mesh (here the object itself).
  Followed: OrcaSlicer ``src/libslic3r/Format/bbs_3mf.cpp``
  (``_BBS_3MF_Exporter::_add_model_config_file_to_archive``, the importer's
  ``_handle_start_config_object`` / ``_handle_start_config_volume`` /
  ``_generate_volumes_new``). A file not written by Bambu Studio has its objects of several
  instances split into objects before their settings are applied, so each copy is its own
  object here.

The settings (:func:`prusa_settings`, :func:`orca_settings`): layer height, perimeters /
wall loops, top and bottom solid layers, infill density, and the line width of every wall
(the wall thickness of the FDM mass model is perimeters × line width); the minimum top and
bottom shell thicknesses are set to 0 so the slicer prints exactly the layers the mass
model counts.

The bytes are deterministic: fixed zip entry order and timestamps (1980-01-01), fixed
compression, coordinates written as the shortest text that gives back the STL's float32.
That is why the 3MF core model (3MF Core Specification: ``<model unit="millimeter">``,
``<resources>`` of ``<object>`` meshes, ``<build>`` items whose ``transform`` is the 4 × 3
matrix acting on row vectors) is written here with the standard library: trimesh's
``export_3MF`` gives every object and build item a random UUID and stamps the zip entries
with the current time, and lib3mf would bring a compiled dependency for a few lines of XML.
trimesh reads the files back (``trimesh.load(..., file_type="3mf")``, tests), and
PrusaSlicer 2.5 loads them with every per-object setting.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from typing import Mapping, Sequence
from xml.sax.saxutils import escape, quoteattr

import numpy as np
import trimesh

from pipeline.core.errors import PdwError
from pipeline.core.units import MM
from pipeline.design.bom import Printer, PrintSettings
from pipeline.design.build import Design
from pipeline.fabrication.printability import FIT_TOL_MM, mesh_from_stl

Vec3 = tuple[float, float, float]

THREEMF_DIR = "print"
GAP_MM = 4.0                       # between two copies on a plate
MODEL_FILE = "3D/3dmodel.model"
CONTENT_TYPES_FILE = "[Content_Types].xml"
RELS_FILE = "_rels/.rels"
PRUSA_CONFIG_FILE = "Metadata/Slic3r_PE_model.config"
ORCA_CONFIG_FILE = "Metadata/model_settings.config"
ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
ZIP_COMPRESSLEVEL = 6
CORE_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
SLIC3RPE_NS = "http://schemas.slic3r.org/3mf/2017/06"
MODEL_REL_TYPE = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"
IDENTITY_4X4 = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"
# The turn about z by +90°: (x, y, z) -> (-y, x, z).
TURN = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


class ThreeMFError(PdwError):
    """A part cannot be laid out on the printer's bed."""


@dataclass(frozen=True)
class Copy:
    """One copy of a part on a plate: the part frame is turned 90° about z when ``turned``,
    then moved by ``translation_mm``, so its bounding box starts at the plate position and
    at z = 0. ``index``: 1 … the part's quantity."""

    part: str
    index: int
    turned: bool
    translation_mm: Vec3

    @property
    def name(self) -> str:
        return f"{self.part}-{self.index}"

    @property
    def rotation(self) -> np.ndarray:
        """Rotation plate ← part, (3, 3)."""
        return TURN if self.turned else np.eye(3)


@dataclass(frozen=True)
class Plate:
    """The copies of one bed of one print profile; ``number`` 1-based."""

    profile: str
    number: int
    copies: tuple[Copy, ...]


# ----------------------------------------------------------------------------- settings
def _mm(x_m: float) -> str:
    return f"{round(x_m / MM, 6):g}"


def _percent(fraction: float) -> str:
    return f"{round(fraction * 100, 6):g}%"


def prusa_settings(ps: PrintSettings) -> list[tuple[str, str]]:
    """PrusaSlicer per-object settings (key, value) of a print profile, in file order."""
    w = _mm(ps.line_width_m)
    return [("layer_height", _mm(ps.layer_height_m)), ("perimeters", str(ps.perimeters)),
            ("top_solid_layers", str(ps.top_layers)),
            ("bottom_solid_layers", str(ps.bottom_layers)),
            ("top_solid_min_thickness", "0"), ("bottom_solid_min_thickness", "0"),
            ("fill_density", _percent(ps.infill_fraction)),
            ("extrusion_width", w), ("perimeter_extrusion_width", w),
            ("external_perimeter_extrusion_width", w)]


def orca_settings(ps: PrintSettings) -> list[tuple[str, str]]:
    """OrcaSlicer per-object settings (key, value) of a print profile, in file order."""
    w = _mm(ps.line_width_m)
    return [("layer_height", _mm(ps.layer_height_m)), ("wall_loops", str(ps.perimeters)),
            ("top_shell_layers", str(ps.top_layers)),
            ("bottom_shell_layers", str(ps.bottom_layers)),
            ("top_shell_thickness", "0"), ("bottom_shell_thickness", "0"),
            ("sparse_infill_density", _percent(ps.infill_fraction)),
            ("line_width", w), ("outer_wall_line_width", w), ("inner_wall_line_width", w)]


# ----------------------------------------------------------------------------- layout
def turned_bounds(bounds_mm: np.ndarray, turned: bool) -> np.ndarray:
    """The bounding box (2, 3) [mm] of a part with box ``bounds_mm`` after the turn."""
    b = np.asarray(bounds_mm, float)
    if not turned:
        return b
    (x0, y0, z0), (x1, y1, z1) = b
    return np.array([[-y1, x0, z0], [-y0, x1, z1]])


def orientation(name: str, bounds_mm: np.ndarray, printer: Printer) -> bool:
    """Whether part ``name`` goes on the bed turned: its long side along x when it fits so,
    else the way it fits. Raises :class:`ThreeMFError` when it fits neither way."""
    size = np.asarray(bounds_mm, float)[1] - np.asarray(bounds_mm, float)[0]
    ux, uy, uz = (u / MM for u in printer.usable_m)

    def fits(w: float, d: float) -> bool:
        return w <= ux + FIT_TOL_MM and d <= uy + FIT_TOL_MM and size[2] <= uz + FIT_TOL_MM

    straight, turned = fits(size[0], size[1]), fits(size[1], size[0])
    if not (straight or turned):
        raise ThreeMFError(
            f"part {name!r} ({size[0]:.1f} x {size[1]:.1f} x {size[2]:.1f} mm) does not fit the "
            f"bed of printer {printer.name!r}: {ux:g} x {uy:g} x {uz:g} mm inside its "
            f"{printer.margin_m / MM:g} mm margin, even turned 90 deg about z (printed.yaml: "
            "printer)")
    if straight and turned:
        return bool(size[1] > size[0])
    return bool(turned)


def pack(profile: str, parts: Mapping[str, tuple[np.ndarray, int]],
         printer: Printer) -> list[Plate]:
    """The plates of one profile: ``parts`` maps a part name to (bounding box (2, 3) [mm],
    copies). Shelf packing (module docstring): copies sorted by depth (y), then width, name
    and index; left to right along x, a new shelf when a row is full, a new plate when the
    bed is."""
    m = printer.margin_m / MM
    x_max, y_max = printer.bed_m[0] / MM - m, printer.bed_m[1] / MM - m
    items = []
    for name in sorted(parts):
        bounds, quantity = parts[name]
        turned = orientation(name, bounds, printer)
        b = turned_bounds(bounds, turned)
        w, d = b[1, 0] - b[0, 0], b[1, 1] - b[0, 1]
        items += [(-d, -w, name, k, turned, b) for k in range(1, quantity + 1)]
    items.sort(key=lambda it: it[:4])
    plates: list[list[Copy]] = []
    current: list[Copy] = []
    x = y = m
    shelf = 0.0
    for neg_d, neg_w, name, k, turned, b in items:
        w, d = -neg_w, -neg_d
        if current and x + w > x_max + FIT_TOL_MM:          # the row is full: a new shelf
            x, y = m, y + shelf + GAP_MM
            shelf = 0.0
        if current and y + d > y_max + FIT_TOL_MM:          # the bed is full: a new plate
            plates.append(current)
            current, x, y, shelf = [], m, m, 0.0
        t = (float(x - b[0, 0]) + 0.0, float(y - b[0, 1]) + 0.0, float(-b[0, 2]) + 0.0)
        current.append(Copy(part=name, index=k, turned=turned, translation_mm=t))
        x += w + GAP_MM
        shelf = max(shelf, d)
    if current:
        plates.append(current)
    return [Plate(profile=profile, number=i + 1,
                  copies=tuple(sorted(c, key=lambda c: (c.part, c.index))))
            for i, c in enumerate(plates)]


# ----------------------------------------------------------------------------- writing
def _num(v: float) -> str:
    """Shortest text of a transform entry (6 decimals at most, no "-0")."""
    text = f"{round(float(v), 6):.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def transform_text(copy: Copy) -> str:
    """The 3MF ``transform`` of ``copy``: the 4 × 3 matrix acting on row vectors, row by
    row (the rotation's columns, then the translation)."""
    r, t = copy.rotation, copy.translation_mm
    return " ".join(_num(v) for v in (*r[:, 0], *r[:, 1], *r[:, 2], *t))


def _coords(values: np.ndarray) -> list[str]:
    """Each coordinate as the shortest text that gives back its float32."""
    return [np.format_float_positional(np.float32(v), unique=True, trim="-") for v in values]


def mesh_xml(mesh: trimesh.Trimesh) -> str:
    """The ``<mesh>`` element of ``mesh`` (mm, part frame)."""
    c = _coords(np.asarray(mesh.vertices).reshape(-1))
    verts = "".join(f'<vertex x="{c[3 * i]}" y="{c[3 * i + 1]}" z="{c[3 * i + 2]}"/>'
                    for i in range(len(mesh.vertices)))
    tris = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c_}"/>'
                   for a, b, c_ in np.asarray(mesh.faces).tolist())
    return f"<mesh><vertices>{verts}</vertices><triangles>{tris}</triangles></mesh>"


def _model(plate: Plate, meshes: Mapping[str, trimesh.Trimesh], title: str) -> str:
    xml_of = {name: mesh_xml(meshes[name]) for name in sorted({c.part for c in plate.copies})}
    objects, items = [], []
    for i, c in enumerate(plate.copies, start=1):
        objects.append(f'  <object id="{i}" name={quoteattr(c.name)} type="model">'
                       f"{xml_of[c.part]}</object>\n")
        items.append(f'  <item objectid="{i}" transform="{transform_text(c)}" '
                     'printable="1"/>\n')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f'<model unit="millimeter" xml:lang="en-US" xmlns="{CORE_NS}" '
            f'xmlns:slic3rpe="{SLIC3RPE_NS}">\n'
            ' <metadata name="slic3rpe:Version3mf">1</metadata>\n'
            f' <metadata name="Title">{escape(title)}</metadata>\n'
            ' <metadata name="Application">pdw</metadata>\n'
            " <resources>\n" + "".join(objects) + " </resources>\n"
            " <build>\n" + "".join(items) + " </build>\n</model>\n")


def _prusa_config(plate: Plate, meshes: Mapping[str, trimesh.Trimesh],
                  ps: PrintSettings) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>\n<config>\n']
    settings = prusa_settings(ps)
    for i, c in enumerate(plate.copies, start=1):
        n = len(meshes[c.part].faces)
        out.append(f' <object id="{i}" instances_count="1">\n')
        out.append(f'  <metadata type="object" key="name" value={quoteattr(c.name)}/>\n')
        out += [f'  <metadata type="object" key="{k}" value={quoteattr(v)}/>\n'
                for k, v in settings]
        out.append(f'  <volume firstid="0" lastid="{n - 1}">\n'
                   f'   <metadata type="volume" key="name" value={quoteattr(c.name)}/>\n'
                   '   <metadata type="volume" key="volume_type" value="ModelPart"/>\n'
                   f'   <metadata type="volume" key="matrix" value="{IDENTITY_4X4}"/>\n'
                   '   <mesh edges_fixed="0" degenerate_facets="0" facets_removed="0" '
                   'facets_reversed="0" backwards_edges="0"/>\n'
                   "  </volume>\n </object>\n")
    out.append("</config>\n")
    return "".join(out)


def _orca_config(plate: Plate, ps: PrintSettings) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>\n<config>\n']
    settings = orca_settings(ps)
    for i, c in enumerate(plate.copies, start=1):
        out.append(f'  <object id="{i}">\n'
                   f'    <metadata key="name" value={quoteattr(c.name)}/>\n')
        out += [f'    <metadata key="{k}" value={quoteattr(v)}/>\n' for k, v in settings]
        out.append(f'    <part id="{i}" subtype="normal_part">\n'
                   f'      <metadata key="name" value={quoteattr(c.name)}/>\n'
                   f'      <metadata key="matrix" value="{IDENTITY_4X4}"/>\n'
                   '      <mesh_stat edges_fixed="0" degenerate_facets="0" facets_removed="0" '
                   'facets_reversed="0" backwards_edges="0"/>\n'
                   "    </part>\n  </object>\n")
    out.append("</config>\n")
    return "".join(out)


CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">\n'
    ' <Default Extension="rels" '
    'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>\n'
    ' <Default Extension="model" '
    'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>\n'
    "</Types>\n")
RELS = ('<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">\n'
        f' <Relationship Target="/{MODEL_FILE}" Id="rel0" Type="{MODEL_REL_TYPE}"/>\n'
        "</Relationships>\n")


def zip_bytes(entries: Sequence[tuple[str, str]]) -> bytes:
    """A zip of (name, text) entries in the given order, with fixed timestamps, attributes
    and compression (deterministic bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, text in entries:
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3
            info.external_attr = 0o644 << 16
            z.writestr(info, text.encode("utf-8"), compresslevel=ZIP_COMPRESSLEVEL)
    return buf.getvalue()


def threemf_bytes(plate: Plate, meshes: Mapping[str, trimesh.Trimesh], ps: PrintSettings,
                  title: str) -> bytes:
    """The 3MF of one plate: ``meshes`` by part name (mm, part frame), ``ps`` the profile's
    settings written for both slicers, ``title`` the model's title."""
    return zip_bytes([(CONTENT_TYPES_FILE, CONTENT_TYPES), (RELS_FILE, RELS),
                      (MODEL_FILE, _model(plate, meshes, title)),
                      (PRUSA_CONFIG_FILE, _prusa_config(plate, meshes, ps)),
                      (ORCA_CONFIG_FILE, _orca_config(plate, ps))])


# ----------------------------------------------------------------------------- the design
def profiles(design: Design) -> dict[str, list[str]]:
    """The printed parts of each print profile (profile name → sorted part names)."""
    out: dict[str, list[str]] = {}
    for name in sorted(design.parts):
        out.setdefault(design.bom.printed[name].print_profile, []).append(name)
    return dict(sorted(out.items()))


def plate_path(profile: str, number: int, plates: int) -> str:
    """``print/<profile>.3mf``, or ``print/<profile>-<number>.3mf`` of several plates (an
    inline profile ``<part>:inline`` gives ``<part>-inline``)."""
    base = profile.replace(":", "-")       # an inline profile is named "<part>:inline"
    stem = base if plates == 1 else f"{base}-{number}"
    return f"{THREEMF_DIR}/{stem}.3mf"


def plates(design: Design, meshes: Mapping[str, trimesh.Trimesh] | None = None
           ) -> dict[str, list[Plate]]:
    """The plates of every print profile of ``design`` (:func:`pack` on the BOM's printer)."""
    meshes = meshes if meshes is not None else design_meshes(design)
    bom = design.bom
    return {profile: pack(profile, {n: (meshes[n].bounds, bom.printed[n].quantity)
                                    for n in names}, bom.printer)
            for profile, names in profiles(design).items()}


def design_meshes(design: Design) -> dict[str, trimesh.Trimesh]:
    """Each printed part's mesh from its STL (mm, part frame)."""
    return {n: mesh_from_stl(b.stl) for n, b in sorted(design.parts.items())}


def threemf_files(design: Design) -> dict[str, bytes]:
    """The 3MF files of ``design``: relative path (``print/<profile>.3mf``, module
    docstring) → bytes. Raises :class:`ThreeMFError` when a part does not fit the bed."""
    meshes = design_meshes(design)
    bom = design.bom
    out: dict[str, bytes] = {}
    for profile, plate_list in plates(design, meshes).items():
        settings = bom.printed[plate_list[0].copies[0].part].print
        for plate in plate_list:
            path = plate_path(profile, plate.number, len(plate_list))
            title = profile if len(plate_list) == 1 else f"{profile} plate {plate.number}"
            out[path] = threemf_bytes(plate, meshes, settings, title)
    return out


__all__ = ["CONTENT_TYPES_FILE", "CORE_NS", "Copy", "GAP_MM", "MODEL_FILE", "ORCA_CONFIG_FILE",
           "PRUSA_CONFIG_FILE", "Plate", "RELS_FILE", "THREEMF_DIR", "ThreeMFError",
           "ZIP_DATE_TIME", "design_meshes", "mesh_xml", "orca_settings", "orientation", "pack",
           "plate_path", "plates", "profiles", "prusa_settings", "threemf_bytes", "threemf_files",
           "transform_text", "turned_bounds", "zip_bytes"]

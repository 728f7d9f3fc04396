"""The robot as data: a typed, frozen view of ``bom/*.yaml``.

``load_bom(bom_dir)`` reads ``materials.yaml``, ``bought.yaml``, ``printed.yaml``,
``assembly.yaml`` and ``targets.yaml`` and returns a :class:`Bom`, or raises
:class:`pipeline.core.errors.ValidationError` with one message per problem, each
``"<file>:<line>: <key path>: <what was found> (<what is allowed>)"``.

Modules: :mod:`~pipeline.design.bom.types` (the dataclasses; units and frames are said
there), one loader per file (:mod:`~pipeline.design.bom.materials`,
:mod:`~pipeline.design.bom.bought`, :mod:`~pipeline.design.bom.printed`,
:mod:`~pipeline.design.bom.assembly`, :mod:`~pipeline.design.bom.targets`), the checks
across files (:mod:`~pipeline.design.bom.checks`) and :mod:`~pipeline.design.bom.load`.
Every value is checked by :mod:`pipeline.core.validate`.

Units: the YAML files give lengths in mm (keys ``*_mm``), masses in g (``*_g``), moduli and
strengths in MPa (``*_mpa``), angles in degrees (``*_deg``); everything here is SI (m, kg,
Pa, rad), converted once at load.
"""

from pipeline.design.bom.assembly import rotation_from_axis, rotation_from_euler_deg
from pipeline.design.bom.bought import FROM_DENSITY
from pipeline.design.bom.load import BOM_FILES, load_bom
from pipeline.design.bom.types import (AXIS_ROTATION, DEFAULT_PRINTER, IDENTITY, SHANKS,
                                       Adjustable, Axis, BeltLoop, Bom, BoughtPart, BoxBore,
                                       BoxPrimitive, CylinderPrimitive, FitDeclaration,
                                       FootGeometry,
                                       InclineAxis, KneeStop, MassSource, Mat3, Material,
                                       ParameterTarget, PartKind, Placement, PointPrimitive,
                                       Primitive, PrimitiveKind, PrintedPart, Printer,
                                       PrintSettings, Segment, SegmentName, Targets,
                                       TubePrimitive, Vec3)

__all__ = [
    "AXIS_ROTATION", "Adjustable", "Axis", "BOM_FILES", "BeltLoop", "Bom", "BoughtPart",
    "BoxBore", "BoxPrimitive", "CylinderPrimitive", "DEFAULT_PRINTER", "FROM_DENSITY",
    "FitDeclaration", "FootGeometry", "IDENTITY", "InclineAxis", "KneeStop", "MassSource",
    "Mat3", "Material", "ParameterTarget", "PartKind", "Placement", "PointPrimitive",
    "Primitive", "PrimitiveKind", "PrintSettings", "PrintedPart", "Printer", "SHANKS",
    "Segment",
    "SegmentName", "Targets", "TubePrimitive", "Vec3", "load_bom", "rotation_from_axis",
    "rotation_from_euler_deg",
]

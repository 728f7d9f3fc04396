"""Geometry and validation helpers shared by the generators (mm; pure functions)."""

from __future__ import annotations

import math
from typing import Iterable

import manifold3d as m3d
import numpy as np

from pipeline.core.errors import GeometryError

from . import fits

Manifold = m3d.Manifold
CrossSection = m3d.CrossSection


# ---------------------------------------------------------------- validation
class ParameterError(GeometryError):
    """A generator parameter outside what its generator can build: ``generator`` (its
    name), ``param`` (the params field responsible), ``value`` and ``why`` (the rule).

    The BOM loader reports it at the part's parameter line in ``printed.yaml``.
    """

    def __init__(self, generator: str, param: str, value, why: str):
        super().__init__(f"part '{generator}': parameter {param} = {value!r}: {why}")
        self.generator, self.param, self.value, self.why = generator, param, value, why

    def __reduce__(self):  # picklable across worker processes with its fields
        return (type(self), (self.generator, self.param, self.value, self.why))


def fail(part: str, param: str, value, why: str) -> ParameterError:
    """A ParameterError naming the generator and the parameter responsible."""
    return ParameterError(part, param, value, why)


def require_positive(part: str, params, *names: str) -> None:
    """Raise GeometryError unless every named float field of ``params`` is > 0."""
    for n in names:
        v = getattr(params, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise fail(part, n, v, "must be a finite number > 0")


def require_nonneg(part: str, params, *names: str) -> None:
    for n in names:
        v = getattr(params, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise fail(part, n, v, "must be a finite number >= 0")


def require(cond: bool, part: str, param: str, value, why: str) -> None:
    if not cond:
        raise fail(part, param, value, why)


def require_segments(part: str, params) -> None:
    s = params.segments
    require(isinstance(s, int) and 8 <= s <= 8192, part, "segments", s, "must be an int in [8, 8192]")


# ---------------------------------------------------------------- primitives
def box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> Manifold:
    """Axis-aligned box [x0,x1]x[y0,y1]x[z0,z1], mm."""
    return Manifold.cube((x1 - x0, y1 - y0, z1 - z0)).translate((x0, y0, z0))


def _orient(solid_along_z: Manifold, axis: str) -> Manifold:
    if axis == "z":
        return solid_along_z
    if axis == "y":
        return solid_along_z.rotate((-90.0, 0.0, 0.0))  # +z -> +y
    if axis == "x":
        return solid_along_z.rotate((0.0, 90.0, 0.0))   # +z -> +x
    raise ValueError(axis)


def cylinder(diameter: float, length: float, axis: str, start, segments: int) -> Manifold:
    """Cylinder of ``diameter`` from point ``start`` going ``length`` along +axis ('x','y','z')."""
    c = Manifold.cylinder(length, 0.5 * diameter, 0.5 * diameter, segments)
    return _orient(c, axis).translate(tuple(float(v) for v in start))


def hex_prism(across_flats: float, length: float, axis: str, start) -> Manifold:
    """Hexagonal prism (nut trap) of ``across_flats`` from ``start`` going ``length`` along +axis."""
    c = Manifold.cylinder(length, across_flats / math.sqrt(3.0), across_flats / math.sqrt(3.0), 6)
    return _orient(c, axis).translate(tuple(float(v) for v in start))


def extrude_polygon(points_xy, height: float, z0: float = 0.0) -> Manifold:
    """Extrude a simple CCW polygon (shape (n, 2), mm) along z from z0 by height."""
    cs = CrossSection([np.asarray(points_xy, dtype=float)])
    return Manifold.extrude(cs, height).translate((0.0, 0.0, z0))


def arc_points(radius: float, a0: float, a1: float, segments: int) -> np.ndarray:
    """Points on a circle centred at the origin, angle measured from +y towards +x (rad).

    Returns shape (n, 2) from a0 to a1 inclusive; n - 1 = ceil(segments * |a1 - a0| / 2π).
    """
    n = max(2, int(math.ceil(segments * abs(a1 - a0) / (2.0 * math.pi)))) + 1
    a = np.linspace(a0, a1, n)
    return np.column_stack([radius * np.sin(a), radius * np.cos(a)])


def union_all(solids: Iterable[Manifold]) -> Manifold:
    solids = list(solids)
    if not solids:
        return Manifold()
    return Manifold.batch_boolean(solids, m3d.OpType.Add)


def subtract_all(base: Manifold, cutters: Iterable[Manifold]) -> Manifold:
    cutters = list(cutters)
    if not cutters:
        return base
    return base - union_all(cutters)


# ---------------------------------------------------------------- common features
def nut_trap_af(nominal_af: float) -> float:
    return nominal_af + fits.NUT_TRAP_CLEARANCE_MM


def nut_trap_t(nominal_t: float) -> float:
    return nominal_t + fits.NUT_TRAP_CLEARANCE_MM


def hub_screw_offsets(bolt_circle_mm: float) -> list[tuple[float, float]]:
    """(du, dv) offsets of the 4 hub screws on the bolt circle, at 45 deg to the part axes."""
    r = 0.5 * bolt_circle_mm
    d = r / math.sqrt(2.0)
    return [(d, d), (-d, d), (-d, -d), (d, -d)]

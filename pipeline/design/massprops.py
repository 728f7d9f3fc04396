"""Rigid-body mass properties (SI) of primitives, meshes and FDM-printed parts.

A :class:`MassProps` holds mass [kg], centre of mass [m] and the inertia tensor [kg m^2]
about the centre of mass, with axes parallel to the axes of the frame named in
``frame`` (a label such as ``"part:foot"`` or ``"segment:outer_shank"``). The tensor is
the standard one: ``I = ∫ (|r|^2 E - r r^T) dm``, so the off-diagonal entries are the
negated products of inertia.

Geometry enters in millimetres (the part generators' unit) and is converted to metres
once, here: ``*_mm`` arguments are millimetres, everything returned is SI.

FDM parts (:func:`fdm_props`) are modelled as a slicer prints them: perimeters
(``perimeters × line_width`` thick, measured horizontally in each layer) and top/bottom
skins (``top_layers``/``bottom_layers`` layers) at full density, the rest at the infill
fraction. The infill region is found layer by layer: slice the solid at mid-layer, offset
the section inwards by the wall thickness, and intersect with the offset sections of
the ``bottom_layers`` layers below and ``top_layers`` layers above (a point is infill only
when it is inside the perimeters of every layer within the skin distance). This is the
slicer's own rule and gives layer-quantised skins like the printed part. It is also much
faster than a 3-D erosion: on the 4.4 k-triangle inner knee-thigh piece it takes 0.85 s,
against 10.7 s for ``Manifold.minkowski_difference`` with an octahedron of radius t_w on
the part scaled by t_w/t_tb in z (which under-erodes along diagonals: 141.2 g against
143.5 g here); see ``benchmarks/bench_parts.py --compare-minkowski PART``.
Limits: the first layer is taken as thick as the others; there are no separate
"solid infill" thresholds, bridges or ironing; the mass is calibrated by scaling the
density when the part has been weighed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import manifold3d as m3d
import numpy as np
import trimesh

from pipeline.core.numbers import round_sig
from pipeline.core.units import MM
from pipeline.design.bom.types import PrintSettings


def _frozen_array(a, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.array(a, dtype=float).reshape(shape) if np.size(a) == math.prod(shape) else None
    if arr is None:
        raise ValueError(f"{name} must have shape {shape}, got {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class MassProps:
    """Mass properties of a rigid body.

    Parameters
    ----------
    mass_kg : float
        Mass [kg], >= 0.
    com_m : ndarray, shape (3,)
        Centre of mass [m] in ``frame``.
    inertia_com_kg_m2 : ndarray, shape (3, 3)
        Inertia tensor [kg m^2] about the centre of mass, axes of ``frame``.
    frame : str
        Name of the frame the quantities are expressed in.
    """

    mass_kg: float
    com_m: np.ndarray
    inertia_com_kg_m2: np.ndarray
    frame: str = "part"

    def __post_init__(self) -> None:
        m = float(self.mass_kg)
        if not (math.isfinite(m) and m >= 0):
            raise ValueError(f"mass_kg must be finite and >= 0, got {self.mass_kg!r}")
        object.__setattr__(self, "mass_kg", m)
        object.__setattr__(self, "com_m", _frozen_array(self.com_m, (3,), "com_m"))
        inertia = _frozen_array(self.inertia_com_kg_m2, (3, 3), "inertia_com_kg_m2")
        sym = 0.5 * (inertia + inertia.T)
        sym.setflags(write=False)
        object.__setattr__(self, "inertia_com_kg_m2", sym)

    # -- constructors -----------------------------------------------------------------
    @classmethod
    def zero(cls, frame: str = "part") -> "MassProps":
        """The empty body (identity of ``+``)."""
        return cls(0.0, np.zeros(3), np.zeros((3, 3)), frame)

    @classmethod
    def from_moments(cls, mass_kg: float, first_kg_m: np.ndarray, second_kg_m2: np.ndarray,
                     frame: str = "part") -> "MassProps":
        """From raw moments about the frame origin.

        Parameters
        ----------
        mass_kg : float
        first_kg_m : ndarray, shape (3,)
            ``∫ r dm``.
        second_kg_m2 : ndarray, shape (3, 3)
            ``∫ r r^T dm`` (second moment tensor, not the inertia tensor).
        """
        if mass_kg <= 0:
            raise ValueError(f"mass must be > 0 to define a centre of mass, got {mass_kg!r}")
        com = np.asarray(first_kg_m, float) / mass_kg
        s_com = np.asarray(second_kg_m2, float) - mass_kg * np.outer(com, com)
        return cls(mass_kg, com, np.trace(s_com) * np.eye(3) - s_com, frame)

    # -- raw moments (linear in the body, so sums and differences are exact) -------------
    def moments(self) -> tuple[float, np.ndarray, np.ndarray]:
        """``(m, ∫ r dm (3,), ∫ r r^T dm (3, 3))`` about the frame origin."""
        i = self.inertia_com_kg_m2
        s_com = 0.5 * np.trace(i) * np.eye(3) - i
        c = self.com_m
        return self.mass_kg, self.mass_kg * c, s_com + self.mass_kg * np.outer(c, c)

    # -- operations -------------------------------------------------------------------
    def about(self, point_m: Sequence[float] | np.ndarray) -> np.ndarray:
        """Inertia tensor (3, 3) [kg m^2] about ``point_m`` (3,), axes of ``frame``.

        Parallel-axis theorem: ``I_P = I_C + m (|d|^2 E - d d^T)``, ``d = com - P``.
        """
        d = self.com_m - np.asarray(point_m, float).reshape(3)
        return self.inertia_com_kg_m2 + self.mass_kg * (d @ d * np.eye(3) - np.outer(d, d))

    def transformed(self, rotation: np.ndarray, translation_m: Sequence[float] | np.ndarray,
                    frame: str | None = None) -> "MassProps":
        """The same body expressed in a new frame: ``r_new = R r + t``.

        ``rotation`` (3, 3) must be orthogonal (a reflection, det = -1, is allowed: a
        mirrored copy). The inertia transforms as ``R I R^T``.
        """
        r = np.asarray(rotation, float).reshape(3, 3)
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9):
            raise ValueError(f"rotation is not orthogonal:\n{r}")
        t = np.asarray(translation_m, float).reshape(3)
        return MassProps(self.mass_kg, r @ self.com_m + t, r @ self.inertia_com_kg_m2 @ r.T,
                         self.frame if frame is None else frame)

    def scaled(self, factor: float) -> "MassProps":
        """Same shape, density scaled by ``factor`` (mass and inertia scale, CoM stays)."""
        if not (math.isfinite(factor) and factor >= 0):
            raise ValueError(f"scale factor must be finite and >= 0, got {factor!r}")
        return MassProps(self.mass_kg * factor, self.com_m, self.inertia_com_kg_m2 * factor,
                         self.frame)

    def __add__(self, other: "MassProps") -> "MassProps":
        if not isinstance(other, MassProps):
            return NotImplemented
        if other.frame != self.frame:
            raise ValueError(f"cannot add mass properties in frame {self.frame!r} and "
                             f"{other.frame!r}; transform one first")
        if other.mass_kg == 0:
            return self
        if self.mass_kg == 0:
            return other
        m = self.mass_kg + other.mass_kg
        com = (self.mass_kg * self.com_m + other.mass_kg * other.com_m) / m
        return MassProps(m, com, self.about(com) + other.about(com), self.frame)

    def __radd__(self, other):
        if isinstance(other, (int, float)) and other == 0:  # sum() starts at 0
            return self
        return NotImplemented

    def __sub__(self, other: "MassProps") -> "MassProps":
        """Remove a sub-body (e.g. a hole, or the density missing from an infill)."""
        if not isinstance(other, MassProps):
            return NotImplemented
        if other.frame != self.frame:
            raise ValueError(f"frames differ: {self.frame!r} vs {other.frame!r}")
        m0, f0, s0 = self.moments()
        m1, f1, s1 = other.moments()
        if m0 - m1 <= 1e-12 * max(m0, 1e-300):
            raise ValueError(f"removing {m1} kg from a {m0} kg body leaves no mass")
        return MassProps.from_moments(m0 - m1, f0 - f1, s0 - s1, self.frame)

    def principal(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (3,) ascending [kg m^2] and axes (3, 3) (columns) about the CoM."""
        w, v = np.linalg.eigh(self.inertia_com_kg_m2)
        return w, v

    def isclose(self, other: "MassProps", rtol: float = 1e-9, atol: float = 1e-15) -> bool:
        scale = max(self.mass_kg, other.mass_kg, 1e-300)
        iscale = max(np.abs(self.inertia_com_kg_m2).max(), 1e-300)
        return (math.isclose(self.mass_kg, other.mass_kg, rel_tol=rtol, abs_tol=atol)
                and np.allclose(self.com_m, other.com_m, rtol=rtol, atol=atol + rtol * 1e-3)
                and np.allclose(self.inertia_com_kg_m2, other.inertia_com_kg_m2, rtol=rtol,
                                atol=atol + rtol * iscale)
                and scale > 0)

    def to_dict(self, sig: int = 9) -> dict:
        """JSON-ready dict, floats rounded to ``sig`` significant digits.

        Round-off noise (|CoM| < 1e-12 m, |I_ij| < 1e-12 max|I|) is written as 0.
        """
        com = np.where(np.abs(self.com_m) < 1e-12, 0.0, self.com_m)
        iscale = float(np.abs(self.inertia_com_kg_m2).max())
        inertia = np.where(np.abs(self.inertia_com_kg_m2) < 1e-12 * iscale, 0.0,
                           self.inertia_com_kg_m2)
        return {
            "frame": self.frame,
            "mass": {"value": round_sig(self.mass_kg, sig), "unit": "kg"},
            "com": {"value": [round_sig(x, sig) for x in com], "unit": "m"},
            "inertia_about_com": {
                "value": [[round_sig(x, sig) for x in row] for row in inertia],
                "unit": "kg*m^2",
                "axes": f"{self.frame} axes, tensor I = integral(|r|^2 E - r r^T) dm",
            },
        }


def total(items: Iterable[MassProps], frame: str) -> MassProps:
    """Sum of bodies all expressed in ``frame`` (the empty sum is the zero body)."""
    out = MassProps.zero(frame)
    for p in items:
        out = out + p
    return out


def round_vec(v, sig: int = 9, floor: float = 1e-12) -> list[float]:
    """A vector as a list, |x| < ``floor`` written as 0, the rest to ``sig`` digits."""
    return [0.0 if abs(float(x)) < floor else round_sig(x, sig) for x in np.ravel(v)]


# -- primitives (axis = local z, centred at the origin) ----------------------------------
def point_mass(mass_kg: float, frame: str = "part") -> MassProps:
    """A point mass at the origin."""
    return MassProps(mass_kg, np.zeros(3), np.zeros((3, 3)), frame)


def cylinder(mass_kg: float, diameter_m: float, length_m: float, frame: str = "part") -> MassProps:
    """Solid cylinder, axis z, centred: ``Izz = m r^2 / 2``, ``Ixx = m (3 r^2 + L^2) / 12``."""
    return tube(mass_kg, diameter_m, 0.0, length_m, frame)


def tube(mass_kg: float, outer_diameter_m: float, inner_diameter_m: float, length_m: float,
         frame: str = "part") -> MassProps:
    """Thick-walled tube (ring, collar, bearing), axis z, centred.

    ``Izz = m (ro^2 + ri^2) / 2``, ``Ixx = Iyy = m (3 (ro^2 + ri^2) + L^2) / 12``.
    """
    ro, ri, length = outer_diameter_m / 2, inner_diameter_m / 2, length_m
    if not (ro > 0 and 0 <= ri < ro and length >= 0):
        raise ValueError(f"bad tube: outer {outer_diameter_m} m, inner {inner_diameter_m} m, "
                         f"length {length_m} m")
    r2 = ro * ro + ri * ri
    ixx = mass_kg * (3 * r2 + length * length) / 12
    return MassProps(mass_kg, np.zeros(3), np.diag([ixx, ixx, mass_kg * r2 / 2]), frame)


def box(mass_kg: float, size_m: Sequence[float], frame: str = "part") -> MassProps:
    """Solid box of edge lengths ``size_m`` (3,) [m], centred: ``Ixx = m (b^2 + c^2) / 12``."""
    a, b, c = (float(s) for s in size_m)
    if min(a, b, c) < 0:
        raise ValueError(f"bad box size {size_m!r}")
    return MassProps(mass_kg, np.zeros(3),
                     np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass_kg / 12, frame)


# -- meshes -----------------------------------------------------------------------------
def manifold_arrays_mm(solid) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n, 3) mm, faces (k, 3) int)`` of a ``manifold3d.Manifold``."""
    mesh = solid.to_mesh64()  # double precision (to_mesh is float32)
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
    faces = np.asarray(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    return verts, faces


def mesh_props(vertices_mm: np.ndarray, faces: np.ndarray, density_kg_m3: float,
               frame: str = "part") -> MassProps:
    """Mass properties of a closed, outward-oriented triangle mesh (vertices in mm).

    Uses ``trimesh``'s exact polyhedral integrals on the mesh converted to metres.
    """
    if not density_kg_m3 > 0:
        raise ValueError(f"density must be > 0 kg/m^3, got {density_kg_m3!r}")
    tm = trimesh.Trimesh(vertices=np.asarray(vertices_mm, float) * MM,
                         faces=np.asarray(faces), process=False)
    mp = tm.mass_properties  # volume m^3, center_mass m, inertia about CoM (unit density)
    volume = float(mp["volume"])
    if not volume > 0:
        raise ValueError(f"mesh volume is {volume} m^3: not a closed, outward-oriented solid")
    tm.density = float(density_kg_m3)
    mp = tm.mass_properties
    return MassProps(float(mp["mass"]), np.asarray(mp["center_mass"]),
                     np.asarray(mp["inertia"]), frame)


def solid_props(solid, density_kg_m3: float, frame: str = "part") -> MassProps:
    """Mass properties of a ``manifold3d.Manifold`` in mm at uniform density."""
    v, f = manifold_arrays_mm(solid)
    return mesh_props(v, f, density_kg_m3, frame)


# -- FDM printed parts ------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FdmResult:
    """Mass properties of a printed part and the pieces they were made of.

    ``props`` is the printed part (calibrated when a weighed mass was given);
    ``solid`` the part at full density; ``shell`` the perimeters and skins alone (the part
    at 0 % infill); ``infill_volume_m3`` the volume printed at the infill fraction;
    ``correction`` weighed / predicted mass (1.0 when not weighed).
    """

    props: MassProps
    solid: MassProps
    shell: MassProps | None
    infill_volume_m3: float
    predicted_mass_kg: float
    correction: float = 1.0
    weighed_mass_kg: float | None = None
    layers: int = field(default=0)


def _polygon_moments(poly: np.ndarray) -> np.ndarray:
    """``[A, ∫x, ∫y, ∫x², ∫y², ∫xy]`` over a closed polygon (n, 2), signed by orientation."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    return np.array([
        c.sum() / 2,
        ((x + xn) * c).sum() / 6,
        ((y + yn) * c).sum() / 6,
        ((x * x + x * xn + xn * xn) * c).sum() / 12,
        ((y * y + y * yn + yn * yn) * c).sum() / 12,
        ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * c).sum() / 24,
    ])


def section_moments_m(section) -> np.ndarray:
    """Area moments (6,) of a ``CrossSection`` in mm, returned in metres (m², m³, m⁴)."""
    out = np.zeros(6)
    for poly in section.to_polygons():
        arr = np.asarray(poly, float)
        if len(arr) >= 3:
            out += _polygon_moments(arr * MM)
    return out


def slab_moments(area_m: np.ndarray, z_m: float, h_m: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Raw volume moments of a prism ``section × [z - h/2, z + h/2]`` (unit density).

    Returns ``(V, ∫r dV (3,), ∫r r^T dV (3, 3))`` in metres.
    """
    a, sx, sy, sxx, syy, sxy = area_m
    v = a * h_m
    first = np.array([sx * h_m, sy * h_m, a * h_m * z_m])
    szz = a * (h_m * z_m * z_m + h_m ** 3 / 12)
    sxz, syz = sx * h_m * z_m, sy * h_m * z_m
    second = np.array([[sxx * h_m, sxy * h_m, sxz], [sxy * h_m, syy * h_m, syz], [sxz, syz, szz]])
    return v, first, second


def _window_intersections(sections: list, below: int, above: int) -> list:
    """For each layer k, the intersection of ``sections[k - below .. k + above]``.

    Layers outside the list count as empty. Uses power-of-two windows (intersection is
    idempotent, so two overlapping windows cover any length) to keep the number of
    boolean operations ~log2(window) per layer.
    """
    n = len(sections)
    length = below + above + 1
    if length == 1:
        return list(sections)
    empty = m3d.CrossSection()
    levels = [list(sections)]  # levels[p][k] = ∩ sections[k .. k + 2^p - 1]
    p = 0
    while (1 << (p + 1)) <= length:
        prev, step = levels[-1], 1 << p
        levels.append([prev[k] ^ prev[k + step] if k + step < n else empty for k in range(n)])
        p += 1
    span = 1 << p
    out = []
    for k in range(n):
        lo, hi = k - below, k + above
        if lo < 0 or hi >= n:
            out.append(empty)
            continue
        a, b = levels[p][lo], levels[p][hi - span + 1]
        out.append(a if span == length else a ^ b)
    return out


def infill_region_moments(solid, settings: PrintSettings) -> tuple[float, np.ndarray, np.ndarray, int]:
    """Raw volume moments (metres, unit density) of the region printed as infill.

    ``solid`` is a ``manifold3d.Manifold`` in mm lying on the bed (print direction z; the
    bed is its lowest z). Returns ``(V, first (3,), second (3, 3), number_of_layers)``.
    """
    bb = solid.bounding_box()
    z0, z1 = bb[2], bb[5]
    h_mm = settings.layer_height_m / MM
    n = max(1, int(round((z1 - z0) / h_mm)))
    h_mm = (z1 - z0) / n  # whole layers over the part's height
    wall_mm = settings.wall_m / MM
    zs = [z0 + (k + 0.5) * h_mm for k in range(n)]
    inner = []
    for z in zs:
        sec = solid.slice(z)
        inner.append(sec.offset(-wall_mm, m3d.JoinType.Round) if wall_mm > 0 else sec)
    infill = _window_intersections(inner, settings.bottom_layers, settings.top_layers)
    v, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for z, sec in zip(zs, infill):
        if sec.is_empty():
            continue
        dv, df, ds = slab_moments(section_moments_m(sec), z * MM, h_mm * MM)
        v, first, second = v + dv, first + df, second + ds
    return v, first, second, n


def fdm_props(solid, density_kg_m3: float, settings: PrintSettings,
              weighed_mass_kg: float | None = None, frame: str = "part") -> FdmResult:
    """Mass properties of an FDM print of ``solid`` (mm, print direction z).

    ``props = solid·ρ − infill_region·ρ·(1 − infill)``; calibrated to ``weighed_mass_kg``
    by scaling the density when given (``correction`` = weighed / predicted).
    """
    solid_mp = solid_props(solid, density_kg_m3, frame)
    v, first, second, layers = infill_region_moments(solid, settings)
    solid_volume = solid_mp.mass_kg / density_kg_m3
    v = min(v, solid_volume)
    missing = density_kg_m3 * (1.0 - settings.infill_fraction)
    if v <= 0:
        shell: MassProps | None = solid_mp  # all perimeters and skins
    elif v < solid_volume * (1 - 1e-9):
        shell = solid_mp - MassProps.from_moments(v * density_kg_m3, first * density_kg_m3,
                                                  second * density_kg_m3, frame)
    else:
        shell = None  # no walls at all: the shell is empty
    if v > 0 and missing > 0:
        props = solid_mp - MassProps.from_moments(v * missing, first * missing, second * missing,
                                                  frame)
    else:
        props = solid_mp
    predicted = props.mass_kg
    correction = 1.0
    if weighed_mass_kg is not None:
        if not weighed_mass_kg > 0:
            raise ValueError(f"weighed mass must be > 0 kg, got {weighed_mass_kg!r}")
        correction = weighed_mass_kg / predicted
        props = props.scaled(correction)
    return FdmResult(props, solid_mp, shell, v, predicted, correction, weighed_mass_kg, layers)


__all__ = [
    "FdmResult", "MassProps", "box", "cylinder", "fdm_props", "infill_region_moments",
    "manifold_arrays_mm", "mesh_props", "point_mass", "round_vec", "solid_props", "total",
    "tube",
]

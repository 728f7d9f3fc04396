"""Linear-elastic static FEA of a printed part.

A closed triangle surface in millimetres (a ``trimesh.Trimesh`` or a ``manifold3d.Manifold``)
is tetrahedralised with TetGen, converted to metres, and solved for small-strain linear
elasticity with scikit-fem quadratic tetrahedra (``ElementVector(ElementTetP2())``):

- Dirichlet: every displacement DOF on a selected set of boundary facets is zero (clamped);
- load: a total force ``force_n`` (N, part frame) spread evenly over a selected set of
  boundary facets, i.e. a constant traction ``t = F / A_loaded`` (Pa);
- results: von Mises stress at the quadrature points (peak) and per element (quadrature
  mean), the robust peak = 99th percentile of the element means, the largest displacement
  magnitude, and strains (von Mises equivalent, largest principal) for TPU parts.

Facet selectors pick boundary facets: a bounding plane (``x=min``), a ball, a cylinder
(bores), a face with a normal, or a part region (``parts.regions.Region``).

Linearity in the load: the problem is linear (small strains, a clamp, a traction that is
the force divided by a fixed area), so the solution at a force ``s · d`` (``|d|`` = 1 N) is
``s`` times the solution at ``d``. Displacements, strains and stress tensors scale by ``s``;
so do every von Mises stress and equivalent strain (homogeneous of degree one), their
maxima and 99th percentiles (a percentile of ``s · x`` is ``s`` times that of ``x``), the
largest principal strain and the work-conjugate load displacement (``s > 0``). A
refinement study's relative change is a ratio of two such values: it does not depend on
``s``. :func:`analyse_cached` therefore solves and caches at unit load
(:meth:`LoadCase.unit`, key without the magnitude, :mod:`pipeline.strength.stresscache`) and
returns :meth:`FeaResult.scaled` by the magnitude; it equals :func:`analyse` at the full
load to round-off.

Units: mm only at the boundary (inputs named ``*_mm``); everything inside is SI.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Union

import numpy as np
import scipy.sparse.linalg as spl
import trimesh

from pipeline.core.axes import Axis
from pipeline.core.errors import GeometryError, PdwError, ValidationError
from pipeline.core.store import Store
from pipeline.core.units import MM
from pipeline.strength import stresscache



class FeaError(PdwError):
    """The mesher or the solver failed on an input that passed validation."""


# --------------------------------------------------------------------------- inputs


@dataclass(frozen=True)
class ElasticMaterial:
    """Isotropic linear-elastic material.

    Attributes
    ----------
    youngs_modulus_pa : float
        Young's modulus E, Pa (> 0).
    poisson : float
        Poisson's ratio ν, in (-1, 0.5).
    name : str
        Label only.
    """

    youngs_modulus_pa: float
    poisson: float
    name: str = ""

    def __post_init__(self):
        problems = []
        if not (math.isfinite(self.youngs_modulus_pa) and self.youngs_modulus_pa > 0):
            problems.append(f"material {self.name!r}: Young's modulus {self.youngs_modulus_pa!r} Pa"
                            " is not allowed (must be > 0)")
        if not (math.isfinite(self.poisson) and -1.0 < self.poisson < 0.5):
            problems.append(f"material {self.name!r}: Poisson's ratio {self.poisson!r} is not"
                            " allowed (must be in (-1, 0.5))")
        if problems:
            raise ValidationError(problems)

    def lame(self) -> tuple[float, float]:
        """Lamé parameters (λ, μ), Pa."""
        e, nu = self.youngs_modulus_pa, self.poisson
        return e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))


class Side(Enum):
    MIN = "min"
    MAX = "max"


@dataclass(frozen=True)
class PlaneSelector:
    """Boundary facets lying on the solid's bounding plane ``axis = min|max``.

    A facet is selected when all three of its vertices are within ``tolerance_mm`` of the
    plane (so a facet merely touching the plane is not).
    """

    axis: Axis
    side: Side
    tolerance_mm: float = 1e-3

    @staticmethod
    def parse(text: str, tolerance_mm: float = 1e-3) -> "PlaneSelector":
        """``"x=min"`` → ``PlaneSelector(Axis.X, Side.MIN)``; raises ValidationError."""
        try:
            a, s = (t.strip().lower() for t in text.split("="))
            return PlaneSelector(Axis(a), Side(s), tolerance_mm)
        except ValueError:
            raise ValidationError([f"plane {text!r} is not AXIS=min|max with AXIS in x, y, z"]) from None

    def label(self) -> str:
        return f"{self.axis.value}={self.side.value}"


@dataclass(frozen=True)
class BallSelector:
    """Boundary facets whose centroid is within ``radius_mm`` of ``centre_mm`` (mm, part frame)."""

    centre_mm: tuple[float, float, float]
    radius_mm: float

    def label(self) -> str:
        return f"ball{tuple(round(c, 3) for c in self.centre_mm)}r{self.radius_mm:g}"


@dataclass(frozen=True)
class CylinderSelector:
    """Boundary facets on a cylindrical surface (a bore or seat wall).

    Selected: facet centroid at radial distance within ``tolerance_mm`` of ``radius_mm`` from
    the line through ``centre_mm`` along ``axis``, and axial distance from ``centre_mm`` at
    most ``half_length_mm + tolerance_mm``. ``tolerance_mm`` must cover the polygonal
    approximation of the circle (chord sag) and any clearance modelled.
    """

    centre_mm: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius_mm: float
    half_length_mm: float
    tolerance_mm: float = 0.25

    def label(self) -> str:
        return f"cyl{tuple(round(c, 3) for c in self.centre_mm)}r{self.radius_mm:g}"


@dataclass(frozen=True)
class FaceSelector:
    """Boundary facets of a flat face: outward normal within ``max_angle_deg`` of ``normal``,
    centroid within ``tolerance_mm`` of the plane through ``centre_mm`` and within
    ``radius_mm`` of ``centre_mm``."""

    centre_mm: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius_mm: float
    tolerance_mm: float = 0.05
    max_angle_deg: float = 5.0

    def label(self) -> str:
        return f"face{tuple(round(c, 3) for c in self.centre_mm)}n{tuple(round(n, 3) for n in self.normal)}"


FacetSelector = Union[PlaneSelector, BallSelector, CylinderSelector, FaceSelector]


def selector_for_region(region: Any, tolerance_mm: float = 0.25) -> FacetSelector:
    """Facet selector of a ``parts.regions.Region`` (duck-typed: kind.value, centre_mm, axis,
    radius_mm, extent_mm).

    BORE/SEAT → the cylinder wall; FACE → a flat face (within ``extent_mm`` of the centre, or
    anywhere on its plane if None), or a cylinder when the region has a radius (an arc
    contact face); POINT → the facets within ``radius_mm`` (or ``tolerance_mm``) of it.
    """
    kind = getattr(region.kind, "value", region.kind)
    centre = tuple(float(c) for c in region.centre_mm)
    axis = tuple(float(a) for a in region.axis)
    if kind in ("bore", "seat"):
        if region.radius_mm is None or region.extent_mm is None:
            raise ValidationError([f"region {region.name!r}: a {kind} needs radius_mm and extent_mm"])
        return CylinderSelector(centre, axis, float(region.radius_mm), 0.5 * float(region.extent_mm),
                                tolerance_mm)
    if kind == "face":
        if region.radius_mm is not None:
            half = 0.5 * float(region.extent_mm) if region.extent_mm is not None else 1e9
            return CylinderSelector(centre, axis, float(region.radius_mm), half, tolerance_mm)
        r = float(region.extent_mm) if region.extent_mm is not None else 1e9
        return FaceSelector(centre, axis, r, tolerance_mm)
    if kind == "point":
        r = float(region.radius_mm) if region.radius_mm is not None else tolerance_mm
        return BallSelector(centre, r)
    raise ValidationError([f"region {getattr(region, 'name', '?')!r}: unknown kind {kind!r}"])


@dataclass(frozen=True)
class LoadCase:
    """A static load case: ``fixed`` facets clamped, ``force_n`` (N, part frame, shape (3,))
    spread evenly over the ``loaded`` facets."""

    fixed: FacetSelector
    loaded: FacetSelector
    force_n: tuple[float, float, float]

    def __post_init__(self):
        f = np.asarray(self.force_n, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            raise ValidationError([f"force {self.force_n!r} N must be three finite numbers"])
        if not np.any(f):
            raise ValidationError([f"force {self.force_n!r} N is zero: it has no direction"])

    @property
    def magnitude_n(self) -> float:
        """|force_n|, N."""
        return float(np.linalg.norm(np.asarray(self.force_n, dtype=float)))

    def unit(self) -> "LoadCase":
        """This case at unit load: the same regions, ``force_n / |force_n|`` (1 N total)."""
        m = self.magnitude_n
        return LoadCase(self.fixed, self.loaded, tuple(float(x) / m for x in self.force_n))


@dataclass(frozen=True)
class MeshOptions:
    """TetGen settings.

    Attributes
    ----------
    max_volume_mm3 : float | None
        Largest tetrahedron volume, mm³. None: ``solid volume / target_elements``.
    target_elements : int
        Used only when ``max_volume_mm3`` is None.
    min_ratio : float
        Largest radius–edge ratio (TetGen ``-q``).
    min_dihedral_deg : float
        Smallest dihedral angle, degrees (TetGen ``-q``).
    preserve_surface : bool
        TetGen ``-Y``: keep the input triangles as the mesh boundary (no surface Steiner
        points). 5–8× fewer elements on finely tessellated parts (screw holes, 64-gon
        bores), but the boundary is not refined with ``max_volume_mm3``, so surface stresses
        converge only as far as the input triangulation allows. Off by default.
    """

    max_volume_mm3: float | None = None
    target_elements: int = 3000
    min_ratio: float = 1.5
    min_dihedral_deg: float = 10.0
    preserve_surface: bool = False

    def __post_init__(self):
        if self.max_volume_mm3 is not None and not (self.max_volume_mm3 > 0):
            raise ValidationError([f"max volume {self.max_volume_mm3!r} mm³ must be > 0"])
        if self.target_elements < 1:
            raise ValidationError([f"target elements {self.target_elements!r} must be >= 1"])


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class FeaFields:
    """Per-element fields of one solution (not cached).

    Attributes
    ----------
    centroids_m : ndarray, shape (n_elements, 3)
        Element centroids, m, part frame.
    von_mises_mean_pa : ndarray, shape (n_elements,)
        Quadrature-weighted mean von Mises stress of each element, Pa.
    von_mises_max_pa : ndarray, shape (n_elements,)
        Largest quadrature-point von Mises stress of each element, Pa.
    von_mises_vertex_max_pa : ndarray, shape (n_elements,)
        Largest von Mises stress at the element's four vertices (the P2 stress field is
        linear in an element, so this is its maximum over the element), Pa.
    stress_mean_pa : ndarray, shape (n_elements, 3, 3)
        Quadrature-weighted mean Cauchy stress tensor of each element, Pa, part axes.
    volumes_m3 : ndarray, shape (n_elements,)
    nodes_m : ndarray, shape (n_nodes, 3)
        Mesh vertices, m.
    displacement_m : ndarray, shape (n_nodes, 3)
        Displacement at the mesh vertices, m.
    """

    centroids_m: np.ndarray
    von_mises_mean_pa: np.ndarray
    von_mises_max_pa: np.ndarray
    von_mises_vertex_max_pa: np.ndarray
    stress_mean_pa: np.ndarray
    volumes_m3: np.ndarray
    nodes_m: np.ndarray
    displacement_m: np.ndarray

    def scaled(self, factor: float) -> "FeaFields":
        """The fields of the load × ``factor`` (>= 0): stresses and displacements × factor."""
        s = check_scale(factor)
        return dataclasses.replace(
            self, von_mises_mean_pa=self.von_mises_mean_pa * s,
            von_mises_max_pa=self.von_mises_max_pa * s,
            von_mises_vertex_max_pa=self.von_mises_vertex_max_pa * s,
            stress_mean_pa=self.stress_mean_pa * s, displacement_m=self.displacement_m * s)


def check_scale(factor: float) -> float:
    """``factor`` as a float; ValidationError unless finite and >= 0 (a load scale)."""
    s = float(factor)
    if not (math.isfinite(s) and s >= 0):
        raise ValidationError([f"load scale {factor!r} is not allowed (must be finite, >= 0)"])
    return s


@dataclass(frozen=True)
class FeaResult:
    """Scalars of one FEA solution (SI). ``fields`` is None when read from the cache.

    Attributes
    ----------
    max_von_mises_pa : float
        Peak von Mises stress over all quadrature points, Pa (mesh-dependent at corners).
    p99_von_mises_pa : float
        Robust peak: 99th percentile of the element-mean von Mises stresses, Pa.
    p99_vertex_von_mises_pa : float
        99th percentile of the element maxima over their vertices, Pa: closer to a surface
        peak (what nodal-stress FEA reports) than the element means, still robust against a
        few singular corners.
    max_displacement_m : float
        Largest displacement magnitude over all P2 nodes (vertices and edge midpoints), m.
    load_displacement_m : float
        Work-conjugate displacement of the load, f·u / |F|, m: the traction-weighted mean
        displacement of the loaded facets along the force. Converges monotonically (from
        below, for nested meshes) since it is the compliance divided by |F|.
    max_equivalent_strain : float
        Peak von Mises equivalent strain sqrt(2/3 e':e') over quadrature points (-).
    max_principal_strain : float
        Peak largest principal strain over quadrature points (-).
    n_elements, n_nodes, n_dofs : int
    max_volume_mm3 : float
        TetGen volume bound used.
    fixed_area_m2, loaded_area_m2 : float
    volume_m3 : float
        Volume of the tetrahedral mesh.
    """

    max_von_mises_pa: float
    p99_von_mises_pa: float
    p99_vertex_von_mises_pa: float
    max_displacement_m: float
    load_displacement_m: float
    max_equivalent_strain: float
    max_principal_strain: float
    n_elements: int
    n_nodes: int
    n_dofs: int
    max_volume_mm3: float
    fixed_area_m2: float
    loaded_area_m2: float
    volume_m3: float
    fields: FeaFields | None = field(default=None, repr=False, compare=False)

    def summary(self) -> dict[str, float | int]:
        """The scalars as a plain dict (SI names), for JSON and the cache."""
        return {k: getattr(self, k) for k in SUMMARY_KEYS}

    @staticmethod
    def from_summary(d: dict) -> "FeaResult":
        return FeaResult(**{k: d[k] for k in SUMMARY_KEYS})

    def scaled(self, factor: float) -> "FeaResult":
        """This solution with the load × ``factor`` (>= 0), by linearity (module docstring):
        the :data:`LOAD_LINEAR_KEYS` (stresses, strains, displacements) × factor, the mesh
        and the areas unchanged; ``fields`` scaled too when present."""
        s = check_scale(factor)
        values = {k: getattr(self, k) * s for k in LOAD_LINEAR_KEYS}
        bad = [k for k, v in values.items() if not math.isfinite(v)]
        if bad:   # a load so large its stresses overflow: no result, never a NaN
            raise PdwError(f"FEA: the load x {factor:g} overflows {', '.join(bad)}")
        return dataclasses.replace(
            self, **values, fields=None if self.fields is None else self.fields.scaled(s))

    def report_mm_mpa(self) -> dict[str, float | int]:
        """Scalars in the CLI's units (MPa, mm); PdwError if one is not finite."""
        out = {
            "max_von_mises_mpa": self.max_von_mises_pa / 1e6,
            "p99_von_mises_mpa": self.p99_von_mises_pa / 1e6,
            "p99_vertex_von_mises_mpa": self.p99_vertex_von_mises_pa / 1e6,
            "max_displacement_mm": self.max_displacement_m / MM,
            "load_displacement_mm": self.load_displacement_m / MM,
            "max_equivalent_strain": self.max_equivalent_strain,
            "max_principal_strain": self.max_principal_strain,
            "n_elements": self.n_elements,
            "n_dofs": self.n_dofs,
            "max_volume_mm3": self.max_volume_mm3,
        }
        bad = [k for k, v in out.items() if not math.isfinite(v)]
        if bad:
            raise PdwError(f"FEA: the solution is not finite ({', '.join(bad)})")
        return out


SUMMARY_KEYS = ("max_von_mises_pa", "p99_von_mises_pa", "p99_vertex_von_mises_pa",
                "max_displacement_m", "load_displacement_m",
                "max_equivalent_strain", "max_principal_strain", "n_elements", "n_nodes",
                "n_dofs", "max_volume_mm3", "fixed_area_m2", "loaded_area_m2", "volume_m3")
# the results proportional to the load (the rest describe the mesh)
LOAD_LINEAR_KEYS = ("max_von_mises_pa", "p99_von_mises_pa", "p99_vertex_von_mises_pa",
                    "max_displacement_m", "load_displacement_m", "max_equivalent_strain",
                    "max_principal_strain")


class Measure(Enum):
    """Which result a refinement study watches."""

    P99_VON_MISES = "p99_von_mises_pa"
    P99_VERTEX_VON_MISES = "p99_vertex_von_mises_pa"
    MAX_VON_MISES = "max_von_mises_pa"
    MAX_DISPLACEMENT = "max_displacement_m"
    LOAD_DISPLACEMENT = "load_displacement_m"


@dataclass(frozen=True)
class Convergence:
    """A mesh-refinement study.

    Attributes
    ----------
    results : tuple[FeaResult, ...]
        Coarse to fine; maxvolume divided by ``1/factor`` each level.
    measure : Measure
    relative_change : float
        |m_last − m_previous| / |m_last| of the measure between the last two levels.
    tolerance : float
    converged : bool
        relative_change < tolerance.
    """

    results: tuple[FeaResult, ...]
    measure: Measure
    relative_change: float
    tolerance: float
    converged: bool

    @property
    def final(self) -> FeaResult:
        return self.results[-1]


# --------------------------------------------------------------------------- surface


def surface_mm(solid: Any) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) mm and triangles (m, 3) of a closed solid.

    Accepts a ``trimesh.Trimesh``, a ``manifold3d.Manifold`` or a ``(vertices, faces)`` pair.
    Raises GeometryError when the surface is empty, not watertight or of non-positive volume.
    """
    if hasattr(solid, "to_mesh") and hasattr(solid, "status"):  # manifold3d.Manifold
        status = solid.status()
        if getattr(status, "name", str(status)) != "NoError":
            raise GeometryError(f"solid is not a valid manifold (status {status})")
        mesh = solid.to_mesh()
        v = np.asarray(mesh.vert_properties, dtype=float)[:, :3]
        f = np.asarray(mesh.tri_verts, dtype=np.int64)
    elif hasattr(solid, "vertices") and hasattr(solid, "faces"):
        v = np.asarray(solid.vertices, dtype=float)
        f = np.asarray(solid.faces, dtype=np.int64)
    else:
        v, f = (np.asarray(a) for a in solid)
        v = v.astype(float)
        f = f.astype(np.int64)
    if v.size == 0 or f.size == 0:
        raise GeometryError("solid is empty (no vertices or no triangles)")
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise GeometryError(f"surface arrays have shapes {v.shape}, {f.shape}; need (n, 3), (m, 3)")
    if not np.all(np.isfinite(v)):
        raise GeometryError("surface has non-finite vertex coordinates")
    tm = trimesh.Trimesh(v, f, process=True)
    if not tm.is_watertight:
        raise GeometryError(f"surface is not watertight ({len(tm.faces)} triangles); FEA needs a"
                            " closed solid")
    if not tm.volume > 0:
        raise GeometryError(f"surface encloses volume {tm.volume:.6g} mm³ (inside out or empty)")
    return np.asarray(tm.vertices, dtype=float), np.asarray(tm.faces, dtype=np.int64)


def surface_volume_mm3(vertices_mm: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume (mm³) of a closed, outward-oriented triangle surface."""
    a, b, c = (vertices_mm[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


# --------------------------------------------------------------------------- meshing


def tetrahedralise(vertices_mm: np.ndarray, faces: np.ndarray, options: MeshOptions):
    """TetGen mesh of the closed surface, returned as a ``skfem.MeshTet`` in metres.

    Returns
    -------
    mesh : skfem.MeshTet
    max_volume_mm3 : float
        The volume bound used.
    """
    import tetgen
    from skfem import MeshTet

    max_vol = options.max_volume_mm3
    if max_vol is None:
        max_vol = surface_volume_mm3(vertices_mm, faces) / options.target_elements
    tg = tetgen.TetGen(np.ascontiguousarray(vertices_mm, dtype=np.float64),
                       np.ascontiguousarray(faces, dtype=np.int32))
    try:
        nodes, elems, *_ = tg.tetrahedralize(order=1, quality=True, minratio=options.min_ratio,
                                             mindihedral=options.min_dihedral_deg,
                                             maxvolume=max_vol, fixedvolume=True, quiet=True,
                                             nobisect=options.preserve_surface)
    except RuntimeError as e:  # TetGen reports self-intersections etc. this way
        raise FeaError(f"TetGen failed: {e}") from e
    nodes = np.asarray(nodes, dtype=float)
    elems = np.asarray(elems, dtype=np.int64)
    if elems.size == 0:
        raise FeaError("TetGen produced no tetrahedra")
    used, t = np.unique(elems, return_inverse=True)
    t = t.reshape(elems.shape)
    mesh = MeshTet(np.ascontiguousarray(nodes[used].T * MM),
                   np.ascontiguousarray(t.T.astype(np.int32)))
    return mesh, float(max_vol)


# --------------------------------------------------------------------------- facets


def _boundary_geometry(mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Boundary facets of ``mesh``: indices (k,), vertex coords (k, 3, 3) m, centroids (k, 3) m,
    outward unit normals (k, 3)."""
    bf = mesh.boundary_facets()
    xyz = mesh.p[:, mesh.facets[:, bf]].transpose(2, 1, 0)  # (k, 3 vertices, 3 coords)
    centroid = xyz.mean(axis=1)
    n = np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    # orient outward: away from the centroid of the owning tetrahedron
    owner = mesh.f2t[0, bf]
    tc = mesh.p[:, mesh.t[:, owner]].mean(axis=1).T
    flip = np.einsum("ij,ij->i", n, centroid - tc) < 0
    n[flip] *= -1
    return bf, xyz, centroid, n


def facet_areas_m2(xyz: np.ndarray) -> np.ndarray:
    """Areas (k,) of triangles with vertex coordinates ``xyz`` (k, 3, 3), m²."""
    return 0.5 * np.linalg.norm(np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 0]), axis=1)


def select_facets(mesh, selector: FacetSelector) -> np.ndarray:
    """Indices of the boundary facets of ``mesh`` (metres) picked by ``selector`` (mm)."""
    bf, xyz, cen, nrm = _boundary_geometry(mesh)
    if isinstance(selector, PlaneSelector):
        k = selector.axis.index
        coord = mesh.p[k]
        level = coord.min() if selector.side is Side.MIN else coord.max()
        mask = np.all(np.abs(xyz[:, :, k] - level) <= selector.tolerance_mm * MM, axis=1)
    elif isinstance(selector, BallSelector):
        c = np.asarray(selector.centre_mm, dtype=float) * MM
        mask = np.linalg.norm(cen - c, axis=1) <= selector.radius_mm * MM
    elif isinstance(selector, CylinderSelector):
        c = np.asarray(selector.centre_mm, dtype=float) * MM
        a = np.asarray(selector.axis, dtype=float)
        a = a / np.linalg.norm(a)
        d = cen - c
        axial = d @ a
        radial = np.linalg.norm(d - np.outer(axial, a), axis=1)
        tol = selector.tolerance_mm * MM
        mask = ((np.abs(radial - selector.radius_mm * MM) <= tol)
                & (np.abs(axial) <= selector.half_length_mm * MM + tol))
    elif isinstance(selector, FaceSelector):
        c = np.asarray(selector.centre_mm, dtype=float) * MM
        a = np.asarray(selector.normal, dtype=float)
        a = a / np.linalg.norm(a)
        d = cen - c
        mask = ((nrm @ a >= math.cos(math.radians(selector.max_angle_deg)))
                & (np.abs(d @ a) <= selector.tolerance_mm * MM)
                & (np.linalg.norm(d, axis=1) <= selector.radius_mm * MM))
    else:
        raise ValidationError([f"unknown facet selector {selector!r}"])
    return bf[mask]


def _selected_area(mesh, facets: np.ndarray) -> float:
    xyz = mesh.p[:, mesh.facets[:, facets]].transpose(2, 1, 0)
    return float(facet_areas_m2(xyz).sum())


# --------------------------------------------------------------------------- solve


def von_mises_from_stress(s: np.ndarray) -> np.ndarray:
    """von Mises stress of stress tensors ``s`` of shape (3, 3, ...) (same unit as s)."""
    return np.sqrt(0.5 * ((s[0, 0] - s[1, 1]) ** 2 + (s[1, 1] - s[2, 2]) ** 2
                          + (s[2, 2] - s[0, 0]) ** 2)
                   + 3.0 * (s[0, 1] ** 2 + s[1, 2] ** 2 + s[0, 2] ** 2))


def equivalent_strain(e: np.ndarray) -> np.ndarray:
    """von Mises equivalent strain sqrt(2/3 e':e') of strain tensors (3, 3, ...)."""
    tr = (e[0, 0] + e[1, 1] + e[2, 2]) / 3.0
    dev = e - tr * np.eye(3).reshape(3, 3, *([1] * (e.ndim - 2)))
    return np.sqrt(2.0 / 3.0 * np.einsum("ij...,ij...->...", dev, dev))


def robust_peak(element_values: np.ndarray, percentile: float = 99.0) -> float:
    """The ``percentile``-th percentile of per-element values (the robust peak)."""
    return float(np.percentile(element_values, percentile))


def _component_of_dofs(basis) -> np.ndarray:
    comp = np.full(basis.N, -1, dtype=np.int64)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        if basis.edge_dofs.size:
            comp[basis.edge_dofs[c]] = c
    return comp


def _spd_solve(A, b) -> np.ndarray:
    lu = spl.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    return lu.solve(b)


def solve_mesh(mesh, material: ElasticMaterial, case: LoadCase,
               max_volume_mm3: float = float("nan")) -> FeaResult:
    """Solve one load case on a tetrahedral mesh in metres (quadratic elements)."""
    from skfem import Basis, ElementTetP2, ElementVector, FacetBasis, LinearForm, asm, condense
    from skfem.helpers import sym_grad
    from skfem.models.elasticity import linear_elasticity

    fixed = select_facets(mesh, case.fixed)
    loaded = select_facets(mesh, case.loaded)
    if fixed.size == 0:
        raise GeometryError(f"no boundary facets on the fixed set {_label(case.fixed)}")
    if loaded.size == 0:
        raise GeometryError(f"no boundary facets on the loaded set {_label(case.loaded)}")
    if np.intersect1d(fixed, loaded).size == loaded.size:
        raise GeometryError("the loaded facets are all fixed: the load would do nothing")
    fixed_area = _selected_area(mesh, fixed)
    loaded_area = _selected_area(mesh, loaded)

    lam, mu = material.lame()
    elem = ElementVector(ElementTetP2())
    basis = Basis(mesh, elem, intorder=2)
    K = asm(linear_elasticity(lam, mu), basis)

    traction = np.asarray(case.force_n, dtype=float) / loaded_area  # Pa

    @LinearForm
    def load(v, w):
        return traction[0] * v[0] + traction[1] * v[1] + traction[2] * v[2]

    f = asm(load, FacetBasis(mesh, elem, facets=loaded, intorder=2))
    D = basis.get_dofs(fixed).all()
    A, b, x, interior = condense(K, f, D=D)
    u = np.zeros(basis.N)
    u[interior] = _spd_solve(A, b)
    if not np.all(np.isfinite(u)):
        raise FeaError("solver returned non-finite displacements (is the part held at all?)")

    strain = sym_grad(basis.interpolate(u))  # (3, 3, nel, nqp)
    stress = 2 * mu * strain + lam * np.einsum("ii...->...", strain) * np.eye(3)[:, :, None, None]
    vm = von_mises_from_stress(stress)  # (nel, nqp)
    dx = basis.dx  # (nel, nqp) quadrature weights × |J|
    vol = dx.sum(axis=1)
    vm_mean = (vm * dx).sum(axis=1) / vol
    stress_mean = np.einsum("ijeq,eq->eij", stress, dx) / vol[:, None, None]
    vbasis = Basis(mesh, elem, quadrature=(np.array([[0., 1., 0., 0.], [0., 0., 1., 0.],
                                                     [0., 0., 0., 1.]]), np.full(4, 1 / 24)))
    vstrain = sym_grad(vbasis.interpolate(u))  # (3, 3, nel, 4 vertices)
    vstress = 2 * mu * vstrain + lam * np.einsum("ii...->...", vstrain) * np.eye(3)[:, :, None, None]
    vm_vertex = von_mises_from_stress(vstress).max(axis=1)
    eq = equivalent_strain(strain)
    principal = np.linalg.eigvalsh(np.moveaxis(strain, (0, 1), (-2, -1)))[..., -1]

    comp = _component_of_dofs(basis)
    nodal = np.column_stack([u[basis.nodal_dofs[c]] for c in range(3)])
    mags = [np.linalg.norm(nodal, axis=1)]
    if basis.edge_dofs.size:
        mags.append(np.linalg.norm(np.column_stack([u[basis.edge_dofs[c]] for c in range(3)]), axis=1))
    assert (comp >= 0).all()

    fields = FeaFields(
        centroids_m=mesh.p[:, mesh.t].mean(axis=1).T,
        von_mises_mean_pa=vm_mean,
        von_mises_max_pa=vm.max(axis=1),
        von_mises_vertex_max_pa=vm_vertex,
        stress_mean_pa=stress_mean,
        volumes_m3=vol,
        nodes_m=mesh.p.T.copy(),
        displacement_m=nodal,
    )
    return FeaResult(
        max_von_mises_pa=float(vm.max()),
        p99_von_mises_pa=robust_peak(vm_mean),
        p99_vertex_von_mises_pa=robust_peak(vm_vertex),
        max_displacement_m=float(max(m.max() for m in mags)),
        load_displacement_m=float(f @ u) / float(np.linalg.norm(case.force_n)),
        max_equivalent_strain=float(eq.max()),
        max_principal_strain=float(principal.max()),
        n_elements=int(mesh.t.shape[1]),
        n_nodes=int(mesh.p.shape[1]),
        n_dofs=int(basis.N),
        max_volume_mm3=float(max_volume_mm3),
        fixed_area_m2=fixed_area,
        loaded_area_m2=loaded_area,
        volume_m3=float(vol.sum()),
        fields=fields,
    )


def _label(sel: FacetSelector) -> str:
    return sel.label() if hasattr(sel, "label") else repr(sel)


def analyse(solid: Any, material: ElasticMaterial, case: LoadCase,
            options: MeshOptions = MeshOptions()) -> FeaResult:
    """Mesh ``solid`` (mm) and solve ``case``. See the module docstring."""
    v, f = surface_mm(solid)
    mesh, max_vol = tetrahedralise(v, f, options)
    return solve_mesh(mesh, material, case, max_vol)


def solve_unit_cached(vertices_mm: np.ndarray, faces: np.ndarray, material: ElasticMaterial,
                      case: LoadCase, options: MeshOptions, store: Store,
                      keep_fields: bool = False) -> tuple[FeaResult, dict | None]:
    """The solution of ``case.unit()`` (1 N total along the case's force) on the surface
    ``vertices_mm`` (mm), ``faces``: from ``store`` when there, else meshed, solved and put
    there (key: :func:`pipeline.strength.stresscache.key_for`, which does not see the
    magnitude).

    Returns
    -------
    result : FeaResult
        At unit load; ``fields`` is None when read from the store.
    plot_fields : dict or None
        With ``keep_fields``: the finest-mesh arrays the plots need, at unit load
        (:data:`pipeline.strength.stresscache.FIELD_NAMES`: element centroids, m, part frame;
        element vertex-maximum von Mises stress, Pa per N), cached beside the scalars.
    """
    unit = case.unit()
    key = stresscache.key_for(vertices_mm, faces, material, unit, options)
    hit = stresscache.get(store, key)
    fields = stresscache.get_fields(store, key) if keep_fields else None
    if hit is not None and (fields is not None or not keep_fields):
        return FeaResult.from_summary(hit), fields
    mesh, max_vol = tetrahedralise(vertices_mm, faces, options)
    result = solve_mesh(mesh, material, unit, max_vol)
    stresscache.put(store, key, result.summary())
    if keep_fields:
        fields = {"centroids_m": result.fields.centroids_m,
                  "von_mises_pa": result.fields.von_mises_vertex_max_pa}
        stresscache.put_fields(store, key, fields)
    return result, fields


def is_unit_cached(vertices_mm: np.ndarray, faces: np.ndarray, material: ElasticMaterial,
                   case: LoadCase, options: MeshOptions, store: Store,
                   keep_fields: bool = False) -> bool:
    """Whether :func:`solve_unit_cached` would find its entry (and fields) in ``store``."""
    key = stresscache.key_for(vertices_mm, faces, material, case.unit(), options)
    return stresscache.has(store, key, keep_fields)


def analyse_cached(solid: Any, material: ElasticMaterial, case: LoadCase,
                   options: MeshOptions = MeshOptions(), use_cache: bool = True) -> FeaResult:
    """``analyse`` through the unit-load cache: the unit-load solution
    (:func:`solve_unit_cached`, store ``$PDW_CACHE_DIR/stress`` or none without
    ``use_cache``) scaled by ``case.magnitude_n``. Equal to ``analyse`` to round-off (module
    docstring); a result read from the cache has ``fields = None``."""
    v, f = surface_mm(solid)
    store = stresscache.store(use_cache)
    unit, _ = solve_unit_cached(v, f, material, case, options, store)
    return unit.scaled(case.magnitude_n)


def relative_change(previous: float, last: float) -> float:
    """|last − previous| / |last| (0 when both are 0, inf when only ``last`` is 0)."""
    if last != 0:
        return abs(last - previous) / abs(last)
    return 0.0 if previous == 0 else math.inf


def refine(solid: Any, material: ElasticMaterial, case: LoadCase,
           options: MeshOptions = MeshOptions(), measure: Measure = Measure.P99_VON_MISES,
           tolerance: float = 0.05, levels: int = 3, factor: float = 0.5,
           use_cache: bool = True) -> Convergence:
    """Mesh-refinement study: solve with maxvolume V, V·factor, V·factor², … (``levels``
    solutions) and report whether ``measure`` changed by less than ``tolerance`` (relative)
    between the last two.

    Stress peaks at re-entrant corners and at the edges of the clamp are singular and never
    converge; the robust measure (P99) or the displacement are the ones to watch. Every
    measure is proportional to the load, so the relative change and the verdict do not
    depend on its magnitude (the solutions come from the unit-load cache).
    """
    if levels < 2:
        raise ValidationError([f"a refinement study needs >= 2 levels, got {levels}"])
    if not (0 < factor < 1):
        raise ValidationError([f"refinement factor {factor!r} must be in (0, 1)"])
    v, f = surface_mm(solid)
    v0 = options.max_volume_mm3
    if v0 is None:
        v0 = surface_volume_mm3(v, f) / options.target_elements
    results = []
    for level in range(levels):
        opts = dataclasses.replace(options, max_volume_mm3=v0 * factor ** level)
        results.append(analyse_cached((v, f), material, case, opts, use_cache=use_cache))
    change = relative_change(getattr(results[-2], measure.value),
                             getattr(results[-1], measure.value))
    return Convergence(tuple(results), measure, float(change), tolerance, bool(change < tolerance))

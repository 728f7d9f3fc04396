"""MuJoCo (MJCF) export of the built walker: bodies, joints, feet, mass properties.

Model (every choice ours; see also :mod:`pipeline.sim3d.ramps`)
----------------------------------------------------------
* World frame: X forward (walking direction, horizontal), Z up, Y the robot's left;
  gravity (0, 0, −g). Ground: a tilted plane (constant slope) or a chain of boxes (ramp).
* Bodies = pipeline segments, body frame = segment frame (origin on the proximal joint
  axis, x forward, y distal, z = x × y = left = world Y at zero angles):
  ``hip`` (root), ``outer_thigh`` (both outer thighs and the CF rod: one body),
  ``outer_shank_left`` / ``outer_shank_right`` (each outer shank + foot; the OUTER_SHANK
  segment split by the side of each placed part, parts on z = 0 halved),
  ``inner_thigh``, ``inner_shank`` (inner shanks + both feet).
* Inertia: each body's ``inertial`` has the pipeline's mass, CoM (body frame) and full
  inertia tensor about the CoM (body axes) as ``fullinertia``; ``inertiafromgeom="false"``,
  so geoms carry no mass.
* Planar constraint: the hip has slide X, slide Z and a pitch hinge (like the thesis's
  Adams model presumably); thighs hinge on the hip, shanks on their thigh, all about the
  lateral axis. Hinge axis = segment −z, so a positive joint angle moves the distal end
  forward: a thigh's angle from the downward vertical is ``hip_pitch + thigh joint``, the
  knee joint is the planar knee angle (> 0 hyperextension), as in
  :mod:`pipeline.dynamics.kneed`.
* Outer shank belt coupling: joint equality ``outer_knee_right = outer_knee_left``.
* Knee stops: not MuJoCo limits (a soft limit's force depends on the effective inertia, so
  it cannot be a fixed k, d). They are the planar model's one-sided spring–damper,
  τ = min(0, −k δ − d δ̇), δ = knee − knee_stop, applied as a joint torque by the
  simulator each time step (:func:`pipeline.sim3d.ramps.knee_stop_torque`); the values are stored
  in the file as ``custom/numeric`` (``knee_stop_<joint>`` = [k, d, stop]). The planar
  (PAIR) k, d of the outer pair are shared equally by its two physical stops.
* Feet: collision geom = a sphere of the foot radius R centred on the foot circle centre
  (R sin ε, L_B − R cos ε) at each physical foot's lateral position. Under the planar
  constraint its contact with the ground is exactly the circular foot profile; the printed
  arc's ends are not geometry: a contact beyond the arc is reported as a fall by the
  simulator (as in the planar model). The foot spheres are the only collision geoms.
* Visuals: each body's mesh of its placed parts (:mod:`pipeline.sim3d.meshes`), a binary
  STL in mm, ``mjcf/<body>.stl`` next to ``walker.xml``, loaded with
  ``scale="0.001 0.001 0.001"``; geom group 1, contype 0, conaffinity 0, no mass (the
  inertias are the ``inertial`` elements). The XML the simulator builds has no visuals.
* Contact: condim 3, friction 1.0, solref (0.002, 1) (near-rigid, near no-slip); only feet
  collide with the ground (feet never collide with each other).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from pipeline.core.outputs import OutputSet
from pipeline.core.errors import PdwError
from pipeline.design.bom import Bom, SegmentName
from pipeline.design.build import Design
from pipeline.design.massprops import MassProps, total
from pipeline.design.segments import SegmentProps, bought_props, place
from pipeline.sim3d.meshes import MESH_SCALE, body_meshes, file_names

MJCF_FILE = "walker.xml"
MESH_DIR = "urdf/meshes"   # the URDF's meshes: one set of visual meshes for both models
TIMESTEP_S = 0.0005
FRICTION = 1.0
CONTACT_SOLREF = (0.002, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.0005)
HINGE_AXIS = (0.0, 0.0, -1.0)  # segment −z: positive angle = distal end forward
# segment frame → world at zero angles: x→X, y→−Z, z→Y (rotation −90° about X)
SEGMENT_QUAT = (math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0)


@dataclass(frozen=True)
class Foot:
    """A collision foot: sphere radius [m], centre in its body frame [m], half-angle of the
    printed arc [rad] (contact allowed on [−arc, +arc] about the foot axis, forward
    positive; the foot part's ``arc_half_angle_rad``, else ε)."""

    name: str
    radius_m: float
    centre_m: tuple[float, float, float]
    arc_half_rad: float


@dataclass(frozen=True)
class Body:
    """One MuJoCo body: name, parent, origin in the parent frame [m], joint name, mass
    properties in its own (segment) frame, feet."""

    name: str
    parent: str | None
    pos_m: tuple[float, float, float]
    joint: str | None
    props: MassProps
    feet: tuple[Foot, ...] = ()
    length_m: float | None = None


@dataclass(frozen=True)
class KneeStopSpec:
    """One knee joint's stop: stiffness [N m/rad], damping [N m s/rad], stop angle [rad]."""

    joint: str
    k: float
    d: float
    stop_rad: float


@dataclass(frozen=True, eq=False)
class WalkerSpec:
    """Everything the MJCF needs: bodies (tree order), knee stops, g, leg lengths."""

    bodies: tuple[Body, ...]
    knee_stops: tuple[KneeStopSpec, ...]
    g: float
    total_mass_kg: float

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)


# -- mass properties per body ---------------------------------------------------------------
def _part_props(bom: Bom, printed: Mapping[str, MassProps]) -> dict[str, MassProps]:
    props = {n: bought_props(p) for n, p in bom.bought.items()}
    props.update(printed)
    return props


def split_by_side(bom: Bom, segment: SegmentName, part_props: Mapping[str, MassProps]
                  ) -> tuple[MassProps, MassProps]:
    """(left z > 0, right z < 0) halves of a segment: each placed pose goes to the side of
    its CoM; a pose with CoM on z = 0 is split in half. The two sum to the segment exactly."""
    frame = f"segment:{segment.value}"
    left, right = [], []
    for pl in bom.segments[segment].placements:
        for p, r, mirrored in pl.poses():
            mp = place(part_props[pl.part], r, p, mirrored, pl.quantity, frame)
            z = float(mp.com_m[2])
            if abs(z) < 1e-9:
                left.append(mp.scaled(0.5))
                right.append(mp.scaled(0.5))
            else:
                (left if z > 0 else right).append(mp)
    return total(left, frame), total(right, frame)


def walker_spec(bom: Bom, segments: Mapping[SegmentName, SegmentProps],
                printed: Mapping[str, MassProps], g: float = 9.81) -> WalkerSpec:
    """The bodies of the MJCF from a composed BOM (``printed``: one unit of each printed
    part, part frame, as ``pipeline.design.build.compute`` gives them)."""
    missing = [n.value for n in SegmentName if n not in segments]
    if missing:
        raise PdwError(f"MJCF export needs every segment; missing: {', '.join(missing)}")
    S = SegmentName
    L_U_out = float(segments[S.OUTER_THIGH].length_m)
    L_U_in = float(segments[S.INNER_THIGH].length_m)

    def feet(seg: SegmentName, prefix: str, sides: Sequence[float]) -> tuple[Foot, ...]:
        f = bom.segments[seg].foot
        cx, cy, _ = f.centre_m(float(segments[seg].length_m))
        return tuple(Foot(f"{prefix}_foot{'' if len(sides) == 1 else '_' + str(i)}",
                          f.radius_m, (cx, cy, z),
                          f.arc_half_rad if f.arc_half_rad is not None else f.eps_rad)
                     for i, z in enumerate(sides))

    out_lat = bom.segments[S.OUTER_SHANK].lateral_m or (0.13, -0.13)
    in_lat = bom.segments[S.INNER_SHANK].lateral_m or (0.0,)
    left, right = split_by_side(bom, S.OUTER_SHANK, _part_props(bom, printed))
    zl = max(out_lat)
    zr = min(out_lat)
    L_B_out = float(segments[S.OUTER_SHANK].length_m)
    bodies = (
        Body("hip", None, (0.0, 0.0, 0.0), None, segments[S.HIP].props),
        Body("outer_thigh", "hip", (0.0, 0.0, 0.0), "outer_hip", segments[S.OUTER_THIGH].props,
             length_m=L_U_out),
        Body("outer_shank_left", "outer_thigh", (0.0, L_U_out, 0.0), "outer_knee_left", left,
             feet(S.OUTER_SHANK, "outer_left", (zl,)), L_B_out),
        Body("outer_shank_right", "outer_thigh", (0.0, L_U_out, 0.0), "outer_knee_right", right,
             feet(S.OUTER_SHANK, "outer_right", (zr,)), L_B_out),
        Body("inner_thigh", "hip", (0.0, 0.0, 0.0), "inner_hip", segments[S.INNER_THIGH].props,
             length_m=L_U_in),
        Body("inner_shank", "inner_thigh", (0.0, L_U_in, 0.0), "inner_knee",
             segments[S.INNER_SHANK].props, feet(S.INNER_SHANK, "inner", tuple(in_lat)),
             float(segments[S.INNER_SHANK].length_m)),
    )
    ks = bom.knee_stop
    k, d, stop = ks.stiffness_nm_per_rad, ks.damping_nms_per_rad, ks.hyperextension_rad
    stops = (KneeStopSpec("outer_knee_left", k / 2, d / 2, stop),
             KneeStopSpec("outer_knee_right", k / 2, d / 2, stop),
             KneeStopSpec("inner_knee", k, d, stop))
    mass = sum(s.props.mass_kg for s in segments.values())
    return WalkerSpec(bodies, stops, g, mass)


def design_spec(design: Design) -> WalkerSpec:
    """:func:`walker_spec` of a design (its printed parts' properties as composed)."""
    return walker_spec(design.bom, design.segments, design.printed_props, design.walker.g)


# -- ground ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class GroundPiece:
    """A straight piece of ground: start point (X, Z) [m] of its top surface, length along
    the surface [m], incline [rad] (negative = downhill in +X)."""

    start_xz: tuple[float, float]
    length_m: float
    slope_rad: float


GROUND_THICKNESS_M = 0.05
GROUND_HALF_WIDTH_M = 0.5


# -- XML ------------------------------------------------------------------------------------
# an attribute value with a NaN or an infinity among its numbers
NON_FINITE_ATTRIBUTE = re.compile(r'\w+="[^"]*\b(?:nan|inf|infinity)\b[^"]*"', re.IGNORECASE)


def _f(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):   # MuJoCo would load "nan" and simulate garbage
        raise PdwError(f"MJCF: refusing to write the non-finite number {x!r} (a NaN or "
                       "infinite input reached the model)")
    if x == 0.0:
        return "0"
    return repr(round(x, 12)) if abs(x) >= 1e-3 else f"{x:.12g}"


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _inertial(p: MassProps) -> str:
    I = np.asarray(p.inertia_com_kg_m2)
    full = (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
    return (f'<inertial pos="{_v(p.com_m)}" mass="{_f(p.mass_kg)}" '
            f'fullinertia="{_v(full)}"/>')


def _ground_xml(ground: Sequence[GroundPiece] | float) -> list[str]:
    if isinstance(ground, (int, float)):
        a = float(ground)
        q = (math.cos(-a / 2), 0.0, math.sin(-a / 2), 0.0)
        return [f'<geom name="ground" type="plane" size="0 0 1" quat="{_v(q)}" '
                f'contype="0" conaffinity="1" rgba="0.8 0.8 0.8 1"/>']
    lines = []
    for i, g in enumerate(ground):
        a = g.slope_rad
        t = np.array([math.cos(a), math.sin(a)])
        n = np.array([-math.sin(a), math.cos(a)])
        c = np.array(g.start_xz) + t * g.length_m / 2 - n * GROUND_THICKNESS_M / 2
        q = (math.cos(-a / 2), 0.0, math.sin(-a / 2), 0.0)
        rgba = "0.75 0.75 0.8 1" if i % 2 else "0.85 0.85 0.85 1"
        lines.append(f'<geom name="ground{i}" type="box" '
                     f'size="{_v((g.length_m / 2, GROUND_HALF_WIDTH_M, GROUND_THICKNESS_M / 2))}" '
                     f'pos="{_v((c[0], 0.0, c[1]))}" quat="{_v(q)}" contype="0" conaffinity="1" '
                     f'rgba="{rgba}"/>')
    return lines


def mjcf_xml(spec: WalkerSpec, ground: Sequence[GroundPiece] | float = math.radians(-3.0),
             timestep_s: float = TIMESTEP_S, meshes: Mapping[str, str] | None = None) -> str:
    """The MJCF text (deterministic). ``ground``: a constant incline [rad] (tilted plane
    through the origin) or ramp pieces. ``meshes``: body name -> file name (in
    :data:`MESH_DIR` next to the XML) of its visual STL in mm, or None for no visuals
    (what the simulator uses)."""
    meshes = dict(meshes or {})
    unknown = sorted(set(meshes) - {b.name for b in spec.bodies})
    if unknown:
        raise PdwError(f"MJCF: visual meshes for bodies the model does not have: {unknown}")
    L: list[str] = ['<mujoco model="pdw_walker">',
                    '  <!-- generated by `pdw mjcf` (pipeline/sim3d/mjcf.py): do not edit -->',
                    '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"'
                    + (f' meshdir="{MESH_DIR}"' if meshes else "") + '/>',
                    f'  <option timestep="{_f(timestep_s)}" gravity="0 0 {_f(-spec.g)}" '
                    'integrator="implicitfast" cone="elliptic" impratio="10"/>',
                    '  <size memory="20M"/>',
                    '  <default>',
                    '    <geom contype="0" conaffinity="0" group="1" rgba="0.3 0.5 0.8 1"/>',
                    f'    <joint damping="0" armature="0"/>',
                    '  </default>']
    L.append('  <custom>')
    for s in spec.knee_stops:
        L.append(f'    <numeric name="knee_stop_{s.joint}" size="3" data="{_v((s.k, s.d, s.stop_rad))}"/>')
    for b in spec.bodies:
        for f in b.feet:
            L.append(f'    <numeric name="foot_arc_{f.name}" size="1" data="{_f(f.arc_half_rad)}"/>')
    L.append('  </custom>')
    if meshes:
        L.append('  <asset>')
        L += [f'    <mesh name="{b.name}_mesh" file="{meshes[b.name]}" '
              f'scale="{_v((MESH_SCALE,) * 3)}"/>' for b in spec.bodies if b.name in meshes]
        L.append('  </asset>')
    L.append('  <worldbody>')
    L += ["    " + g for g in _ground_xml(ground)]
    children: dict[str | None, list[Body]] = {}
    for b in spec.bodies:
        children.setdefault(b.parent, []).append(b)

    def emit(b: Body, depth: int) -> None:
        ind = "    " + "  " * depth
        quat = f' quat="{_v(SEGMENT_QUAT)}"' if b.parent is None else ""
        L.append(f'{ind}<body name="{b.name}" pos="{_v(b.pos_m)}"{quat}>')
        if b.parent is None:
            L.append(f'{ind}  <joint name="hip_x" type="slide" axis="1 0 0"/>')
            L.append(f'{ind}  <joint name="hip_z" type="slide" axis="0 -1 0"/>')
            L.append(f'{ind}  <joint name="hip_pitch" type="hinge" axis="{_v(HINGE_AXIS)}"/>')
        else:
            L.append(f'{ind}  <joint name="{b.joint}" type="hinge" axis="{_v(HINGE_AXIS)}"/>')
        L.append(f'{ind}  {_inertial(b.props)}')
        if b.name in meshes:
            L.append(f'{ind}  <geom name="{b.name}_vis" type="mesh" mesh="{b.name}_mesh" '
                     f'contype="0" conaffinity="0" group="1"/>')
        for f in b.feet:
            L.append(f'{ind}  <geom name="{f.name}" type="sphere" size="{_f(f.radius_m)}" '
                     f'pos="{_v(f.centre_m)}" contype="1" conaffinity="0" condim="3" '
                     f'friction="{_f(FRICTION)} 0.005 0.0001" solref="{_v(CONTACT_SOLREF)}" '
                     f'solimp="{_v(CONTACT_SOLIMP)}" group="3" rgba="0.9 0.4 0.2 0.3"/>')
        for c in children.get(b.name, []):
            emit(c, depth + 1)
        L.append(f'{ind}</body>')

    for root in children[None]:
        emit(root, 0)
    L.append('  </worldbody>')
    L += ['  <equality>',
          '    <joint name="outer_belt" joint1="outer_knee_right" joint2="outer_knee_left" '
          'polycoef="0 1 0 0 0" solref="0.002 1"/>',
          '  </equality>',
          '</mujoco>', '']
    return "\n".join(L)


def mjcf_files(design: Design, slope_rad: float = math.radians(-3.0),
               meshes: Mapping[str, bytes] | None = None) -> dict[str, bytes]:
    """What ``pdw mjcf`` writes, relative path (posix) -> bytes: :data:`MJCF_FILE` (constant
    slope ``slope_rad`` [rad]) and ``mjcf/<body>.stl``, the bodies' visual meshes (mm).
    Pure and deterministic: identical inputs give identical bytes. ``meshes``: the bodies'
    STLs if already made (:func:`pipeline.sim3d.meshes.body_meshes`)."""
    if not math.isfinite(float(slope_rad)):
        raise PdwError(f"MJCF: the ground slope must be finite, got {slope_rad!r} rad")
    spec = design_spec(design)
    stls = dict(body_meshes(design) if meshes is None else meshes)
    names = file_names(stls)
    xml = mjcf_xml(spec, slope_rad, meshes=names)
    bad = NON_FINITE_ATTRIBUTE.search(xml)
    if bad:   # the last guard before the file: no number of the XML may be NaN or infinite
        raise PdwError(f"MJCF: refusing to write a non-finite number in {bad.group(0)!r}")
    files = {MJCF_FILE: xml.encode()}
    files.update({f"{MESH_DIR}/{names[b]}": data for b, data in stls.items()})
    return files


def export(design: Design, out_dir: Path | str = "generated",
           slope_rad: float = math.radians(-3.0)) -> list[Path]:
    """Write :func:`mjcf_files` into ``out_dir`` as one transaction (``mjcf/`` owned: a mesh
    no body produces any more is removed); returns the files that changed."""
    outputs = OutputSet(out_dir, owns=[MESH_DIR])
    for rel, data in mjcf_files(design, slope_rad).items():
        outputs.put_bytes(rel, data)
    return outputs.commit().changed_paths


__all__ = ["Body", "Foot", "GroundPiece", "KneeStopSpec", "MJCF_FILE", "WalkerSpec", "export",
           "MESH_DIR", "design_spec", "mjcf_files", "mjcf_xml", "split_by_side", "walker_spec"]

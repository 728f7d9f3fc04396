"""URDF export of the built walker: the MuJoCo model's bodies as links, its hinges as joints.

Model (the same as :mod:`pipeline.sim3d.mjcf`, which documents the choices)
--------------------------------------------------------------------------
* Links = the MJCF bodies (:func:`pipeline.sim3d.mjcf.design_spec`), link frame = segment
  frame (origin on the proximal joint axis, x forward, y distal, z = x × y = the robot's
  left): ``hip``, ``outer_thigh``, ``outer_shank_left``, ``outer_shank_right``,
  ``inner_thigh``, ``inner_shank``. One more link, ``base``, has no mass: it is the MJCF's
  world orientation at the hip (X forward, Y left, Z up), and ``hip`` hangs from it by the
  fixed joint ``base_to_hip`` (rpy = (−π/2, 0, 0): segment y → −Z, z → Y), so a viewer shows
  the robot upright. Tools that refuse an inertia on the root link (KDL) accept it.
* The hip's freedom: **a floating base**. The URDF does not constrain ``base``; the MJCF's
  planar constraint (slide X, slide Z and a pitch hinge about −Y of the world frame) is
  stated in a comment of the file, for a simulator to impose (URDF's ``planar`` joint has
  no rotation and is unsupported by most tools).
* Joints: ``revolute`` about the child link's −z (``axis xyz="0 0 -1"``), as the MJCF
  hinges: a positive angle moves the distal end forward; the knee angle is the planar knee
  angle (> 0 hyperextension). The joints are passive: ``effort="0"``, limits ±π (none in
  effect). The knee stop is not a URDF limit but the MJCF's one-sided spring–damper; its k,
  d and stop angle are given in a comment of each knee joint. The outer shanks' belt
  coupling is a ``mimic``: ``outer_knee_right`` = 1 × ``outer_knee_left`` + 0.
* Inertials: the pipeline's mass [kg], CoM [m] (``origin``, no rotation, so the inertia is
  about the CoM in link axes) and full inertia tensor [kg m²] (``ixy`` etc. are the tensor's
  elements, −∫xy dm, as MuJoCo's ``fullinertia``), written with every digit (``repr``).
* Visual: the body's mesh of its placed parts (:mod:`pipeline.sim3d.meshes`),
  ``meshes/<link>.stl`` relative to the URDF file, in mm with ``scale="0.001 0.001 0.001"``.
* Collision: the foot spheres of the MJCF (radius R, centre on the foot circle centre).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np

from pipeline.core.errors import PdwError
from pipeline.core.outputs import CommitResult, OutputSet
from pipeline.design.build import Design
from pipeline.design.massprops import MassProps
from pipeline.sim3d.meshes import MESH_SCALE, body_meshes, mesh_file
from pipeline.sim3d.mjcf import HINGE_AXIS, Body, WalkerSpec, design_spec

URDF_DIR = "urdf"
URDF_FILE = "walker.urdf"
MESH_SUBDIR = "meshes"
ROBOT_NAME = "pdw_walker"
BASE_LINK = "base"
BASE_JOINT = "base_to_hip"
BASE_RPY = (-0.5 * math.pi, 0.0, 0.0)   # segment frame -> world at zero angles (mjcf.SEGMENT_QUAT)
JOINT_LIMIT_RAD = math.pi
JOINT_VELOCITY_LIMIT_RAD_S = 100.0       # a bound no walk reaches; URDF requires one
COUPLED = {"outer_knee_right": ("outer_knee_left", 1.0, 0.0)}   # mimic: joint, multiplier, offset
RGBA = (0.3, 0.5, 0.8, 1.0)


def _num(x: float) -> str:
    """Every digit of ``x`` (``repr``), ``0`` for ±0; a non-finite number is refused."""
    x = float(x)
    if not math.isfinite(x):
        raise PdwError(f"URDF: refusing to write the non-finite number {x!r} (a NaN or "
                       "infinite input reached the model)")
    return "0" if x == 0.0 else repr(x)


def _vec(xs) -> str:
    return " ".join(_num(x) for x in xs)


def _inertial(p: MassProps, ind: str) -> list[str]:
    I = np.asarray(p.inertia_com_kg_m2, dtype=float)
    return [f"{ind}<inertial>",
            f'{ind}  <origin xyz="{_vec(p.com_m)}" rpy="0 0 0"/>',
            f'{ind}  <mass value="{_num(p.mass_kg)}"/>',
            f'{ind}  <inertia ixx="{_num(I[0, 0])}" ixy="{_num(I[0, 1])}" ixz="{_num(I[0, 2])}" '
            f'iyy="{_num(I[1, 1])}" iyz="{_num(I[1, 2])}" izz="{_num(I[2, 2])}"/>',
            f"{ind}</inertial>"]


def _link(b: Body, mesh: str | None) -> list[str]:
    L = [f"  <link name={quoteattr(b.name)}>"]
    L += _inertial(b.props, "    ")
    if mesh is not None:
        L += [f"    <visual name={quoteattr(b.name + '_visual')}>",
              '      <origin xyz="0 0 0" rpy="0 0 0"/>',
              f"      <geometry><mesh filename={quoteattr(mesh)} "
              f'scale="{_vec((MESH_SCALE,) * 3)}"/></geometry>',
              '      <material name="pdw_part"/>',
              "    </visual>"]
    for f in b.feet:
        L += [f"    <!-- foot {f.name}: contact allowed within +-{_num(f.arc_half_rad)} rad of "
              "the foot axis (the printed arc) -->",
              f"    <collision name={quoteattr(f.name)}>",
              f'      <origin xyz="{_vec(f.centre_m)}" rpy="0 0 0"/>',
              f'      <geometry><sphere radius="{_num(f.radius_m)}"/></geometry>',
              "    </collision>"]
    L.append("  </link>")
    return L


def _joint(b: Body, spec: WalkerSpec) -> list[str]:
    L = [f'  <joint name={quoteattr(b.joint)} type="revolute">']
    stop = next((s for s in spec.knee_stops if s.joint == b.joint), None)
    if stop is not None:
        L.append(f"    <!-- knee stop (not a limit): tau = min(0, -k (q - stop) - d dq/dt) "
                 f"for q > stop; k = {_num(stop.k)} N m/rad, d = {_num(stop.d)} N m s/rad, "
                 f"stop = {_num(stop.stop_rad)} rad -->")
    L += [f"    <parent link={quoteattr(b.parent)}/>",
          f"    <child link={quoteattr(b.name)}/>",
          f'    <origin xyz="{_vec(b.pos_m)}" rpy="0 0 0"/>',
          f'    <axis xyz="{_vec(HINGE_AXIS)}"/>',
          f'    <limit lower="{_num(-JOINT_LIMIT_RAD)}" upper="{_num(JOINT_LIMIT_RAD)}" '
          f'effort="0" velocity="{_num(JOINT_VELOCITY_LIMIT_RAD_S)}"/>',
          '    <dynamics damping="0" friction="0"/>']
    if b.joint in COUPLED:
        j, mult, off = COUPLED[b.joint]
        L.append(f'    <mimic joint={quoteattr(j)} multiplier="{_num(mult)}" '
                 f'offset="{_num(off)}"/>')
    L.append("  </joint>")
    return L


def urdf_xml(spec: WalkerSpec, meshes: Mapping[str, str] | None = None) -> str:
    """The URDF text of ``spec`` (deterministic). ``meshes``: link name -> mesh path
    relative to the URDF file (STL in mm), or None for no visuals."""
    meshes = dict(meshes or {})
    unknown = sorted(set(meshes) - {b.name for b in spec.bodies})
    if unknown:
        raise PdwError(f"URDF: visual meshes for links the model does not have: {unknown}")
    roots = [b for b in spec.bodies if b.parent is None]
    if len(roots) != 1:
        raise PdwError(f"URDF: the model needs exactly one root body, got {len(roots)}")
    root = roots[0]
    L = ['<?xml version="1.0"?>',
         "<!-- generated by `pdw urdf` (pipeline/sim3d/urdf.py): do not edit -->",
         "<!-- Units SI (m, kg, rad); meshes are STL in mm, scaled by 0.001. Link frame = "
         "segment frame: origin on the proximal joint axis, x forward, y distal, z left. -->",
         f"<!-- Floating base: in the MuJoCo model (walker.xml) {root.name!s} moves in the "
         "sagittal plane only: slide along world X (forward), slide along world Z (up) and "
         f"a pitch hinge about world -Y; '{BASE_LINK}' is that world orientation at the "
         "hip. -->",
         f"<robot name={quoteattr(ROBOT_NAME)}>",
         f'  <material name="pdw_part"><color rgba="{_vec(RGBA)}"/></material>',
         f"  <link name={quoteattr(BASE_LINK)}/>",
         f'  <joint name={quoteattr(BASE_JOINT)} type="fixed">',
         f"    <parent link={quoteattr(BASE_LINK)}/>",
         f"    <child link={quoteattr(root.name)}/>",
         f'    <origin xyz="0 0 0" rpy="{_vec(BASE_RPY)}"/>',
         "  </joint>"]
    for b in spec.bodies:
        L += _link(b, meshes.get(b.name))
    for b in spec.bodies:
        if b.parent is not None:
            L += _joint(b, spec)
    L += ["</robot>", ""]
    return "\n".join(L)


def urdf_document(design: Design) -> str:
    """The URDF text of ``design``, its visual meshes at ``meshes/<link>.stl``."""
    spec = design_spec(design)
    return urdf_xml(spec, {b.name: f"{MESH_SUBDIR}/{mesh_file(b.name)}" for b in spec.bodies})


def urdf_files(design: Design, meshes: Mapping[str, bytes] | None = None) -> dict[str, bytes]:
    """What ``pdw urdf`` writes, relative path (posix, under ``urdf/``) -> bytes:
    ``urdf/walker.urdf`` and ``urdf/meshes/<link>.stl`` (mm). Pure and deterministic.
    ``meshes``: the bodies' STLs if already made (:func:`pipeline.sim3d.meshes.body_meshes`)."""
    stls = dict(body_meshes(design) if meshes is None else meshes)
    files = {f"{URDF_DIR}/{URDF_FILE}": urdf_document(design).encode()}
    files.update({f"{URDF_DIR}/{MESH_SUBDIR}/{mesh_file(b)}": data for b, data in stls.items()})
    return files


def export(design: Design, out_dir: Path | str = "generated") -> tuple[dict[str, bytes],
                                                                      CommitResult]:
    """Write :func:`urdf_files` into ``out_dir`` as one transaction (``urdf/`` owned: a file
    no link produces any more is removed); returns the files and what the commit did."""
    files = urdf_files(design)
    outputs = OutputSet(out_dir, owns=[URDF_DIR])
    for rel, data in files.items():
        outputs.put_bytes(rel, data)
    return files, outputs.commit()


def link_summary(spec: WalkerSpec) -> list[dict]:
    """One entry per link with mass: name, parent link, joint, mass [kg], CoM [m]."""
    return [{"link": b.name, "parent": b.parent or BASE_LINK, "joint": b.joint or BASE_JOINT,
             "mass_kg": float(b.props.mass_kg),
             "com_m": [float(x) for x in b.props.com_m]} for b in spec.bodies]


__all__ = ["BASE_JOINT", "BASE_LINK", "BASE_RPY", "COUPLED", "MESH_SUBDIR", "URDF_DIR",
           "URDF_FILE", "export", "link_summary", "urdf_document", "urdf_files", "urdf_xml"]

"""``pdw parts``, ``pdw massprops`` and ``pdw inertia``.

    pdw parts [--bom DIR] [--out DIR] [--check-stale] [--no-check] [--report] [--jobs N]
              [--no-cache] [--steps N] [--engine fast|reference] [--incline-step DEG]
              [--no-robust]

``pdw parts`` builds the design of ``--bom``, runs the gate of ``pdw check`` on it and
releases its files (STL, params.yaml, massprops.json) into ``--out`` only when it passes; a
design that fails goes to ``<out>/candidate/`` and the command exits 1 naming the failed
criteria. With ``--report`` it then writes the report of ``pdw report`` from the same design
and gate result, in the same process (``make parts``).

    pdw massprops [--bom DIR] [--out DIR] [--json] [--contributions]
    pdw inertia FILE.stl --density KG_PER_M3 [--json] [--bom DIR] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from parts.mesh import read_stl
from pipeline.cli.args import (add_bom, add_json, add_no_check, add_out, existing_file,
                               number, side_process)
from pipeline.cli.maps import add_gate_arguments, add_solver_arguments, run_gate
from pipeline.cli.report import (figures_ahead, gait_ahead, report_arguments, report_design,
                                stored_form)
from pipeline.assembly.results import assembly_results
from pipeline.fabrication.printability import design_printability, not_fitting
from pipeline.fabrication.threemf import THREEMF_DIR, threemf_files
from pipeline.core.bounds import Quantity
from pipeline.core.errors import GeometryError, PdwError
from pipeline.design.build import (CANDIDATE_DIR, MASSPROPS_FILE, Design, compute, release,
                                   stale_files)
from pipeline.core.numbers import round_sig
from pipeline.sim3d import mjcf, urdf
from pipeline.sim3d.meshes import body_meshes
from pipeline.sim3d.urdf import urdf_files
from pipeline.stability.envelope import CheckReport
from pipeline.design.massprops import mesh_props
from pipeline.design.segments import bought_props


def _common(p: argparse.ArgumentParser) -> None:
    add_bom(p)
    add_out(p)


def register(sub) -> None:
    p = sub.add_parser("parts", help="build the printed parts, mass properties and planar "
                                     "parameters into generated/",
                       description="Build every printed part (STL), the mass properties of "
                                   "parts and segments and the planar walker parameters, run "
                                   "the gate of `pdw check` on the design and release the "
                                   "files into --out only when it passes; a design that fails "
                                   "goes to OUT/candidate/ and the command exits 1.")
    _common(p)
    p.add_argument("--check-stale", action="store_true",
                   help="build into a temporary directory and compare with --out byte by "
                        "byte; exit 1 listing the files that differ (writes nothing)")
    add_no_check(p, help="release without the gate (for exploration; the report then says "
                         "the design was not checked)")
    p.add_argument("--report", action="store_true",
                   help="then write the report of `pdw report` (its default options) from "
                        "this design and gate result, in this process (what `make parts` "
                        "runs); written whether the gate passes or not")
    add_solver_arguments(p)
    add_gate_arguments(p)
    p.set_defaults(func=cmd_parts)

    p = sub.add_parser("massprops", help="table of the mass properties of every part and "
                                         "segment (computed from the BOM)")
    _common(p)
    add_json(p, help="print the massprops.json document")
    p.add_argument("--contributions", action="store_true",
                   help="also list every placement line of each segment (mass, CoM)")
    p.set_defaults(func=cmd_massprops)

    p = sub.add_parser("inertia", help="mass, CoM and inertia tensor of a closed STL mesh (mm)")
    _common(p)
    p.add_argument("stl", type=existing_file("STL file"), metavar="FILE.stl")
    p.add_argument("--density", type=number(Quantity.DENSITY_KG_M3), required=True,
                   metavar="KG_PER_M3", help="uniform density [kg/m^3]")
    add_json(p, help="JSON output")
    p.set_defaults(func=cmd_inertia)


def cmd_parts(args) -> int:
    cache = None if args.no_cache else True
    jobs = args.jobs or os.cpu_count() or 1
    if args.check_stale:
        differ = stale_files(args.bom, args.out, cache, jobs=jobs,
                             extra_files_of=release_files, extra_owns=RELEASE_OWNS)
        if differ:
            print(f"pdw parts --check-stale: {len(differ)} file(s) in {args.out} differ from "
                  f"what {args.bom} and the code produce (run `make parts`):", file=sys.stderr)
            for d in differ:
                print(f"  {d}", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date with {args.bom}")
        return 0
    design = compute(args.bom, cache, jobs)
    rargs = report_arguments(args) if args.report else None
    # the report's gait section needs nothing of the gate: rendered meanwhile, in the
    # process of its own that also checks the assembly for the gate (side_process)
    with side_process(args) as side:
        gait = gait_ahead(design, rargs, side) if args.report else None
        # the release's files (robot descriptions, assembly model, slicer projects) are the
        # same whatever the gate says: made meanwhile too; only where they go waits for it
        files = None if side is None else side.submit(release_files, design, not args.no_cache)
        figures = figures_ahead(design, rargs, side) if args.report else None
        gate = None if args.no_check else run_gate(design, args, Path(args.out) / "maps",
                                                   side=side)
        rc = _release(design, gate, args, None if files is None else files.result())
        if figures is not None:
            figures.result()
        if args.report:
            # the stored form of the gate: the bytes `pdw report` writes from the stored
            # result
            report_design(design, rargs, None if gate is None else stored_form(gate),
                          gait.result())
    return rc


# the folders of the release made by the later stages, owned completely (a file no longer
# produced there is removed with the release)
RELEASE_OWNS = (urdf.URDF_DIR, THREEMF_DIR)
ASSEMBLY_GLB = "assembly.glb"


def release_files(design: Design, cache: bool = True) -> dict[str, bytes]:
    """The files of the release beyond the design's own (:attr:`Design.files`): the robot
    descriptions: the MuJoCo model ``walker.xml`` (``pdw mjcf``'s, on its default slope) and
    ``urdf/`` (the URDF and the visual meshes the two share); the assembled robot at a
    phase of its gait, ``assembly.glb`` (:func:`pipeline.assembly.scene.assembly_glb`); the
    slicer projects ``print/<profile>.3mf`` with the BOM's print settings per object (none
    when a part does not fit the bed: the gate's bed row fails then)."""
    meshes = body_meshes(design)
    files = {**mjcf.mjcf_files(design, meshes=meshes), **urdf_files(design, meshes)}
    glb = assembly_results(design, cache).glb
    if glb is not None:             # none without a gait (the gate's clearance rows fail)
        files[ASSEMBLY_GLB] = glb
    if not not_fitting(design_printability(design, cache)):
        files.update(threemf_files(design))
    return files


def _release(design: Design, gate: CheckReport | None, args,
             files: dict[str, bytes] | None = None) -> int:
    """Release ``design`` (into ``args.out``, or its candidate folder when ``gate``
    failed) with its :func:`release_files` (``files`` when they were made ahead), print the
    summary; the exit code (1: the gate failed)."""
    passed = gate is None or gate.passed
    if files is None:
        files = release_files(design, not args.no_cache)
    result = release(design, args.out, candidate=not passed, extra_files=files,
                     extra_owns=RELEASE_OWNS)
    w = design.derivation.walker
    where = args.out if passed else Path(args.out) / CANDIDATE_DIR
    print(f"built {len(result.built)} part(s), {len(result.cached)} from cache; "
          f"{len(result.changed)} file(s) written, {len(result.removed)} removed in {where}")
    print(f"total mass {design.derivation.total_mass_kg:.4f} kg (target "
          f"{design.bom.targets.total_mass_kg:.4f} kg), hip M {w.M:.4f} kg")
    # Table 3-2's ranges are the thesis's sweep ranges, not requirements (the gate holds only
    # the parameters of targets.yaml's in_range_required to them): a note, not a warning
    for leg, name, v, rng in _out_of_range(design):
        print(f"note: {leg}.{name} = {v:.6g} is outside the Table 3-2 sweep range "
              f"[{rng[0]:.6g}, {rng[1]:.6g}]", file=sys.stderr)
    if gate is None:
        print(f"released into {args.out} without the gate (--no-check)")
        return 0
    if passed:
        print(f"gate passed: released into {args.out}")
        return 0
    print(f"pdw parts: the gate FAILED ({'; '.join(c.name for c in gate.failed)}): the "
          f"released outputs in {args.out} are unchanged (those of the last passing design); "
          f"this design's files are in {where}/", file=sys.stderr)
    for c in gate.failed:
        print(f"  FAIL {c.name}: {c.value} (limit {c.limit})", file=sys.stderr)
    return 1


def _out_of_range(r: Design) -> list[tuple[str, str, float, tuple[float, float]]]:
    """(leg, parameter, value, Table 3-2 range) of every leg parameter outside its range."""
    return [(leg, e.name, e.value, e.range) for leg, entries in r.leg_parameters.items()
            for e in entries.values() if e.in_range is False]


def _fmt_props(label: str, kind: str, p) -> str:
    i = p.inertia_com_kg_m2
    c = p.com_m * 1e3
    return (f"{label:<34} {kind:<8} {p.mass_kg * 1e3:10.2f} "
            f"{c[0]:8.2f} {c[1]:8.2f} {c[2]:8.2f} "
            f"{i[0, 0] * 1e6:10.2f} {i[1, 1] * 1e6:10.2f} {i[2, 2] * 1e6:10.2f} "
            f"{i[0, 1] * 1e6:9.2f} {i[0, 2] * 1e6:9.2f} {i[1, 2] * 1e6:9.2f}")


def cmd_massprops(args) -> int:
    r = compute(args.bom)
    if args.json:
        sys.stdout.write(r.files[MASSPROPS_FILE].decode())
    else:
        head = (f"{'name':<34} {'kind':<8} {'mass[g]':>10} {'cx[mm]':>8} {'cy[mm]':>8} "
                f"{'cz[mm]':>8} {'Ixx':>10} {'Iyy':>10} {'Izz':>10} {'Ixy':>9} {'Ixz':>9} "
                f"{'Iyz':>9}")
        print("Parts: one unit, part frame. Inertia about the CoM [kg*mm^2 = 1e-6 kg*m^2].")
        print(head)
        for name, b in sorted(r.bom.bought.items()):
            print(_fmt_props(name, "bought", bought_props(b)))
        for name, b in sorted(r.parts.items()):
            print(_fmt_props(name, "printed", b.fdm.props))
        print("\nSegments: segment frame (origin proximal joint, x forward, y distal, z left).")
        print(head)
        for s in r.segments.values():
            print(_fmt_props(s.name.value, "segment", s.props))
        if args.contributions:
            for s in r.segments.values():
                print(f"\n{s.name.value}: placement lines (copies, mass [g], CoM [mm], "
                      f"segment frame)")
                for c in s.contributions:
                    x, y, z = c.props.com_m * 1e3
                    print(f"  {c.label:<36} {c.part:<28} {c.copies:3d} "
                          f"{c.props.mass_kg * 1e3:9.2f} {x:8.2f} {y:8.2f} {z:8.2f}")
        print(f"\nrobot total {r.derivation.total_mass_kg:.4f} kg")
    current = args.out / MASSPROPS_FILE
    if not current.is_file() or current.read_bytes() != r.files[MASSPROPS_FILE]:
        print(f"note: {current} is missing or stale; run `pdw parts`", file=sys.stderr)
    return 0


def inertia_of_stl(path: Path, density_kg_m3: float):
    """Mass properties (SI, the mesh's frame) of a closed STL in mm."""
    if not (np.isfinite(density_kg_m3) and density_kg_m3 > 0):
        raise PdwError(f"--density must be > 0 kg/m^3, got {density_kg_m3!r}")
    if not path.is_file():
        raise PdwError(f"{path}: no such file")
    mesh = read_stl(path)
    # trimesh's RuntimeWarnings on a user's degenerate facets are noise here: the
    # watertightness check below is what decides
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if not mesh.is_watertight:
            raise GeometryError(f"{path}: the mesh is not closed (watertight); its volume "
                                "and inertia are undefined")
        if not mesh.is_winding_consistent or mesh.volume <= 0:
            mesh.fix_normals()
    return mesh_props(mesh.vertices, mesh.faces, density_kg_m3, frame=f"mesh:{path.name}")


def cmd_inertia(args) -> int:
    p = inertia_of_stl(args.stl, args.density)
    if args.json:
        print(json.dumps(p.to_dict(9) | {"density_kg_m3": args.density}, indent=2,
                         sort_keys=True))
        return 0
    c, i = p.com_m, p.inertia_com_kg_m2
    print(f"{args.stl} (mm), density {args.density:g} kg/m^3")
    print(f"mass            {round_sig(p.mass_kg, 6):.6g} kg")
    print(f"CoM             [{c[0]:.6g}, {c[1]:.6g}, {c[2]:.6g}] m (mesh frame)")
    print("inertia about the CoM, mesh axes [kg*m^2]:")
    for row in i:
        print("  [" + ", ".join(f"{x: .6e}" for x in row) + "]")
    w = np.linalg.eigvalsh(i)
    print(f"principal moments [{w[0]:.6e}, {w[1]:.6e}, {w[2]:.6e}] kg*m^2")
    return 0

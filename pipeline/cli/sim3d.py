"""``pdw mjcf`` (MuJoCo model export), ``pdw urdf`` (URDF export), ``pdw ramp`` (3D walks on the thesis's ramps or a
constant slope) and ``pdw compare3d`` (3D vs planar envelope). The work is done by
:mod:`pipeline.sim3d.mjcf`, :mod:`pipeline.sim3d.urdf`, :mod:`pipeline.sim3d.ramps` and
:mod:`pipeline.sim3d.compare3d`."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from pipeline.cli.args import add_bom, add_json, add_out, add_steps, number
from pipeline.core.atomic import dumps_json
from pipeline.core.bounds import Quantity
from pipeline.core.errors import PdwError
from pipeline.design.build import Design, compute
from pipeline.sim3d import compare3d, mjcf, ramps, urdf


def _design(args) -> Design:
    return compute(Path(args.bom), progress=False)   # --bom: an existing directory


def cmd_mjcf(args) -> int:
    design = _design(args)
    changed = set(mjcf.export(design, Path(args.out), math.radians(args.slope_deg)))
    path = Path(args.out) / mjcf.MJCF_FILE
    print(f"{path}: {'written' if path in changed else 'unchanged'}")
    meshes = [p for p in changed if p != path]
    print(f"{Path(args.out) / mjcf.MESH_DIR}/: {len(meshes)} visual mesh(es) written")
    return 0


def cmd_urdf(args) -> int:
    design = _design(args)
    files, result = urdf.export(design, Path(args.out))
    changed = set(result.changed)
    written = [{"path": (Path(args.out) / rel).as_posix(), "bytes": len(data),
                "status": "written" if rel in changed else "unchanged"}
               for rel, data in files.items()]
    removed = [(Path(args.out) / rel).as_posix() for rel in result.removed]
    links = urdf.link_summary(mjcf.design_spec(design))
    if args.json:
        sys.stdout.write(dumps_json({"files": written, "removed": removed, "links": links,
                                     "total_mass_kg": sum(x["mass_kg"] for x in links)}))
        return 0
    for w in written:
        print(f"{w['path']}: {w['status']} ({w['bytes']} bytes)")
    for r in removed:
        print(f"{r}: removed")
    for x in links:
        print(f"  link {x['link']:<18} {x['mass_kg']:.4f} kg  (joint {x['joint']}, "
              f"parent {x['parent']})")
    return 0


def cmd_ramp(args) -> int:
    if (args.ramp is None) == (args.slope_deg is None):
        raise PdwError("give either --ramp 1|2|3 or --slope-deg S (with --steps N)")
    design = _design(args)
    spec = mjcf.design_spec(design)
    params = design.walker
    if args.ramp is not None:
        ramp = ramps.RAMPS[args.ramp]
        surf = ramps.ramp_surface(ramp)
        title = ramp.name
        max_steps = args.steps
    else:
        slope = math.radians(args.slope_deg)
        n = args.steps if args.steps is not None else 20
        surf = ramps.surface((slope,), max(10.0, 0.6 * n + 2.0))
        title = f"constant slope {args.slope_deg:g} deg"
        max_steps = n
    start = ramps.planar_start(params, surf.plateau_slopes_rad[0])
    res = ramps.simulate(spec, params, surf, start, max_steps=max_steps)
    doc = ramps.result_dict(res, surf)
    doc["title"] = title
    if args.plot:
        ramps.plot(res, surf, Path(args.plot), title)
    if args.json:
        sys.stdout.write(dumps_json(doc))
        return 0
    print(f"{title}: {res.outcome.value} ({res.detail}) after {res.n_steps} steps, "
          f"{res.t_end_s:.2f} s simulated in {res.wall_s:.2f} s")
    print(f"start: {start.note}")
    print(f"{'plateau':>7} {'slope':>6} {'status':>22} {'steps':>5} {'settle':>6} "
          f"{'L [m]':>7} {'v [m/s]':>7}")
    for p in doc["plateaus"]:
        if p["status"] == "not reached":
            continue
        f = lambda v, fmt: "-" if v is None else format(v, fmt)  # noqa: E731
        print(f"{p['plateau']:>7} {p['slope_deg']:>6.2f} {p['status']:>22} {p['steps']:>5} "
              f"{f(p['settle_steps'], 'd'):>6} {f(p['step_length_m'], '.4f'):>7} "
              f"{f(p['speed_m_s'], '.3f'):>7}")
    return 0 if res.outcome.walks else 1


def register(sub) -> None:
    p = sub.add_parser("mjcf", help="write the MuJoCo model generated/walker.xml",
                       description="Export the built walker (bom/) as MJCF: bodies, hinges, "
                                   "belt equality, foot spheres, pipeline inertias; writes "
                                   "<out>/walker.xml and the bodies' visual meshes of their "
                                   "placed parts, <out>/mjcf/*.stl.")
    add_bom(p)
    add_out(p)
    p.add_argument("--slope-deg", type=number(Quantity.SLOPE_DEG), default=-3.0,
                   help="incline of the ground plane in the file [deg] (default -3)")
    p.set_defaults(func=cmd_mjcf)

    u = sub.add_parser("urdf", help="write the URDF model generated/urdf/walker.urdf",
                       description="Export the built walker (bom/) as URDF: the MuJoCo model's "
                                   "bodies as links (pipeline inertias, visual meshes of the "
                                   "placed parts, foot-sphere collisions), its hinges as "
                                   "revolute joints; writes <out>/urdf/walker.urdf and "
                                   "<out>/urdf/meshes/*.stl.")
    add_bom(u)
    add_out(u)
    add_json(u, help="print the files written and the links with their masses as JSON")
    u.set_defaults(func=cmd_urdf)

    r = sub.add_parser("ramp", help="3D MuJoCo walk on a thesis ramp or a constant slope",
                       description="Simulate the 3D model from the planar fixed point on ramp "
                                   "1, 2 or 3 (the thesis's ramps) or on a constant slope. Exit 1 "
                                   "if the walker falls.")
    r.add_argument("--ramp", type=int, choices=(1, 2, 3))
    r.add_argument("--slope-deg", type=number(Quantity.SLOPE_DEG),
                   help="constant incline [deg] (negative downhill)")
    add_steps(r, help="stop after N steps (constant slope default 20)")
    add_json(r, help="print the result as JSON")
    r.add_argument("--plot", metavar="FILE.png", help="plot thigh/shank angles and hip velocity")
    add_bom(r)
    r.set_defaults(func=cmd_ramp)
    register_compare3d(sub)


def cmd_compare3d(args) -> int:
    design = _design(args)
    try:
        opts = compare3d.CompareOptions(
            slopes_deg=tuple(args.slopes_deg) if args.slopes_deg else compare3d.DEFAULT_SLOPES_DEG,
            steps=args.steps, ramps=tuple(args.ramps))
    except ValueError as e:
        raise PdwError(str(e)) from e
    doc, png = compare3d.compare(design, opts, progress=not args.json)
    changed = compare3d.write(doc, png, Path(args.out))
    if args.json:
        sys.stdout.write(dumps_json(doc))
        return 0
    def rng(r):
        return "none" if r is None else f"{r[0]:g} … {r[1]:g} deg"
    def planar(x):
        return f"walks |λ| {x['max_abs_eigenvalue']:.2f}" if x["walks"] else x["outcome"]
    print(f"{'incline':>7} {'planar unilateral':>18} {'planar bilateral':>18} {'3D (MuJoCo)':>34}")
    for r in doc["rows"]:
        m = r["mujoco"]
        print(f"{r['slope_deg']:>7.2f} {planar(r['planar_unilateral']):>18} "
              f"{planar(r['planar_bilateral']):>18} {m['outcome'] + ' after ' + str(m['steps']):>34}")
    print(f"walks: planar unilateral {rng(doc['planar_unilateral_range_deg'])}, planar bilateral "
          f"{rng(doc['planar_bilateral_range_deg'])}, 3D {rng(doc['mujoco_range_deg'])}; "
          f"thesis Adams {rng(doc['thesis_adams_range_deg'])}")
    for rp in doc["ramps"]:
        w = rp.get("walked_deg")
        print(f"{rp['name']}: {rp['outcome']}; walked "
              f"{'none' if not w else f'{w[0]:g} … {w[1]:g} deg'}, fell at "
              f"{rp.get('fell_at_deg')}, settles within {rp.get('settle_steps_max')} steps")
    print(f"{len(changed)} file(s) written in {args.out}")
    return 0


def register_compare3d(sub) -> None:
    c = sub.add_parser("compare3d", help="3D (MuJoCo) vs planar walking envelope",
                       description="Per incline: the planar gait with the physical (unilateral) "
                                   "heel strike, with the thesis's bilateral one, and the 3D "
                                   "model's walk from the planar fixed point; then the thesis's "
                                   "ramps in 3D. Writes <out>/compare3d.json and compare3d.png "
                                   "(read by the report).")
    c.add_argument("--slopes-deg", type=number(Quantity.SLOPE_DEG), nargs="+", metavar="DEG",
                   help="inclines [deg] (default -0.5 ... -5.5 by 0.5)")
    add_steps(c, default=20, help="3D steps per incline (default 20)")
    c.add_argument("--ramps", type=int, nargs="*", choices=(1, 2, 3), default=[1, 2, 3], metavar="N",
                   help="thesis ramps to walk as well (default 1 2 3; none: --ramps)")
    add_json(c, help="print the document as JSON")
    add_bom(c)
    add_out(c)
    c.set_defaults(func=cmd_compare3d)

"""``pdw assembly``: the assembled robot's interference and declared fits.

    pdw assembly [--bom DIR] [--json] [--no-clearance] [--no-cache]

Every printed part (its generated mesh) and every bought part (its BOM primitive) placed as
``bom/assembly.yaml`` says, the robot at its zero pose: each pair of solids that intersects
is listed with its volume, each declared fit with its measured clearance. Then the parts
move along the design's gait at every required incline: the segments' parts are intersected
at its most bent poses (the swing knee most flexed, the thighs furthest apart), and the
least distance between the
inner and outer legs' parts and the swing foot's height above the slope, against the
thresholds of ``bom/targets.yaml``. Exit 1 when an undeclared pair intersects, a fit is
outside its band or a clearance is below its threshold, naming them. The results are kept
in the store (``.cache/pdw/assembly``) under the design's key, so a second run reads them.
"""

from __future__ import annotations

import json
import sys

from pipeline.assembly.interference import (INTERFERENCE_VOLUME_MM3, interference_report,
                                            report_document)
from pipeline.assembly.results import assembly_results
from pipeline.assembly.clearance import clearance_criteria
from pipeline.cli.args import add_bom, add_json, add_no_cache
from pipeline.core.errors import PdwError
from pipeline.design.build import compute


def register(sub) -> None:
    p = sub.add_parser("assembly", help="interference and fits of the assembled robot",
                       description="Place every part of bom/assembly.yaml, intersect every "
                                   "pair of solids (manifold3d) and measure the declared fits; "
                                   "exit 1 naming an undeclared intersection or a fit outside "
                                   "its band.")
    add_bom(p)
    add_json(p, help="print the JSON document (volumes mm^3, clearances mm)")
    add_no_cache(p)
    p.add_argument("--no-clearance", action="store_true",
                   help="only the interference at the zero pose (no gait, no clearances)")
    p.set_defaults(func=cmd_assembly)


def cmd_assembly(args) -> int:
    design = compute(args.bom)
    clearance, rows, moving = None, [], ()
    if args.no_clearance:
        r = interference_report(design)
    else:
        res = assembly_results(design, not args.no_cache)
        r = res.interference
        if res.no_gait is not None:
            raise PdwError(f"{res.no_gait}: the parts cannot be moved along the gait "
                           "(--no-clearance checks the interference alone)")
        clearance, moving = res.clearance, res.gait
        rows = clearance_criteria(clearance, design.bom.targets)
    moving_bad = [p for p in moving if not p.passed]
    if args.json:
        doc = report_document(r)
        if clearance is not None:
            doc["clearance"] = {**clearance.to_dict(), "criteria": [c.to_dict() for c in rows]}
            doc["gait_poses"] = [
                {"incline_deg": p.incline_deg, "stance": p.stance, "phase": p.phase,
                 "pose": p.what, "passed": p.passed,
                 "intersections": [{"a": x.a, "b": x.b, "volume_mm3": x.volume_mm3}
                                   for x in p.intersections],
                 "failed_fits": [{"inner": f.inner, "outer": f.outer,
                                  "clearance_mm": f.clearance_mm} for f in p.fits
                                 if not f.passed]} for p in moving]
        sys.stdout.write(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    else:
        print(f"{r.solids} placed solids, {r.pairs_checked} pairs with overlapping bounds "
              f"intersected; {len(r.point_masses)} point-mass line(s) have no solid")
        print(f"\nfits ({len(r.fits)}): diametral clearance [mm], < 0 interference")
        for f in r.fits:
            c = "no contact" if f.clearance_mm is None else f"{f.clearance_mm:+.3f}"
            verdict = "ok" if f.passed else "FAIL"
            print(f"  {verdict:4s} {f.kind.value:12s} {c:>10s} in [{f.band_mm[0]:+.2f}, "
                  f"{f.band_mm[1]:+.2f}]  {f.inner}  in  {f.outer}")
        print(f"\nundeclared intersections (> {INTERFERENCE_VOLUME_MM3:g} mm^3): "
              f"{len(r.intersections)}")
        for x in r.intersections:
            print(f"  {x.volume_mm3:10.1f} mm^3  {x.a}  x  {x.b}")
        if moving:
            print(f"\nbetween the segments at {len(moving)} poses of the gait (the swing "
                  f"knee most flexed, the thighs furthest apart; knees held at their stop): "
                  f"{len(moving_bad)} with an intersection or a fit out of band")
            for p in moving_bad:
                for x in p.intersections:
                    print(f"  {p.incline_deg:+.2f} deg, {p.stance} stance, phase "
                          f"{p.phase:.3f} ({p.what}): {x.volume_mm3:.1f} mm^3  {x.a}  x  {x.b}")
        if clearance is not None:
            print(f"\nclearance along the gait ({clearance.leg_samples} samples per step for "
                  f"the legs, {clearance.foot_samples} for the swing foot, refined):")
            for row in clearance.rows:
                print(f"  {row.incline_deg:+.2f} deg: legs {row.leg.distance_mm:.2f} mm "
                      f"({row.leg.inner_part} / {row.leg.outer_part}), swing foot "
                      f"{row.foot.clearance_mm:.2f} mm above the slope")
            for c in rows:
                verdict = "info" if c.passed is None else ("ok" if c.passed else "FAIL")
                print(f"  {verdict:4s} {c.name}: {c.value} (limit {c.limit})")
    low = [c for c in rows if c.passed is False]
    if r.passed and not low and not moving_bad:
        if not args.json:
            print("\nassembly: no interference" + ("" if clearance is None else
                                                   ", clearances above their limits"))
        return 0
    failed = ([f"{x.a} x {x.b}" for x in r.intersections]
              + [f"fit {f.inner} in {f.outer}" for f in r.failed_fits]
              + [f"{c.name} {c.value} (limit {c.limit})" for c in low]
              + [f"{x.a} x {x.b} at {p.incline_deg:g} deg phase {p.phase:.3f}"
                 for p in moving_bad for x in p.intersections])
    print(f"pdw assembly: {len(r.intersections)} undeclared intersection(s), "
          f"{len(r.failed_fits)} fit(s) outside their band, {len(moving_bad)} gait pose(s) "
          f"with an intersection, {len(low)} clearance(s) below their limit: "
          f"{'; '.join(failed[:6])}" + (" ..." if len(failed) > 6 else ""),
          file=sys.stderr)
    return 1

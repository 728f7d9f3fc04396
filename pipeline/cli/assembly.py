"""``pdw assembly``: the assembled robot's interference and declared fits.

    pdw assembly [--bom DIR] [--json]

Every printed part (its generated mesh) and every bought part (its BOM primitive) placed as
``bom/assembly.yaml`` says, the robot at its zero pose: each pair of solids that intersects
is listed with its volume, each declared fit with its measured clearance. Exit 1 when an
undeclared pair intersects or a fit is outside its band, naming them.
"""

from __future__ import annotations

import json
import sys

from pipeline.assembly.interference import (INTERFERENCE_VOLUME_MM3, interference_report,
                                            report_document)
from pipeline.cli.args import add_bom, add_json
from pipeline.design.build import compute


def register(sub) -> None:
    p = sub.add_parser("assembly", help="interference and fits of the assembled robot",
                       description="Place every part of bom/assembly.yaml, intersect every "
                                   "pair of solids (manifold3d) and measure the declared fits; "
                                   "exit 1 naming an undeclared intersection or a fit outside "
                                   "its band.")
    add_bom(p)
    add_json(p, help="print the JSON document (volumes mm^3, clearances mm)")
    p.set_defaults(func=cmd_assembly)


def cmd_assembly(args) -> int:
    design = compute(args.bom)
    r = interference_report(design)
    if args.json:
        sys.stdout.write(json.dumps(report_document(r), indent=2, sort_keys=True) + "\n")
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
    if r.passed:
        if not args.json:
            print("\nassembly: no interference")
        return 0
    failed = [f"{x.a} x {x.b}" for x in r.intersections] + \
        [f"fit {f.inner} in {f.outer}" for f in r.failed_fits]
    print(f"pdw assembly: {len(r.intersections)} undeclared intersection(s), "
          f"{len(r.failed_fits)} fit(s) outside their band: {'; '.join(failed[:6])}"
          + (" ..." if len(failed) > 6 else ""), file=sys.stderr)
    return 1

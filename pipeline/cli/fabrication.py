"""``pdw print``: can every printed part be printed, and what does it take?

    pdw print [--bom DIR] [--out DIR] [--json]

Builds the design of ``--bom`` and prints, per printed part, whether it fits the bed of
printed.yaml's ``printer:`` (a 90° turn about z allowed), the overhang area needing
support, the thinnest side wall and where it is, the thin places, and the filament (g, m)
and rough print time of one unit and of its BOM quantity; then the 3MF plates of each
print profile. ``--json`` prints the same as one document. Writes nothing: the 3MF files
are released with the other part files by ``make parts``; a note says when those in
``OUT/print/`` are missing or differ from this design's. Exit 1 naming every part that
does not fit the bed.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pipeline.cli.args import add_bom, add_json, add_out
from pipeline.core.atomic import dumps_json
from pipeline.core.units import GRAM_KG, MM
from pipeline.design.build import compute
from pipeline.fabrication import printability as pr
from pipeline.fabrication import threemf


def register(sub) -> None:
    p = sub.add_parser("print", help="printability of every printed part (bed, overhangs, "
                                     "thin walls, filament, rough time) and its 3MF plates",
                       description="Check every printed part of the design against the "
                                   "printer of printed.yaml: bed fit (90 deg turn allowed), "
                                   "overhang area needing support (faces more than 45 deg "
                                   "from vertical), thin walls, filament and a rough print "
                                   "time; list the 3MF plates of each print profile. Writes "
                                   "nothing. Exit 1 if a part does not fit the bed.")
    add_bom(p)
    add_out(p, help="the output folder whose print/*.3mf are compared with this design's "
                    "(default: generated/)")
    add_json(p, help="print the printability document as JSON")
    p.set_defaults(func=cmd_print)


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.2f}"


def _wall(w: pr.Walls) -> str:
    if w.thinnest_mm is None:
        return f"> {pr.PROBE_MM:g}"
    x, y, z = w.thinnest_at_mm
    return f"{w.thinnest_mm:5.2f} @ ({x:6.1f}, {y:6.1f}, {z:5.1f})"


def table(results: dict[str, pr.PartPrintability], printer) -> str:
    """The printability table (text)."""
    ux, uy, uz = (u / MM for u in printer.usable_m)
    lines = [f"printer {printer.name!r}: bed {' x '.join(f'{b / MM:g}' for b in printer.bed_m)}"
             f" mm, usable {ux:g} x {uy:g} x {uz:g} mm inside a {printer.margin_m / MM:g} mm "
             f"margin; filament {printer.filament_diameter_m / MM:g} mm",
             f"support: downward faces more than {pr.SUPPORT_ANGLE_DEG:g} deg from vertical "
             f"(bed faces excluded); thin: a side wall under {pr.WALL_LINES} line widths, a "
             f"skin under {pr.SKIN_LAYERS} layer height; walls in mm, part frame",
             f"filament and time per unit; time is rough (volume / (line width x layer height "
             f"x {printer.print_speed_m_s / MM:g} mm/s))", "",
             f"{'part':<24} {'qty':>3} {'bed':<6} {'size x y z [mm]':<20} {'overhang':>9} "
             f"{'thinnest wall @ (x, y, z)':<33} {'thin':>4} {'g':>7} {'m':>6} {'h':>5}",
             f"{'':<24} {'':>3} {'':<6} {'':<20} {'[mm2]':>9}"]
    for name, r in sorted(results.items()):
        bed = "NO" if not r.fits else ("turn" if r.bed.turned else "yes")
        size = " x ".join(f"{s:.1f}" for s in r.bed.size_mm)
        f = r.filament
        lines.append(f"{name:<24} {r.quantity:>3} {bed:<6} {size:<20} {r.overhang_mm2:>9.0f} "
                     f"{_wall(r.walls):<33} {len(r.walls.thin):>4} {f.mass_kg / GRAM_KG:>7.1f} "
                     f"{f.length_m:>6.2f} {_hours(f.rough_time_s):>5}")
        for t in r.walls.thin:
            x, y, z = t.location_mm
            lines.append(f"{'':<4}thin {t.kind.value}: {t.thickness_mm:.2f} mm (limit "
                         f"{t.limit_mm:.2f}) at ({x:.1f}, {y:.1f}, {z:.1f})")
    total = [r.total for r in results.values()]
    lines.append(f"all copies: {sum(r.quantity for r in results.values())} prints, "
                 f"{sum(t.mass_kg for t in total) / GRAM_KG:.0f} g, "
                 f"{sum(t.length_m for t in total):.1f} m of filament, about "
                 f"{_hours(sum(t.rough_time_s for t in total))} h (rough)")
    return "\n".join(lines)


def _plates_doc(plates: dict[str, list[threemf.Plate]]) -> dict[str, list[str]]:
    return {threemf.plate_path(profile, p.number, len(ps)): [c.name for c in p.copies]
            for profile, ps in plates.items() for p in ps}


def _stale(out: Path, files: dict[str, bytes]) -> list[str]:
    """The 3MF files of ``files`` missing or different in ``out``, and extra ones there."""
    differ = [rel for rel, data in sorted(files.items())
              if not (out / rel).is_file() or (out / rel).read_bytes() != data]
    folder = out / threemf.THREEMF_DIR
    extra = sorted(f"{threemf.THREEMF_DIR}/{p.name}" for p in folder.glob("*.3mf")
                   if f"{threemf.THREEMF_DIR}/{p.name}" not in files) if folder.is_dir() else []
    return differ + extra


def cmd_print(args) -> int:
    design = compute(args.bom, progress=False)
    results = pr.printability(design)
    printer = design.bom.printer
    bad = pr.not_fitting(results)
    plates = {} if bad else threemf.plates(design)
    if args.json:
        doc = pr.printability_document(results, printer)
        doc["plates"] = _plates_doc(plates)
        sys.stdout.write(dumps_json(doc))
    else:
        print(table(results, printer))
        if plates:
            print("\n3MF plates (PrusaSlicer and OrcaSlicer per-object settings of the "
                  "profile):")
            for path, copies in _plates_doc(plates).items():
                print(f"  {path}: {len(copies)} copies")
    if bad:
        for name in bad:
            s = results[name].bed.size_mm
            print(f"pdw print: part {name!r} ({s[0]:.1f} x {s[1]:.1f} x {s[2]:.1f} mm) does not "
                  f"fit the bed of printer {printer.name!r} (usable "
                  f"{' x '.join(f'{u / MM:g}' for u in printer.usable_m)} mm), even turned 90 "
                  "deg about z", file=sys.stderr)
        return 1
    stale = _stale(Path(args.out), threemf.threemf_files(design))
    if stale:
        print(f"note: the 3MF files in {args.out} are missing or differ from this design's "
              f"({', '.join(stale)}); `make parts` writes them", file=sys.stderr)
    return 0


__all__ = ["cmd_print", "register", "table"]

"""``pdw report``: the design report (generated/report.html and generated/report.md).

    pdw report [--bom DIR] [--out DIR] [--maps DIR] [--build] [--no-gait] [--no-thumbnails]
               [--timestamp TEXT]

Uses cached stability maps only (``pdw maps`` computes them) and says when they are stale
or missing; the work is done by :mod:`pipeline.report.render`.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from pipeline.core.errors import PdwError

REPO_ROOT = Path(__file__).resolve().parents[2]


def register(sub) -> None:
    p = sub.add_parser("report", help="write the design report (generated/report.html, .md)",
                       description="Verdict, what changed since the previous report, BOM, "
                                   "segments and parameters, stability (cached maps, design "
                                   "gait), stress, parts and provenance, as one self-contained "
                                   "HTML file and a Markdown file.")
    p.add_argument("--bom", type=Path, default=REPO_ROOT / "bom", metavar="DIR",
                   help="BOM directory (default: bom/)")
    p.add_argument("--out", type=Path, default=REPO_ROOT / "generated", metavar="DIR",
                   help="generated/ directory to report on and write into")
    p.add_argument("--maps", type=Path, default=None, metavar="DIR",
                   help="maps directory (default: OUT/maps)")
    p.add_argument("--build", action="store_true",
                   help="run `pdw parts` first (the files it replaces are the 'previous build' "
                        "when no earlier report exists)")
    p.add_argument("--no-gait", action="store_true", help="skip the gait sweep and walk plots")
    p.add_argument("--no-thumbnails", action="store_true", help="skip rendering part thumbnails")
    p.add_argument("--gait-step", type=float, default=1.0, metavar="DEG",
                   help="incline spacing of the design-gait sweep (default 1 deg; at most "
                        "0.5 deg on the required inclines)")
    p.add_argument("--timestamp", metavar="TEXT",
                   help="the report's timestamp line (default: now, UTC)")
    p.set_defaults(func=cmd_report)


def cmd_report(args) -> int:
    import time

    from pipeline.report.render import ReportOptions, _previous_values, write_report

    t0 = time.perf_counter()
    if not Path(args.bom).is_dir():
        raise PdwError(f"BOM directory {args.bom} does not exist")
    if args.gait_step <= 0:
        raise PdwError(f"--gait-step must be > 0, got {args.gait_step}")
    previous = None
    if args.build:
        from pipeline.design.build import build

        previous = _previous_values(Path(args.out))
        build(args.bom, args.out, progress=False)
    argv = sys.argv[1:] if Path(sys.argv[0]).name == "pdw" else ["report"]
    opts = ReportOptions(bom_dir=Path(args.bom), out_dir=Path(args.out), maps_dir=args.maps,
                         gait=not args.no_gait, gait_step_deg=args.gait_step,
                         thumbnails=not args.no_thumbnails,
                         command="pdw " + " ".join(shlex.quote(a) for a in argv),
                         timestamp=args.timestamp)
    rep = write_report(opts, previous)
    v = rep.data["verdict"]
    print(f"walking envelope {v['envelope']}, stress {v['stress']}; "
          f"{len(v['failed'])} failed criteria")
    print(f"maps: {rep.data['maps']['status']}")
    if rep.data["maps"].get("n_stale") or rep.data["maps"].get("n_missing"):
        print("note: some maps are stale or missing; run `pdw maps` to refresh them",
              file=sys.stderr)
    print(f"changes: {rep.data['changes']['status']}")
    for p in rep.paths:
        print(f"wrote {p}")
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0

"""Edit → `make parts`: the wall time of `make parts` (build, gate, release, report) after a
mass-only edit of the BOM.

    .venv/bin/python benchmarks/bench_make_parts.py [--edit mass|none] [--separate]
                                                    [--repeat N]

bom/ and generated/ are copied to a temporary folder and a temporary cache root
($PDW_CACHE_DIR) is seeded as in bench_regate.py (the parts, unit-load stress solutions,
zero-pose interference and wall checks of the current cache, those of bom/ computed first
when missing), with
the report figures: the cache knows the design before the edit and nothing of the edit.
The edit is bench_regate's mass-only one (the hip weight × 1.1): no part is rebuilt, every FEA
case is the cached unit-load solution × the new fall load, the margins are searched and the
probability of walking is sampled for the edited design. Then the command `make parts` runs
(what a user waits for, process start and imports included):

    pdw parts --report --bom B --out G    build, gate, release (or candidate/), report

``--separate`` times instead the two commands one after the other, as separate processes (the
report then reads the gate result pdw parts stored):

    pdw parts  --bom B --out G     build, gate, release (or candidate/)
    pdw report --bom B --out G     the report

``--edit none`` times the same with the unedited BOM (everything reused); ``--repeat N`` makes
N runs one after the other and prints their median and range. Prints the figures,
with the host's speed just before and after: the CPU time of a fixed pure-Python loop
(:func:`host_reference_s`; the lower, the faster). The machine is a virtual one whose speed
varies by up to a factor of several from minute to minute (the loop took 1.1 to 5.4 s in one
day), and the figure follows it: compare runs made next to each other, at similar
references.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_regate import MASS_EDIT, seed  # noqa: E402

from pipeline.core.store import CACHE_ENV, default_root  # noqa: E402
from pipeline.design.build import CANDIDATE_DIR  # noqa: E402
from pipeline.report.figures import FIGURE_KIND  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PDW = Path(sys.executable).with_name("pdw")


def host_reference_s(n: int = 20_000_000) -> float:
    """CPU seconds of ``n`` iterations of a multiply-add loop in pure Python: how fast the
    host runs this process now."""
    t0 = time.process_time()
    s = 0
    for i in range(n):
        s += i * i
    return time.process_time() - t0


def run(argv: list[str], env: dict) -> tuple[float, int]:
    t0 = time.perf_counter()
    r = subprocess.run([str(PDW), *argv], env=env, cwd=REPO, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        sys.exit(f"pdw {' '.join(argv)} failed ({r.returncode}):\n{r.stderr}")
    return dt, r.returncode


def timed_run(args) -> tuple[float, float | None, int, float, float]:
    """One run on fresh copies of bom/, generated/ and the seeded cache: (``make parts`` s,
    ``pdw report`` s with ``--separate`` else None, exit code, host reference before and
    after). The cache root of the environment is left as it was (:func:`seed` points
    $PDW_CACHE_DIR at its copy)."""
    saved = os.environ.get(CACHE_ENV)
    try:
        return _timed_run(args)
    finally:
        if saved is None:
            os.environ.pop(CACHE_ENV, None)
        else:
            os.environ[CACHE_ENV] = saved


def _timed_run(args) -> tuple[float, float | None, int, float, float]:
    with tempfile.TemporaryDirectory(prefix="pdw-bench-make-parts-") as tmp:
        tmp = Path(tmp)
        bom, gen = tmp / "bom", tmp / "generated"
        shutil.copytree(REPO / "bom", bom)
        shutil.copytree(REPO / "generated", gen, ignore=shutil.ignore_patterns(CANDIDATE_DIR))
        figures = default_root() / FIGURE_KIND
        cache = seed(tmp, os.cpu_count() or 1)
        if figures.is_dir():
            shutil.copytree(figures, cache / FIGURE_KIND)
        if args.edit == "mass":
            MASS_EDIT.apply(bom)
        env = dict(os.environ, **{CACHE_ENV: str(cache)})
        where = ["--bom", str(bom), "--out", str(gen)]
        before = host_reference_s()
        if args.separate:
            t_parts, rc = run(["parts", *where], env)
            t_report, _ = run(["report", *where], env)
            t_make = t_parts + t_report
        else:
            t_make, rc = run(["parts", "--report", *where], env)
            t_report = None
        after = host_reference_s()
    return t_make, t_report, rc, before, after


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edit", choices=("mass", "none"), default="mass")
    ap.add_argument("--separate", action="store_true",
                    help="time `pdw parts` and `pdw report` as two processes")
    ap.add_argument("--repeat", type=int, default=1, metavar="N",
                    help="N runs one after the other, each from fresh copies; the median "
                         "and the range with the figures")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    label = MASS_EDIT.label if args.edit == "mass" else "no edit"
    print(f"{label}; {os.cpu_count()} cores")
    what = ("pdw parts, then pdw report" if args.separate else
            "pdw parts --report (build, gate, release, report)")
    figures = []
    for i in range(args.repeat):
        t_make, t_report, rc, before, after = timed_run(args)
        figures.append(t_make)
        verdict = "released" if rc == 0 else "gate failed: candidate/"
        report = "" if t_report is None else f" (pdw report {t_report:.1f} s)"
        print(f"  run {i + 1}: make parts {t_make:6.1f} s{report}   ({what}; {verdict}); "
              f"host reference {before:.2f} s before, {after:.2f} s after", flush=True)
    if args.repeat > 1:
        print(f"  make parts: median {statistics.median(figures):.1f} s, "
              f"{min(figures):.1f}-{max(figures):.1f} s over {args.repeat} runs")
    print("  (host reference: the fixed loop's CPU time; the lower, the faster the host)")


if __name__ == "__main__":
    main()

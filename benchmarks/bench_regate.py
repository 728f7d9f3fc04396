"""Edit → verdict: the time from a BOM edit to the stress verdict (and ``pdw check``'s).

    .venv/bin/python benchmarks/bench_regate.py [--jobs N] [--check] [--geometry PART]
                                                [--mass-only]

bom/ is copied to a temporary folder, and a temporary cache root ($PDW_CACHE_DIR) is seeded
with the parts, unit-load stress solutions, zero-pose interference and wall checks of the
current cache (those of the unmodified design are computed first, untimed, when the cache
lacks them). Each edit then runs on a
fresh copy of that seeded cache, so the cache knows the design before the edit and nothing
of the edit ("cold for that change"):

(a) mass only: the hip weight's ``mass_g`` in bought.yaml × 1.1. The fall load changes, no
    geometry does: every FEA case is the cached unit-load solution × the new load.
(b) geometry: one printed part's dimension × 1.1 (``--geometry``: the sole's width, default,
    or the outer knee piece's body length). That part is rebuilt and its FEA case solved.

Timed: ``pipeline.design.build.compute`` (the design) + ``pipeline.strength.stress.run`` (the
verdict), and the FEA solves counted (new entries of the stress store). With ``--check``
also ``pdw check --bom DIR --json`` through ``pipeline.cli.main``, first with ``--no-robust``
(the walking envelope, the margins and stress), then the whole gate, whose probability of
walking is sampled anew for the edited design (the seeded cache knows neither the edited
walker's maps nor its robustness result; each check runs on its own fresh copy of it, so
the whole gate's figure is the first check after the edit): sequentially, in looks of 64,
128, 256 and 512 samples on the required inclines, stopping once the verdict is settled
(``pipeline.stability.robust.stop_at_look``); the robust row's samples and stop are printed.
``--mass-only`` leaves out the geometry edit. Prints the figures only.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import shutil
import tempfile
import time
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

from pipeline.assembly.results import ASSEMBLY_KIND, stored_interference
from pipeline.cli import main as pdw
from pipeline.core.store import CACHE_ENV, Store, default_root
from pipeline.design.build import compute
from pipeline.fabrication.printability import WALLS_KIND, printability
from pipeline.stability.envelope import ROBUST_CRITERION
from pipeline.strength import stress, stresscache

REPO = Path(__file__).resolve().parents[1]
BOM = REPO / "bom"
# the kinds whose entries may serve an edited design: the parts and unit-load solutions
# (by geometry) and the assembly's (its zero-pose interference is keyed by geometry; the
# rest by the whole BOM, so an edit never finds them)
SEEDED_KINDS = ("parts", stresscache.KIND, ASSEMBLY_KIND, WALLS_KIND)


@dataclass(frozen=True)
class Edit:
    """A regex substitution in one BOM file (``count=1``; must change the file)."""

    label: str
    file: str
    pattern: str
    replacement: str

    def apply(self, bom_dir: Path) -> None:
        p = bom_dir / self.file
        text = p.read_text()
        new, n = re.subn(self.pattern, self.replacement, text, count=1, flags=re.M)
        if n != 1 or new == text:
            raise SystemExit(f"edit {self.label!r}: pattern not found in {p}")
        p.write_text(new)


MASS_EDIT = Edit("mass only: hip_weight mass_g 797 -> 876.7 (x1.1)", "bought.yaml",
                 r"^(  hip_weight:(?:\n    .*)*?\n    mass_g: )797$", r"\g<1>876.7")
GEOMETRY_EDITS = {
    "sole": Edit("geometry: sole width_mm 16 -> 17.6 (x1.1)", "printed.yaml",
                 r"^(  sole:(?:\n    .*)*?\n    params: \{width_mm: )16\}", r"\g<1>17.6}"),
    "knee_joint_shank_outer": Edit(
        "geometry: knee_joint_shank_outer body_length_mm 45 -> 49.5 (x1.1)", "printed.yaml",
        r"^(  knee_joint_shank_outer:(?:\n    .*)*?\n    params: \{variant: outer, "
        r"body_length_mm: )45,", r"\g<1>49.5,"),
}


def copy_cache(src: Path, dst: Path) -> None:
    """The entries (files) of the seeded kinds of cache root ``src`` into ``dst``."""
    for kind in SEEDED_KINDS:
        (dst / kind).mkdir(parents=True, exist_ok=True)
        if (src / kind).is_dir():
            for p in (src / kind).iterdir():
                if p.is_file():
                    shutil.copy2(p, dst / kind / p.name)


def stress_entries(root: Path) -> int:
    return sum(1 for _ in (root / stresscache.KIND).glob("*.json"))


def seed(tmp: Path, jobs: int) -> Path:
    """A cache root holding the current cache's entries and the unmodified design's."""
    root = tmp / "seed"
    copy_cache(default_root(), root)
    os.environ[CACHE_ENV] = str(root)
    before = stress_entries(root)
    t0 = time.perf_counter()
    design = compute(BOM, progress=False)
    stress.run(design, jobs=jobs)
    added = stress_entries(root) - before
    if added:
        print(f"warm-up (untimed): {added} unit-load solutions of bom/ computed in "
              f"{time.perf_counter() - t0:.1f} s")
    stored_interference(design, Store(ASSEMBLY_KIND))   # bom/'s zero pose, if not there
    printability(design)                                # and its parts' wall checks
    return root


def regate(edit: Edit, tmp: Path, seeded: Path, jobs: int, check: bool) -> None:
    work = tmp / re.sub(r"\W+", "_", edit.label)[:40]
    bom_dir = work / "bom"
    shutil.copytree(BOM, bom_dir)
    edit.apply(bom_dir)
    cache = work / "cache"
    copy_cache(seeded, cache)
    os.environ[CACHE_ENV] = str(cache)
    before = stress_entries(cache)
    t0 = time.perf_counter()
    design = compute(bom_dir, progress=False)
    t1 = time.perf_counter()
    rep = stress.run(design, jobs=jobs)
    t2 = time.perf_counter()
    solves = stress_entries(cache) - before
    w = rep.weakest
    print(f"{edit.label}\n  design {t1 - t0:6.2f} s + stress {t2 - t1:6.2f} s = "
          f"{t2 - t0:6.2f} s to the stress verdict ({'pass' if rep.passed else 'FAIL'}, "
          f"F = {rep.load_n:.2f} N, min SF {w.safety_factor:.2f} {w.case}); "
          f"{solves} FEA mesh solves")
    if check:
        # the envelope, margins and stress first, then the whole gate: the probability of
        # walking of the edited design is sampled anew (in looks, the required inclines)
        for i, extra in enumerate((["--no-robust"], [])):
            # each on a fresh copy of the seeded cache: the whole gate is timed cold for the
            # edit (the margins of the run before are not reused), as a first check would be
            fresh = work / f"cache-check{i}"
            copy_cache(seeded, fresh)
            os.environ[CACHE_ENV] = str(fresh)
            out, err = io.StringIO(), io.StringIO()
            t0 = time.perf_counter()
            with redirect_stdout(out), redirect_stderr(err):
                rc = pdw(["check", "--bom", str(bom_dir), "--json", *extra])
            dt = time.perf_counter() - t0
            print(f"  pdw check --bom DIR {' '.join(extra):11s}: {dt:6.2f} s, exit {rc}")
            try:
                doc = json.loads(out.getvalue())
            except ValueError:
                for line in (out.getvalue() + err.getvalue()).strip().splitlines()[-3:]:
                    print(f"    | {line}")
                continue
            for row in doc.get("criteria", []):
                if row["criterion"] == ROBUST_CRITERION:
                    print(f"    | {row['criterion']}: {row['value']}, "
                          f"{'pass' if row['passed'] else 'FAIL'}")
                    print(f"    | {row['detail'].split(';')[0]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="FEA worker processes (default 2)")
    ap.add_argument("--check", action="store_true", help="also time pdw check --bom DIR")
    ap.add_argument("--geometry", choices=sorted(GEOMETRY_EDITS), default="sole",
                    help="the printed part of the geometry edit (default: sole)")
    ap.add_argument("--mass-only", action="store_true", help="only the mass-only edit")
    a = ap.parse_args()
    env = {CACHE_ENV: os.environ.get(CACHE_ENV)}
    try:
        with tempfile.TemporaryDirectory(prefix="pdw-bench-regate-") as tmp:
            seeded = seed(Path(tmp), a.jobs)
            for edit in (MASS_EDIT,) + (() if a.mass_only else (GEOMETRY_EDITS[a.geometry],)):
                regate(edit, Path(tmp), seeded, a.jobs, a.check)
    finally:
        for k, v in env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


if __name__ == "__main__":
    main()

"""`pdw assembly` cold and warm: the interference at the zero pose, the intersections at the
gait's most bent poses and the clearances along the gait, for the default design.

    .venv/bin/python benchmarks/bench_assembly.py

Runs the command three times as a user would (process start and imports included):
``--no-cache`` (cold: nothing of the assembly stored; the numba kernels of the gait come
from numba's own cache when it has them), then twice with an empty assembly store (the
first computes and stores, the second reads back). The parts come from the part cache in
every run. Prints the wall times.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_regate import copy_cache  # noqa: E402

from pipeline.core.store import CACHE_ENV, default_root  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PDW = REPO / ".venv" / "bin" / "pdw"


def timed(args: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([str(PDW), "assembly", "--json", *args], check=True, env=env,
                   stdout=subprocess.DEVNULL, cwd=REPO)
    return time.perf_counter() - t0


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="pdw-bench-assembly-") as tmp:
        root = Path(tmp) / "cache"
        copy_cache(default_root(), root)       # the parts (no assembly entries)
        env = {**os.environ, CACHE_ENV: str(root)}
        cold = timed(["--no-cache"], env)
        first = timed([], env)
        warm = timed([], env)
    print(f"pdw assembly, default design, {os.cpu_count()} cores:")
    print(f"  cold (--no-cache)          {cold:6.1f} s")
    print(f"  first run (computes, stores) {first:4.1f} s")
    print(f"  warm (read back)           {warm:6.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

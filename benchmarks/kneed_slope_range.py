"""Incline range of the nominal kneed walker with the thesis's bilateral heel strike (the
source of ``kneed_guesses.BILATERAL_STATES``): continuation in slope (0.1° steps,
0 … −6°) from its −2° fixed point (``find_slope_range``). Prints each slope's outcome,
max|λ|, step period/length and the fixed point. Run: ``python benchmarks/kneed_slope_range.py
[compliant|plastic]`` (about 1 min)."""

import math
import sys

import numpy as np

from pipeline.model import thesis_nominal
from pipeline.dynamics.gait import find_slope_range
from pipeline.dynamics.kneed import KneedWalker


def main(knee: str = "compliant") -> None:
    w = KneedWalker(thesis_nominal(), knee=knee, heel_strike="bilateral")
    slopes = [math.radians(-0.1 * i) for i in range(60, -1, -1)]   # −6° … 0°, ascending
    seed = min(range(len(slopes)), key=lambda i: abs(slopes[i] - math.radians(-2.0)))
    sr = find_slope_range(w, slopes, w.default_guess(slopes[seed]), seed_order=[seed],
                          settle_steps=20)
    for s, g in zip(sr.slopes, sr.gaits):
        if g is None:
            continue
        line = f"{math.degrees(s):6.2f}° {g.outcome.value:15s}"
        if g.state is not None:
            line += (f" stable={g.stable} max|λ|={g.max_abs_eigenvalue:.3f} T={g.step_period:.4f} s"
                     f" L={g.step_length:.4f} m x*={np.array2string(g.state, precision=5)}")
        else:
            line += f" {g.reason}"
        print(line)
    for stable in (True, False):
        iv = sr.interval(stable_only=stable)
        print("stable" if stable else "walking", None if iv is None else
              tuple(round(math.degrees(v), 2) for v in iv))


if __name__ == "__main__":
    main(*sys.argv[1:2])

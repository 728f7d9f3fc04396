"""Starting states of the planar kneed walker: thesis Table 3-1 and nominal fixed points.

The tables hold period-one fixed points of the nominal walker (``thesis_nominal()``,
compliant knee, rtol 1e-9) per heel-strike convention, as section states (8,)
(:data:`pipeline.dynamics.kneed_model.STATE_NAMES`) at slopes in degrees; the two
conventions' gaits have different basins (a bilateral state does not start a
unilateral gait), so each has its own table (docs/kneed_model.md).
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.model import TABLE_3_1
from pipeline.dynamics.kneed_model import HeelStrike


def table_3_1_state() -> np.ndarray:
    """Thesis Table 3-1 as a section state (8,): right leg = stance, in our coordinates
    (the thesis angles map one to one: θU, θK, ψU, ψK and their rates)."""
    t = TABLE_3_1
    keys = ("theta_U", "theta_K", "psi_U", "psi_K")
    return np.array([t[k][0] for k in keys] + [t[k][1] for k in keys])


# Nominal fixed points with the bilateral heel strike (thesis_nominal(), its foot arc ±ε,
# compliant knee, rtol 1e-9): slope [deg] -> section state; see docs/kneed_model.md
# (regenerate with benchmarks/kneed_slope_range.py; -1.30 from a 40-step walk, the rest
# by continuation).
BILATERAL_SLOPES_DEG = np.array([-1.30, -1.50, -1.80, -2.00, -2.20, -2.40, -2.60])
BILATERAL_STATES = np.array([
    [0.113795, 0.017468, -0.304783, 0.017468, -0.887650, 0.000000, 1.766039, -4.736486],
    [0.127873, 0.017463, -0.318856, 0.017463, -0.942744, 0.000000, 2.002355, -5.248120],
    [0.146700, 0.017467, -0.337688, 0.017467, -1.014851, 0.000000, 2.328235, -5.944108],
    [0.158130, 0.017470, -0.349120, 0.017470, -1.057517, 0.000000, 2.530041, -6.369979],
    [0.168880, 0.017473, -0.359873, 0.017473, -1.096718, 0.000000, 2.721550, -6.770663],
    [0.179076, 0.017476, -0.370071, 0.017476, -1.132970, 0.000000, 2.903988, -7.149330],
    [0.188806, 0.017478, -0.379803, 0.017478, -1.166667, 0.000000, 3.078269, -7.508368],
])


# Nominal fixed points with the unilateral heel strike and the printed foot arc ±0.5 rad
# (thesis_nominal().with_values({"foot_arc": 0.5}), compliant knee, rtol 1e-9), by
# continuation in slope from benchmarks/unilateral_search.py's seed at -1.2 deg.
UNILATERAL_SLOPES_DEG = np.array([-0.80, -1.00, -1.20, -1.50, -2.00, -2.50, -3.00, -3.50,
                                  -4.00, -4.50])
UNILATERAL_STATES = np.array([
    [0.120017, 0.017490, -0.311024, 0.017490, -0.950983, 0.000000, -0.401378, -1.040818],
    [0.144079, 0.017474, -0.335072, 0.017474, -1.048662, 0.000000, -0.338953, -1.326589],
    [0.163853, 0.017475, -0.354847, 0.017475, -1.126974, 0.000000, -0.265342, -1.594972],
    [0.188503, 0.017479, -0.379501, 0.017479, -1.222032, 0.000000, -0.144135, -1.973522],
    [0.221386, 0.017487, -0.412391, 0.017487, -1.344301, 0.000000, 0.070816, -2.557871],
    [0.247981, 0.017492, -0.438990, 0.017492, -1.439210, 0.000000, 0.291373, -3.099938],
    [0.270559, 0.017496, -0.461571, 0.017496, -1.516577, 0.000000, 0.512975, -3.610823],
    [0.290378, 0.017498, -0.481392, 0.017498, -1.581306, 0.000000, 0.734496, -4.098154],
    [0.308248, 0.017501, -0.499265, 0.017501, -1.636030, 0.000000, 0.956336, -4.567842],
    [0.324720, 0.017502, -0.515738, 0.017502, -1.682274, 0.000000, 1.179215, -5.024192],
])


def guess_from_table(slope: float, slopes_deg: np.ndarray, states: np.ndarray) -> np.ndarray:
    """The section state (8,) at ``slope`` [rad] interpolated linearly, per component, in a
    table of fixed points ``states`` (m, 8) at ``slopes_deg`` (m,) [deg]; clamped to the
    table's range."""
    d = math.degrees(slope)
    if slopes_deg.size == 1:
        return states[0].copy()
    order = np.argsort(slopes_deg)
    return np.array([np.interp(d, slopes_deg[order], states[order, j]) for j in range(8)])


def default_guess(heel_strike: HeelStrike, slope: float) -> np.ndarray:
    """A starting state (8,) for a gait search at ``slope`` [rad]: the nominal walker's
    fixed points under the convention ``heel_strike`` (:func:`guess_from_table`)."""
    if HeelStrike(heel_strike) is HeelStrike.BILATERAL:
        return guess_from_table(slope, BILATERAL_SLOPES_DEG, BILATERAL_STATES)
    return guess_from_table(slope, UNILATERAL_SLOPES_DEG, UNILATERAL_STATES)

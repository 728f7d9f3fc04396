"""The design's planar gait as motions of the segments: one recorded step per stance leg.

At an incline the design's period-one gait is found by Newton's method from the walker's
default guess (:func:`pipeline.dynamics.gait.newton_fixed_point`, the same kneed walker and
default options as ``pdw gait``; the gait of :mod:`pipeline.stability.sweep` to within
the integration tolerance), and one stride (two steps: outer leg in stance, then inner)
is walked from it with the trajectory recorded. A step's ``phase`` is t / T_step in [0, 1]
(0: just after heel strike, 1: the next heel strike), the configuration between recorded
samples a cubic Hermite interpolation of q and q̇ (the integrator's own samples, at most
~10 ms apart).

The required inclines (:func:`required_inclines_deg`) are ``bom/targets.yaml``'s
``walk_incline_deg`` interval on a grid of at most :data:`REQUIRED_STEP_DEG`, ends kept
(the grid :mod:`pipeline.stability.sweep` puts on them).
"""

from __future__ import annotations

import functools

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from pipeline.core.errors import PdwError
from pipeline.design.bom.targets import REQUIRED_STEP_DEG, required_inclines_deg
from pipeline.dynamics.gait import newton_fixed_point, walks
from pipeline.dynamics.kneed import KneedWalker
from pipeline.dynamics.outcomes import Outcome
from pipeline.model import PlanarWalker

STRIDE_STANCES = ("outer", "inner")


@dataclass(frozen=True, eq=False)
class StepMotion:
    """One recorded step of the gait.

    Attributes
    ----------
    slope_rad : float
    stance : str
        The planar leg in stance (slot 1 of ``q``).
    t_s : ndarray, shape (n,)
        Sample times from the step's start [s] (strictly increasing).
    q, qd : ndarray, shape (n, 6)
        Configuration [m, rad] and its rate [m/s, rad/s] in the slope frame.
    period_s : float
        The step's duration [s].
    """

    slope_rad: float
    stance: str
    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    period_s: float

    def q_at(self, phase) -> np.ndarray:
        """q (6,) at ``phase`` (scalar) or (m, 6) at phases (m,) in [0, 1]."""
        ph = np.clip(np.asarray(phase, dtype=float), 0.0, 1.0)
        spline = CubicHermiteSpline(self.t_s, self.q, self.qd, axis=0)
        return spline(ph * self.t_s[-1])


def _motion(tr, slope: float, stance: str, period: float) -> StepMotion:
    t = np.asarray(tr.t, dtype=float) - float(tr.t[0])
    keep = np.concatenate([np.diff(t) > 0, [True]])   # a repeated time: keep the later
    t, q, qd = t[keep], np.asarray(tr.q)[keep], np.asarray(tr.qd)[keep]
    return StepMotion(slope, stance, t, q, qd, float(period))


@functools.lru_cache(maxsize=16)
def gait_motions(walker: PlanarWalker, slope_rad: float) -> tuple[StepMotion, StepMotion]:
    """The gait's stride at ``slope_rad``: (outer-stance step, inner-stance step); kept for
    the last few walkers and slopes (the clearances, the interference along the gait and
    the assembly model of one run share them; do not mutate the arrays).

    Raises
    ------
    PdwError
        No period-one gait of the walker converges near its default guess there, or the
        stride from it does not complete.
    """
    model = KneedWalker(walker)
    nr = newton_fixed_point(model, model.default_guess(slope_rad), slope_rad, tol=1e-10)
    if not nr.converged:
        raise PdwError(f"no period-one gait of the design at "
                       f"{math.degrees(slope_rad):.2f} deg ({nr.stop.value})")
    w = walks(model, nr.x, slope_rad, len(STRIDE_STANCES), record=True,
              first_stance=STRIDE_STANCES[0])
    if w.outcome is not Outcome.STEP or len(w.trajectories) != len(STRIDE_STANCES):
        raise PdwError(f"the gait at {math.degrees(slope_rad):.2f} deg does not complete a "
                       f"stride ({w.outcome.value})")
    return tuple(_motion(tr, slope_rad, st, r.t_step)
                 for tr, st, r in zip(w.trajectories, w.stance, w.steps))


__all__ = ["REQUIRED_STEP_DEG", "STRIDE_STANCES", "StepMotion", "gait_motions",
           "required_inclines_deg"]

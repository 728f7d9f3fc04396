"""Helpers shared by the models integrated with scipy ``solve_ivp`` (simplest, compass)."""

from __future__ import annotations

import numpy as np

from pipeline.dynamics.outcomes import Trajectory


def sample_dense(sol, ts: list, ys: list, n: int = 120) -> None:
    """Append ``n`` evenly spaced samples of a dense ``solve_ivp`` solution (end included)."""
    t = np.linspace(sol.t[0], sol.t[-1], n) if sol.sol is not None else sol.t
    ts.append(t)
    ys.append(sol.sol(t).T if sol.sol is not None else sol.y.T)


def two_angle_trajectory(ts: list, ys: list, names: tuple[str, str]) -> Trajectory:
    """Join sampled pieces of a 4-state (two angles, two rates) model into a Trajectory."""
    t = np.concatenate(ts) if ts else np.zeros(0)
    y = np.concatenate(ys) if ys else np.zeros((0, 4))
    return Trajectory(t=t, q=y[:, :2], qd=y[:, 2:], names=names)

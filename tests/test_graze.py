"""A grazing event: an event function that dips below 0 and back within one integrator
step (a swing foot skimming the ground). Both integrators see only the step's ends, so
with the plain mask the dip is stepped over; with ``MASK_GRAZE`` the step is also checked
inside and the crossing is found. Closed form: y = A cos(w t), g = y + A − δ is negative
for |w t − π| < sqrt(2 δ / A) (to first order), i.e. from t ≈ (π − sqrt(2δ/A)) / w."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from pipeline.dynamics.numerics import bdf
from pipeline.dynamics.numerics import dopri5 as dopri
from pipeline.dynamics.numerics.dopri5 import MASK_GRAZE, STATUS_EVENT, STATUS_TEND

_AMP, _W, _DIP = 0.01, 7.0, 1e-5


@njit(cache=True)
def _rhs(t, y, p, mode, kp, out):
    out[0] = y[1]
    out[1] = -p[1] * p[1] * y[0]


@njit(cache=True)
def _mon(y, p, mode, kp, g, a):
    g[0] = y[0] + p[0] - p[2]
    a[0] = y[0]


_DOPRI, _ = dopri.bind(_rhs, _mon, "test_graze")
_BDF, _ = bdf.bind(_rhs, _mon, "test_graze")
_P = np.array([_AMP, _W, _DIP])
_Y0 = np.array([_AMP, 0.0])


# tolerances at which each integrator's steps near the dip (~75 ms, ~22 ms) exceed the
# dip's width (12.8 ms), and their quarters do not
_RTOL = {"dopri5": 1e-4, "bdf": 1e-5}


def _run(kind, mask_value):
    rtol = _RTOL[kind]
    mask = np.array([mask_value], dtype=np.int64)
    args = (_Y0, 0.0, 0.8, _P, np.zeros(1, dtype=np.int64), np.zeros(1), mask, rtol,
            rtol * 1e-3, 0.0, True, 1, 1)
    if kind == "dopri5":
        return _DOPRI(*args, np.ones(2), *dopri.no_tape())
    return _BDF(*args, *bdf.no_tape(2))


def _exact_crossing():
    # y + A - δ = 0 with y = A cos(w t): cos(w t) = δ/A - 1
    return math.acos(_DIP / _AMP - 1.0) / _W


@pytest.mark.parametrize("kind", ["dopri5", "bdf"])
def test_a_plain_event_steps_over_the_dip(kind):
    st, ev, t, y, acc, tt, ty, n = _run(kind, 1)
    assert st == STATUS_TEND and ev == -1
    # the dip is narrower than the steps around it: no sample lands in it
    window = 2 * math.sqrt(2 * _DIP / _AMP) / _W
    around = np.diff(tt)[np.searchsorted(tt, math.pi / _W) - 1]
    assert around > window


@pytest.mark.parametrize("kind", ["dopri5", "bdf"])
def test_a_grazing_event_is_found_inside_the_step(kind):
    st, ev, t, y, acc, tt, ty, n = _run(kind, MASK_GRAZE)
    assert st == STATUS_EVENT and ev == 0
    assert abs(t - _exact_crossing()) < 2e-4     # the integration's phase error
    assert abs(y[0] + _AMP - _DIP) < 1e-7
    # accumulators keep the steps' samples only (not the interior checks)
    assert acc[0] == pytest.approx(_AMP)

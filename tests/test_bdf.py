"""Tests of the numba NDF/BDF integrator :mod:`pipeline.dynamics.numerics.bdf`.

References are independent of the code under test: matrix exponentials, closed-form
crossing times, scipy's own ``solve_ivp(method="BDF")`` and the DOPRI5 engine of
:mod:`pipeline.dynamics.numerics.dopri5` on the walker's stiff compliant-knee phase.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.kneed import KneedOptions, KneedWalker
from pipeline.dynamics.numerics import bdf
from pipeline.dynamics.numerics.dopri5 import (STATUS_EVENT, STATUS_HMIN, STATUS_MAXSTEPS,
                                               STATUS_NONFINITE, STATUS_TEND)
from pipeline.stability.maps import KneedSpec

# -- a linear stiff system y' = A y (eigenvalues -6000, -1 ± 5i) ------------------------

_A = np.array([[-6000.0, 10.0, 3.0],
               [0.0, -1.0, 5.0],
               [0.0, -5.0, -1.0]])
_Y0 = np.array([1.0, 1.0, 0.5])


# One (rhs, mon) pair for all synthetic systems (one numba compilation), the system
# chosen by mode[0]: 0 linear y' = A y (A = p[:n*n] row-major), 1 the event system
# below, 2 the blow-up y' = y^2.


@njit(cache=True)
def _rhs(t, y, p, mode, kp, out):
    n = y.shape[0]
    if mode[0] == 0:
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += p[n * i + j] * y[j]
            out[i] = s
    elif mode[0] == 1:
        out[0] = -p[0] * y[0]
        out[1] = -6000.0 * (y[1] - y[0])
        out[2] = -1.0
        out[3] = y[4]
        out[4] = -p[1] * p[1] * y[3]
        if y[0] < p[4]:
            out[0] = np.nan
    else:
        out[0] = y[0] * y[0]


@njit(cache=True)
def _mon(y, p, mode, kp, g, a):
    if mode[0] == 1:
        g[0] = y[0] - p[2]
        g[1] = y[0] - p[3]
        g[2] = y[2]
        a[0] = y[0]
        a[1] = -y[0]
        a[2] = y[3]
    else:
        g[0] = 1.0
        a[0] = y[0]


_INTEG, _REPLAY = bdf.bind(_rhs, _mon, "test_bdf_synthetic")
_NO_TAPE = bdf.no_tape(1)
_I0 = np.zeros(1, dtype=np.int64)
_MODE_LIN = np.array([0], dtype=np.int64)
_MODE_EV = np.array([1], dtype=np.int64)
_MODE_BLOW = np.array([2], dtype=np.int64)


def _lin(t_end, rtol, atol, record=True, max_steps=200000):
    return _INTEG(_Y0, 0.0, t_end, _A.ravel().copy(), _MODE_LIN, np.zeros(1), _I0, rtol,
                  atol, 0.0, record, 1, 1, *_NO_TAPE, max_steps)


def _rel_err_vs_expm(tt, yy):
    ex = np.array([expm(_A * t) @ _Y0 for t in tt])
    return np.max(np.abs(yy - ex)) / np.max(np.abs(ex))


def test_linear_stiff_against_expm():
    errs = {}
    for rtol in (1e-6, 1e-9):
        st, ev, t, y, acc, tt, ty, n = _lin(2.0, rtol, rtol * 1e-2)
        assert st == STATUS_TEND and ev == -1 and t == 2.0
        assert tt[0] == 0.0 and tt[-1] == 2.0 and np.all(np.diff(tt) > 0)
        assert len(tt) == n + 1
        np.testing.assert_array_equal(ty[-1], y)
        # several times: every 10th accepted step and the end
        idx = np.r_[np.arange(1, len(tt), 10), len(tt) - 1]
        errs[rtol] = _rel_err_vs_expm(tt[idx], ty[idx])
    assert errs[1e-9] < 1e-7
    assert errs[1e-6] > 100 * errs[1e-9]


def test_linear_matches_scipy_bdf():
    """Same algorithm as scipy's BDF: same number of steps, same solution."""
    st, ev, t, y, acc, tt, ty, n = _lin(2.0, 1e-9, 1e-11)
    sol = solve_ivp(lambda t, y: _A @ y, (0.0, 2.0), _Y0, method="BDF", rtol=1e-9, atol=1e-11)
    n_sp = len(sol.t) - 1
    assert abs(n - n_sp) <= max(2, 0.01 * n_sp)
    assert np.max(np.abs(y - sol.y[:, -1])) < 1e-12
    # far fewer steps than an explicit method needs (stability limit ~ 3.3 / 6000)
    assert n < 2.0 / (3.3 / 6000) / 1.5


def test_max_steps():
    st, ev, t, y, acc, tt, ty, n = _lin(2.0, 1e-9, 1e-11, max_steps=5)
    assert st == STATUS_MAXSTEPS and n == 5 and 0.0 < t < 2.0
    np.testing.assert_array_equal(ty[-1], y)


# -- events --------------------------------------------------------------------------------
# mode 1: y0' = -a y0 (a = p[0]); y1' = -6000 (y1 - y0) (stiff); y2' = -1; (y3, y4)
# oscillator y3' = y4, y4' = -w^2 y3 (w = p[1]); NaN rhs when y0 < p[4].
# g0 = y0 - p[2], g1 = y0 - p[3] (c values), g2 = y2; a = [y0, -y0, y3]

_AEV, _W = 3.0, 7.0


def _ev(mask, c0, c1, y2_0=1.0, nan_below=-1.0, t_end=5.0):
    y0 = np.array([2.0, 0.0, y2_0, 0.0, 1.0])
    p = np.array([_AEV, _W, c0, c1, nan_below])
    return _INTEG(y0, 0.0, t_end, p, _MODE_EV, np.zeros(1), np.asarray(mask, dtype=np.int64),
                  1e-9, 1e-11, 0.0, True, 3, 3, *bdf.no_tape(5))


def _t_cross(c):
    return math.log(2.0 / c) / _AEV


def test_event_time_closed_form_and_accumulators():
    st, ev, t, y, acc, tt, ty, n = _ev([1, 0, 0], 0.5, -1.0)
    assert st == STATUS_EVENT and ev == 0
    assert abs(t - _t_cross(0.5)) < 1e-8
    assert abs(y[0] - 0.5) < 1e-8
    # the stiff component is on its slow manifold y1 = 6000 y0 / (6000 - a)
    assert abs(y[1] - 0.5 * 6000.0 / (6000.0 - _AEV)) < 1e-8
    assert tt[-1] == t and np.array_equal(ty[-1], y)
    # accumulators are the max over the samples: start, each accepted step, event
    g = np.empty(3)
    a = np.empty(3)
    p = np.array([_AEV, _W, 0.5, -1.0, -1.0])
    samples = []
    for yy in ty:
        _mon(yy, p, _MODE_EV, np.zeros(1), g, a)
        samples.append(a.copy())
    np.testing.assert_array_equal(acc, np.max(samples, axis=0))
    assert acc[0] == 2.0                    # start state
    assert acc[1] == -y[0]                  # event state
    assert abs(acc[2] - 1.0 / _W) < 1e-3    # oscillator peak sampled by the steps


def test_earliest_event_wins():
    # event 1 (c = 0.6) crosses before event 0 (c = 0.5999, same step or close)
    for c_late in (0.5999, 0.3):
        st, ev, t, *_ = _ev([1, 1, 0], c_late, 0.6)
        assert st == STATUS_EVENT and ev == 1
        assert abs(t - _t_cross(0.6)) < 1e-8
    st, ev, t, *_ = _ev([1, 0, 0], 0.5999, 0.6)   # masked out: the other one fires
    assert ev == 0 and abs(t - _t_cross(0.5999)) < 1e-8


def test_mask_two_semantics():
    # g2 = y2 starts below 0 and decreases: mask 1 never fires, mask 2 fires at once
    st, ev, t, *_ = _ev([1, 0, 1], 0.5, -1.0, y2_0=-1e-3)
    assert ev == 0 and abs(t - _t_cross(0.5)) < 1e-8
    st, ev, t, *_ = _ev([1, 0, 2], 0.5, -1.0, y2_0=-1e-3)
    assert st == STATUS_EVENT and ev == 2 and t < 1e-9
    # a start value >= 0 crossing later behaves as a normal event for both masks
    for m in (1, 2):
        st, ev, t, y, *_ = _ev([1, 0, m], 0.5, -1.0, y2_0=0.1)
        assert ev == 2 and abs(t - 0.1) < 1e-8 and abs(y[2]) < 1e-8


def test_t_end_and_nonfinite():
    st, ev, t, y, acc, tt, ty, n = _ev([0, 0, 0], 0.5, -1.0, t_end=0.3)
    assert st == STATUS_TEND and ev == -1 and t == 0.3
    assert abs(y[0] - 2.0 * math.exp(-_AEV * 0.3)) < 1e-8
    # rhs NaN at the start
    st, ev, t, y, acc, tt, ty, n = _ev([0, 0, 0], 0.5, -1.0, nan_below=3.0)
    assert st == STATUS_NONFINITE and n == 0 and t == 0.0
    # rhs NaN once y0 < 1 (t > ln 2 / 3): terminates, non-finite, before that time
    st, ev, t, y, acc, tt, ty, n = _ev([0, 0, 0], 0.5, -1.0, nan_below=1.0)
    assert st == STATUS_NONFINITE
    assert t <= _t_cross(1.0) + 1e-9 and np.all(np.isfinite(y))


def test_blowup_terminates():
    """y' = y^2, y(0) = 1 blows up at t = 1: must stop (no hang) before it."""
    st, ev, t, y, acc, tt, ty, n = _INTEG(np.array([1.0]), 0.0, 2.0, np.zeros(1), _MODE_BLOW,
                                          np.zeros(1), _I0, 1e-9, 1e-11, 0.0, False, 1, 1,
                                          *_NO_TAPE)
    assert st in (STATUS_NONFINITE, STATUS_HMIN, STATUS_MAXSTEPS)
    assert t < 1.0


# -- the walker's stiff engaged-compliant-knee phase -------------------------------------


@pytest.fixture(scope="module")
def knee_phase(built):
    """Arguments of the 4th phase integration of one outer-stance step at a -3° slope
    (the design's gait; ``KneedWalker.phase_calls``)."""
    spec = KneedSpec(built.derivation.walker)
    m = KneedWalker(built.derivation.walker)      # the engine's defaults: DOPRI5 throughout
    s = math.radians(-3.0)
    g = find_gait(m, s, spec.guess(s))
    caps = m.phase_calls(g.state, s, stance="outer")
    assert len(caps) >= 4
    args = caps[3]
    # it is the compliant-stop phase (mode[M_SPRING]) at the strict tolerances, with the
    # stop's rate weighted in DOPRI5's error control (the 12th argument)
    assert args[4][E.M_SPRING] == 1 and args[7] == 1e-9 and args[8] == 1e-11
    assert len(args) == 12 and args[11][11] == 30.0 and np.sum(args[11] != 1.0) == 1
    return args[:11]


def test_walker_knee_phase_matches_dopri5(knee_phase):
    rb = E.integrate_stiff(*knee_phase)
    rd = E.integrate_fast(*knee_phase)
    assert rd[0] == STATUS_EVENT
    assert rb[0] == rd[0] and rb[1] == rd[1]
    assert abs(rb[2] - rd[2]) < 1e-8
    assert np.max(np.abs(rb[3] - rd[3])) < 1e-7
    fin = np.isfinite(rd[4])
    np.testing.assert_array_equal(np.isfinite(rb[4]), fin)
    assert np.max(np.abs(rb[4][fin] - rd[4][fin]), initial=0.0) < 1e-6
    # the point of the BDF: the stiff mode does not limit its step
    assert rb[7] < 0.6 * rd[7]


def test_weighting_the_stop_rate_keeps_the_phase_and_saves_steps(knee_phase):
    """DOPRI5 with θ̇wK's tolerance × 30 (``KneedOptions.stop_rate_tol_factor``) on the
    stiff phase: the same event, time and state as with equal weights to ~1e-9, and the
    step nears the stability limit (−6100 1/s: h ≤ 3.3/6100 s) instead of the error
    estimate's."""
    w = np.ones(E.NY)
    w[11] = 30.0
    rd = E.integrate_fast(*knee_phase)
    rw = E.integrate_fast(*knee_phase, w)
    assert rw[0] == rd[0] == STATUS_EVENT and rw[1] == rd[1]
    assert abs(rw[2] - rd[2]) < 1e-10
    assert np.max(np.abs(rw[3] - rd[3])) < 1e-8
    assert rw[7] < 0.8 * rd[7]
    assert (rw[2] - knee_phase[1]) / rw[7] < 3.3 / 6000


def test_walker_step_with_the_stiff_option_matches(built):
    """``KneedOptions(stiff_bdf=True)``: same outcome, next state and step time as DOPRI5."""
    w = built.derivation.walker
    s = math.radians(-3.0)
    ref = KneedWalker(w)
    g = find_gait(ref, s, ref.default_guess(s), settle_steps=0, try_period_two=False)
    stiff = KneedWalker(w, options=KneedOptions(stiff_bdf=True))
    for stance in ("outer", "inner"):
        a = ref.step(g.state, s, stance=stance)
        b = stiff.step(g.state, s, stance=stance)
        assert a.outcome is b.outcome
        assert abs(a.t_step - b.t_step) < 1e-8
        assert np.max(np.abs(a.x_next - b.x_next)) < 1e-7
        assert a.metrics["knee_strike_time"] == pytest.approx(b.metrics["knee_strike_time"],
                                                              abs=1e-9)

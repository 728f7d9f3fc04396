"""Replayed integrations (``integrate.replay``, ``bdf.replay``, ``KneedWalker.replayer``):
a recorded integration re-run from a nearby start with the same decisions is a smooth
function of the start, so finite differences of it converge at their textbook rate and
match closed-form flow derivatives, where those of the adaptive integration are noise.

References: the closed-form event map of a decoupled test system (exponential decay to a
threshold, a stiff follower, a clock and an oscillator), and the kneed walker's own
phase-end event functions (an event state lies on its event's root).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.kneed import KneedWalker, stop_rate
from pipeline.dynamics.numerics import bdf
from pipeline.dynamics.numerics import dopri5 as dopri
from pipeline.dynamics.numerics.dopri5 import STATUS_EVENT
from pipeline.stability.maps import KneedSpec

# -- a system with a closed-form event map -------------------------------------------------
# y0' = -a y0; y1' = -6000 (y1 - y0) (stiff); y2' = -1; y3' = y4, y4' = -w² y3.
# Event 0: y0 = c, at t_e = ln(y0(0)/c)/a.

_A, _W, _C = 3.0, 7.0, 0.5


@njit(cache=True)
def _rhs(t, y, p, mode, kp, out):
    out[0] = -p[0] * y[0]
    out[1] = -6000.0 * (y[1] - y[0])
    out[2] = -1.0
    out[3] = y[4]
    out[4] = -p[1] * p[1] * y[3]


@njit(cache=True)
def _mon(y, p, mode, kp, g, a):
    g[0] = y[0] - p[2]
    a[0] = y[0]


_DOPRI, _DOPRI_REPLAY = dopri.bind(_rhs, _mon, "test_replay_synthetic")
_BDF, _BDF_REPLAY = bdf.bind(_rhs, _mon, "test_replay_synthetic")
_P = np.array([_A, _W, _C])
_MODE = np.zeros(1, dtype=np.int64)
_KP = np.zeros(1)
_MASK = np.ones(1, dtype=np.int64)
_Y0 = np.array([2.0, 1.9, 1.0, 0.3, 1.0])


def _exact_event_state(y):
    """Closed-form state at the event from start y (t_e from y0; the stiff follower on
    its exact solution)."""
    te = math.log(y[0] / _C) / _A
    lam = 6000.0
    # y1' = -lam (y1 - y0 e^{-a t}): y1 = K e^{-a t} + (y1(0) - K) e^{-lam t}
    K = lam * y[0] / (lam - _A)
    y1 = K * math.exp(-_A * te) + (y[1] - K) * math.exp(-lam * te)
    c, s = math.cos(_W * te), math.sin(_W * te)
    return te, np.array([_C, y1, y[2] - te, y[3] * c + y[4] / _W * s,
                         -y[3] * _W * s + y[4] * c])


def _exact_jacobian(y, h=1e-5):
    """∂(event state)/∂y (5, 5) by central differences of the closed form (smooth, no
    integration: error ~1e-10)."""
    J = np.empty((5, 5))
    for j in range(5):
        e = np.zeros(5)
        e[j] = h
        J[:, j] = (_exact_event_state(y + e)[1] - _exact_event_state(y - e)[1]) / (2 * h)
    return J


def _record(kind: str, rtol: float):
    """Integrate from _Y0 with a tape; return (nominal event state, replay function)."""
    if kind == "dopri5":
        tape = dopri.new_tape()
        out = _DOPRI(_Y0, 0.0, 5.0, _P, _MODE, _KP, _MASK, rtol, rtol * 1e-2, 0.0, False,
                     1, 1, np.ones(5), *tape)
        assert out[0] == STATUS_EVENT and tape[1][1] == 0
        hs = tape[0][:tape[1][0]].copy()
        t_last = 0.0
        for h in hs:
            t_last += h

        def replay(y):
            return _DOPRI_REPLAY(y, 0.0, hs, 0, out[2] - t_last, _P, _MODE, _KP, 1, 1)
    else:
        ops, lus, pivs, n = tape = bdf.new_tape(5)
        out = _BDF(_Y0, 0.0, 5.0, _P, _MODE, _KP, _MASK, rtol, rtol * 1e-2, 0.0, False,
                   1, 1, *tape)
        assert out[0] == STATUS_EVENT and n[2] == 0
        ops = ops[:n[0]].copy()
        starts = [0.0] + [r[1] for r in ops if r[0] == bdf.OP_STEP]

        def replay(y):
            return _BDF_REPLAY(y, 0.0, ops, ops.shape[0], lus[:n[1]], pivs[:n[1]], 0,
                               out[2] - starts[-2], _P, _MODE, _KP, 1, 1)
    return out, replay


@pytest.mark.parametrize("kind", ["dopri5", "bdf"])
def test_replay_from_the_recorded_start_is_the_integration(kind):
    out, replay = _record(kind, 1e-9)
    ok, t, y = replay(_Y0)
    assert ok
    assert abs(t - out[2]) < 1e-14
    assert np.max(np.abs(y - out[3])) < 1e-13
    # and both are the closed form to the tolerance
    te, ye = _exact_event_state(_Y0)
    assert abs(t - te) < 1e-7 and np.max(np.abs(y - ye)) < 1e-6


@pytest.mark.parametrize("kind", ["dopri5", "bdf"])
def test_replay_derivatives_converge_at_second_order(kind):
    """Central differences of the replay along a direction: the change from step h to
    h/10 shrinks 100-fold per decade (O(h²)); no noise floor above 1e-9."""
    _, replay = _record(kind, 1e-9)
    v = np.array([0.3, -0.2, 0.5, 0.7, -0.4])

    def d(h):
        return (replay(_Y0 + h * v)[2] - replay(_Y0 - h * v)[2]) / (2 * h)

    steps = [1e-2, 1e-3, 1e-4]
    dd = [d(h) for h in steps]
    change = [np.max(np.abs(dd[i + 1] - dd[i])) for i in range(2)]
    assert change[0] > 1e-7          # the truncation error is visible at 1e-2 …
    assert 50 < change[0] / change[1] < 200    # … and falls as h²
    assert np.max(np.abs(d(1e-6) - dd[-1])) < 1e-7


@pytest.mark.parametrize("kind,rtol,tol", [("dopri5", 1e-9, 1e-6), ("bdf", 1e-9, 5e-7),
                                           ("bdf", 1e-7, 1e-5)])
def test_replay_jacobian_matches_the_closed_form_flow_derivative(kind, rtol, tol):
    """The replay's forward-difference Jacobian (step 1e-8, as the maps use) is the
    derivative of the event map to about the integration tolerance (measured: 3.6e-7,
    8e-8, 2.4e-6; differences of the adaptive integration at that step are noise of
    order rtol / 1e-8)."""
    _, replay = _record(kind, rtol)
    base = replay(_Y0)[2]
    J = np.empty((5, 5))
    for j in range(5):
        e = np.zeros(5)
        e[j] = 1e-8 * max(1.0, abs(_Y0[j]))
        J[:, j] = (replay(_Y0 + e)[2] - base) / e[j]
    err = np.max(np.abs(J - _exact_jacobian(_Y0)))
    assert err < tol


def test_replay_fails_cleanly_without_a_root():
    """A start whose event is far off (y0 never reaches c within the replayed steps'
    polynomial's reach) ends in ok = False or a state on the root, never NaN silently."""
    _, replay = _record("bdf", 1e-9)
    ok, t, y = replay(np.array([0.4, 0.4, 1.0, 0.3, 1.0]))   # already below c = 0.5
    assert (not ok) or abs(y[0] - _C) < 1e-9
    assert np.all(np.isfinite(y)) or not ok


# -- the kneed walker ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def design_gait(built):
    spec = KneedSpec(built.derivation.walker)
    s = math.radians(-3.0)
    g = find_gait(spec.model(), s, spec.guess(s), central=False)
    assert g.walks
    return spec, s, g


@pytest.mark.parametrize("options", [{"stiff_bdf": False, "rtol": 1e-9, "atol": 1e-11}, {}])
def test_kneed_replay_reproduces_the_step_and_is_smooth(design_gait, options):
    spec, s, g = design_gait
    m = KneedSpec(spec.walker, options=options).model()
    for stance in ("outer", "inner"):
        res, replay = m.replayer(g.state, s, stance=stance)
        assert replay is not None
        again = replay(g.state)
        assert np.max(np.abs(again.x_next - res.x_next)) < 1e-12
        assert abs(again.metrics["step_length"] - res.metrics["step_length"]) < 1e-13
        assert abs(again.t_step - res.t_step) < 1e-13
        v = np.array([0.3, 0.0, -0.2, 0.4, 0.5, 0.0, -0.6, 0.2])
        d = [(replay(g.state + h * v).x_next - replay(g.state - h * v).x_next) / (2 * h)
             for h in (1e-5, 1e-6, 1e-7)]
        # no noise: the estimates agree to 5e-7 of the derivative's size (measured up to
        # 1.5e-7: the replay's ~1e-13 rounding over h = 1e-7; a map smooth only to rtol
        # would scatter by rtol / h, up to 10 at rtol 1e-6)
        scale = max(1.0, float(np.max(np.abs(d[0]))))
        for a, b in zip(d, d[1:]):
            assert np.max(np.abs(a - b)) < 5e-7 * scale


def test_kneed_replay_refuses_a_step_that_decides_differently(design_gait):
    spec, s, g = design_gait
    m = spec.model()
    _, replay = m.replayer(g.state, s)
    x = g.state.copy()
    x[1] -= 0.05          # stance knee flexed off its stop: that step buckles at once
    assert replay(x) is None
    assert m.replayer(x, s)[1] is None


def test_kneed_phase_ends_lie_on_their_events_root(design_gait):
    """Every phase of a BDF step ends on the root of the event that ended it (also when
    an Illinois iterate hits the root exactly: the event is there, not at the step's
    end)."""
    spec, s, g = design_gait
    m = spec.model()
    assert m.options.stiff_bdf
    ends = []
    orig = (E.integrate_fast, E.integrate_stiff)

    def capture(f):
        def wrapped(*a, **k):
            out = f(*a, **k)
            ends.append((out, a[3], a[4], a[5]))
            return out
        return wrapped

    E.integrate_fast, E.integrate_stiff = capture(orig[0]), capture(orig[1])
    try:
        for stance in ("outer", "inner"):
            assert m.step(g.state, s, stance=stance).x_next is not None
    finally:
        E.integrate_fast, E.integrate_stiff = orig
    gv, av = np.empty(E.N_EV), np.empty(E.N_ACC)
    events = [e for e in ends if e[0][0] == STATUS_EVENT]
    # (the maps' stiff phase starts with a DOPRI5 segment that ends at a fixed time)
    assert len(events) >= 8 and len(ends) - len(events) == 2
    for (st, ev, t, y, *_), p, mode, kp in events:
        E.FAST.monitor(y, p, mode, kp, gv, av)
        assert abs(gv[ev]) < 1e-10, E.EVENT_NAMES[ev]


@pytest.mark.parametrize("deg", [-3.0, -3.5])
def test_replayed_multipliers_match_the_strict_engine(built, deg):
    """The maps' multipliers (pipeline.stability.maps.MAP_ENGINE_OPTIONS: BDF at rtol 1e-6, forward
    differences of the replay) equal those of DOPRI5 at rtol 1e-9 with central
    differences of its replay (which match the reference engine's, next test), also at
    -3.5°, where on the design before its assembly layout two multipliers were about to
    collide and max |λ| was ill-conditioned (forward differences of the DOPRI5 map gave
    0.190, docs/kneed_model.md)."""
    spec = KneedSpec(built.derivation.walker)
    s = math.radians(deg)
    g = find_gait(spec.model(), s, spec.guess(s), central=False)
    strict = KneedSpec(spec.walker, options={"stiff_bdf": False, "rtol": 1e-9,
                                            "atol": 1e-11}).model()
    gs = find_gait(strict, s, g.state, central=True)
    assert abs(gs.max_abs_eigenvalue - g.max_abs_eigenvalue) < 1e-4
    assert np.max(np.abs(gs.state - g.state)) < 1e-5


@pytest.mark.slow
def test_replayed_multipliers_match_the_reference_engine(built):
    """DOPRI5 at rtol 1e-9 with central differences of its replay gives the design's -3.5°
    max |λ| of the reference engine (scipy's integrator, its own impact maps and
    differences: `pdw gait --engine reference`) to 2e-5."""
    spec = KneedSpec(built.derivation.walker)
    s = math.radians(-3.5)
    strict = KneedSpec(spec.walker, options={"stiff_bdf": False, "rtol": 1e-9,
                                            "atol": 1e-11}).model()
    gs = find_gait(strict, s, spec.guess(s), central=True)
    ref = find_gait(KneedWalker(spec.walker, engine="reference"), s, gs.state)
    assert gs.walks and ref.walks
    assert abs(gs.max_abs_eigenvalue - ref.max_abs_eigenvalue) < 2e-5


def test_stop_rate_is_the_damping_over_the_constrained_knee_inertia(design_gait):
    """``kneed.stop_rate`` (the decay rate that times the maps' DOPRI5 start of the stiff
    phase) equals d / I_eff with I_eff from the constrained mass matrix:
    1 / I_eff = e5ᵀ (M⁻¹ − M⁻¹Gᵀ (G M⁻¹ Gᵀ)⁻¹ G M⁻¹) e5 (stance foot rolling, stance knee
    held), at the state where the swing knee strikes its stop, up to the velocity
    terms' share."""
    spec, s, g = design_gait
    m = spec.model()
    starts = []
    orig = E.integrate_fast

    def capture(*a, **k):
        if a[4][E.M_SPRING] == 1 and not starts:
            starts.append([np.array(v, copy=True) for v in a[:6]])
        return orig(*a, **k)

    E.integrate_fast = capture
    try:
        m.step(g.state, s)
    finally:
        E.integrate_fast = orig
    y, _, _, p, mode, kp = starts[0]
    M = np.empty((6, 6))
    E.FAST.mass_matrix(y[:6], p, M)
    J, c = np.empty((2, 6)), np.empty(2)
    E.FAST.contact1(y[:6], y[6:12], p, J, c)
    G = np.vstack([J, np.eye(6)[3]])
    Mi = np.linalg.inv(M)
    P = Mi - Mi @ G.T @ np.linalg.solve(G @ Mi @ G.T, G @ Mi)
    rate = kp[E.KP_D] * P[5, 5]
    # (stop_rate also sees the velocity terms' ∂/∂θ̇wK: 4e-4 of it at 10.5 rad/s)
    assert stop_rate(y, p, mode, kp) == pytest.approx(rate, rel=1e-3)
    assert 4000 < rate < 9000      # the −6100 1/s mode of docs/kneed_model.md

"""The nominal kneed walker's period-one gait (bilateral heel strike, compliant knees)."""

import math

import numpy as np
import pytest

from pipeline.model import thesis_nominal
from pipeline.dynamics import _kneed_generated as gen
from pipeline.dynamics.gait import map_jacobian, newton_fixed_point, walks
from pipeline.dynamics.kneed import KneedWalker, table_3_1_state
from pipeline.dynamics.outcomes import Outcome

SLOPE = math.radians(-2.0)
_DX = np.array([0.0, 0.0, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0])  # keeps the swing foot on the ground


@pytest.fixture(scope="module")
def walker():
    return KneedWalker(thesis_nominal(), heel_strike="bilateral")


@pytest.fixture(scope="module")
def fixed_point(walker):
    nr = newton_fixed_point(walker, walker.default_guess(SLOPE), SLOPE, tol=1e-9)
    assert nr.converged
    return nr.x


def test_stable_period_one_gait_and_forward_walk(walker, fixed_point):
    x = fixed_point
    r = walker.step(x, SLOPE)
    assert r.outcome is Outcome.STEP and np.abs(r.x_next - x).max() < 1e-8
    J = map_jacobian(walker, x, SLOPE, rel_step=1e-6)
    lam = np.sort(np.abs(np.linalg.eigvals(J)))[::-1]
    nontrivial = lam[: 8 - walker.n_trivial_multipliers]
    assert 0.05 < nontrivial.max() < 1.0
    # a forward walk from a perturbed state settles onto the fixed point (stability)
    x0 = x + np.array([0.0, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    w = walks(walker, x0, SLOPE, 30, record=False)
    assert w.survived and w.n_steps == 30
    assert np.abs(w.states[-1] - x).max() < 1e-6
    assert np.abs(w.states[1] - x).max() > 1e-3  # the perturbation did matter


def test_heel_strike_is_a_bilateral_plastic_impact(walker, fixed_point):
    """Post-impact velocity: trailing foot at rest, Carnot's energy loss ½ΔqdᵀMΔqd."""
    p, _ = walker.setup(SLOPE)
    r = walker.step(fixed_point, SLOPE)
    y, qd = r.metrics["pre_impact_state"], r.metrics["post_impact_qd"]
    q = y[:6]
    J1, J2 = np.empty((2, 6)), np.empty((2, 6))
    c = np.empty(2)
    gen.contact1(q, qd, p, J1, c)
    gen.contact2(q, qd, p, J2, c)
    assert np.abs(J1 @ qd).max() < 1e-12 and np.abs(J2 @ qd).max() < 1e-12
    M = np.empty((6, 6))
    gen.mass_matrix(q, p, M)
    dq = qd - y[6:12]
    loss = 0.5 * y[6:12] @ M @ y[6:12] - 0.5 * qd @ M @ qd
    assert loss == pytest.approx(0.5 * dq @ M @ dq, rel=1e-9) and loss > 0.01
    assert r.metrics["trailing_foot_stays"] and not r.metrics["trailing_knee_locked"]


def test_fixed_point_near_table_3_1_at_a_shallow_slope():
    """Table 3-1 (the thesis's start state) is close to our fixed point at −1.4°; the
    unilateral impact gives the trailing thigh −0.4 rad/s where the table has +1.96."""
    w = KneedWalker(thesis_nominal(), heel_strike="bilateral")
    s = math.radians(-1.4)
    nr = newton_fixed_point(w, w.default_guess(s), s, tol=1e-9)
    assert nr.converged
    t = table_3_1_state()
    x = nr.x
    assert np.abs(x[[0, 2]] - t[[0, 2]]).max() < 0.01
    np.testing.assert_allclose(x[[4, 6, 7]], t[[4, 6, 7]], rtol=0.08)


def test_fixed_point_converges_with_integrator_tolerance(fixed_point):
    xs = []
    for rtol in (1e-7, 1e-9, 1e-11):
        w = KneedWalker(thesis_nominal(), rtol=rtol, atol=rtol * 1e-2, heel_strike="bilateral")
        nr = newton_fixed_point(w, fixed_point + _DX, SLOPE, tol=rtol)
        assert nr.converged, rtol
        xs.append(nr.x)
    d1 = np.abs(xs[0] - xs[2]).max()
    d2 = np.abs(xs[1] - xs[2]).max()
    assert d2 < 1e-6 and d2 < d1


def test_stride_fixed_point_equals_step_fixed_point(fixed_point):
    w = KneedWalker(thesis_nominal(), heel_strike="bilateral")
    w.symmetric = False           # force the two-step (outer, inner) stride map
    nr = newton_fixed_point(w, fixed_point + _DX, SLOPE, tol=1e-9)
    assert nr.converged
    np.testing.assert_allclose(nr.x, fixed_point, atol=1e-7)


def test_number_of_trivial_multipliers():
    """Exactly n_trivial eigenvalues vanish (tight tolerances so FD noise is ≪ 1e-5)."""
    w = KneedWalker(thesis_nominal(), rtol=1e-12, atol=1e-14, heel_strike="bilateral")
    nr = newton_fixed_point(w, w.default_guess(SLOPE), SLOPE, tol=1e-10)
    J = map_jacobian(w, nr.x, SLOPE, rel_step=1e-5)
    lam = np.sort(np.abs(np.linalg.eigvals(J)))
    n = w.n_trivial_multipliers
    assert n == 4
    assert lam[n - 1] < 1e-5 < 1e-4 < lam[n]

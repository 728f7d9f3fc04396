"""Garcia et al. 1998 simplest walker: published fixed points, eigenvalues, scaling, bifurcation."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pipeline.dynamics.gait import continue_in_slope, find_gait, floquet
from pipeline.dynamics.outcomes import Outcome
from pipeline.dynamics.simplest import (GARCIA_LONG, GARCIA_SHORT, SimplestWalker, heel_strike,
                                      section_to_full)

M = SimplestWalker()
GAMMA = 0.009
# Published (Garcia et al. 1998; the Ruina-lab code accompanying it prints these values).
LONG_EIG = complex(-0.19120868949940, 0.55633363687106)
SHORT_EIG = (4.000, 0.459)


def test_long_period_fixed_point_matches_published():
    g = find_gait(M, GAMMA, np.array([0.2, -0.2]))
    assert g.outcome is Outcome.CONVERGED
    assert g.state == pytest.approx(GARCIA_LONG, abs=1e-9)
    assert g.stable


def test_short_period_fixed_point_matches_published_and_is_unstable():
    g = find_gait(M, GAMMA, np.array([0.19, -0.2]))
    assert g.outcome is Outcome.CONVERGED
    assert g.state == pytest.approx(GARCIA_SHORT, abs=1e-9)
    lam = sorted(abs(z) for z in g.eigenvalues)
    assert lam[1] == pytest.approx(SHORT_EIG[0], abs=5e-3)
    assert lam[0] == pytest.approx(SHORT_EIG[1], abs=2e-3)
    assert not g.stable


def test_long_period_eigenvalues_match_published():
    # Garcia's finite-difference values are good to ~1e-3 (Bhounsule 2014 discusses
    # their accuracy); ours converge to 1e-7 under step refinement (next test).
    g = find_gait(M, GAMMA, np.array(GARCIA_LONG))
    z = g.eigenvalues[0]
    assert abs(abs(z.real) - abs(LONG_EIG.real)) < 2e-3
    assert abs(abs(z.imag) - abs(LONG_EIG.imag)) < 2e-3
    assert g.eigenvalues[1] == pytest.approx(np.conj(z))
    assert g.max_abs_eigenvalue == pytest.approx(abs(LONG_EIG), abs=2e-3)


def test_eigenvalues_converge_with_finite_difference_step_and_tolerance():
    x = np.array(GARCIA_LONG)
    a = floquet(M, x, GAMMA, rel_step=1e-5)[0][0]
    b = floquet(M, x, GAMMA, rel_step=1e-6)[0][0]
    c = floquet(SimplestWalker(rtol=1e-13, atol=1e-14), x, GAMMA, rel_step=1e-6)[0][0]
    assert abs(a - b) < 1e-4
    assert abs(b - c) < 1e-6


def test_fixed_point_converges_with_integration_tolerance():
    pts = [find_gait(SimplestWalker(rtol=r, atol=r / 10), GAMMA, np.array(GARCIA_LONG)).state
           for r in (1e-7, 1e-9, 1e-12)]
    e1 = np.max(np.abs(pts[0] - pts[2]))
    e2 = np.max(np.abs(pts[1] - pts[2]))
    assert e2 < 1e-8 and e2 < e1


def test_step_period_matches_published():
    g = find_gait(M, GAMMA, np.array(GARCIA_LONG))
    assert g.step_period == pytest.approx(3.882, abs=1e-3)       # long-period gait
    g2 = find_gait(M, GAMMA, np.array(GARCIA_SHORT))
    assert g2.step_period == pytest.approx(3.096, abs=1e-3)      # short-period gait
    assert g.step_length == pytest.approx(2 * math.sin(GARCIA_LONG[0]), rel=1e-8)
    assert g.speed == pytest.approx(g.step_length / g.step_period)


def _tau0() -> float:
    # Leading-order (γ → 0) periodic orbit: θ'' = θ, φ'' + φ = θ, φ(0) = 2θ0, φ'(0) = 0,
    # θ(τ) = −θ0, θ'(τ) = θ'(0), φ(τ) = −2θ0  ⇒  3 cos τ + coth(τ/2) sin τ = −3.
    return brentq(lambda t: 3 * math.cos(t) + math.sin(t) / math.tanh(t / 2) + 3, 3.5, 4.2)


def test_small_slope_scaling_theta_proportional_to_gamma_cube_root():
    # Energy balance at leading order: γ·2θ0 = 2θ0²·θ̇0², θ̇0 = −θ0 coth(τ0/2)
    # ⇒ θ0 = tanh(τ0/2)^(2/3) γ^(1/3) ≈ 0.971 γ^(1/3), period → τ0 ≈ 3.812.
    tau0 = _tau0()
    coef = math.tanh(tau0 / 2) ** (2 / 3)
    slopes = np.geomspace(GAMMA, 1e-6, 16)
    c = continue_in_slope(M, slopes, np.array(GARCIA_LONG))
    g = c.gaits[-1]
    assert g is not None and g.outcome is Outcome.CONVERGED
    assert g.state[0] / 1e-6 ** (1 / 3) == pytest.approx(coef, abs=1e-3)
    assert g.step_period == pytest.approx(tau0, abs=2e-3)
    assert tau0 == pytest.approx(3.812, abs=1e-3)
    assert g.state[1] / g.state[0] == pytest.approx(-1 / math.tanh(tau0 / 2), abs=2e-3)


def test_period_doubling_of_long_period_gait_near_published_slope():
    slopes = np.linspace(0.0145, 0.0158, 14)
    c = continue_in_slope(M, slopes, find_gait(M, 0.0145, np.array(GARCIA_LONG)).state)
    lam = [g.max_abs_eigenvalue for g in c.gaits]
    assert all(g.outcome is Outcome.CONVERGED for g in c.gaits)
    i = next(k for k, v in enumerate(lam) if v > 1)
    # linear interpolation of the crossing; published: 0.0151 < γ < 0.0152
    s = slopes[i - 1] + (1 - lam[i - 1]) * (slopes[i] - slopes[i - 1]) / (lam[i] - lam[i - 1])
    assert 0.0150 < s < 0.0153
    # a flip: the critical multiplier is real and negative
    crit = c.gaits[i].eigenvalues[0]
    assert abs(crit.imag) < 1e-9 and crit.real < -1


def test_heel_strike_conserves_angular_momentum_about_new_foot():
    th, thd = -0.21, -0.23
    y = np.array([th, 2 * th, thd, 0.01])
    yp = heel_strike(y)
    # Hip velocity before: |v| = |θ̇| perpendicular to the old leg; after: only the component
    # perpendicular to the new leg (angle 2θ away) survives (massless legs, point hip).
    assert yp[2] == pytest.approx(math.cos(2 * th) * thd)
    assert yp[0] == pytest.approx(-th) and yp[1] == pytest.approx(2 * yp[0])
    assert yp[3] == pytest.approx(math.cos(2 * th) * (1 - math.cos(2 * th)) * thd)


def test_section_state_lies_on_collision_surface():
    y = section_to_full(np.array([0.2, -0.2]))
    assert y[1] == pytest.approx(2 * y[0])


def test_failure_outcomes_are_named():
    r = M.step(np.array([0.2, 0.3]), GAMMA)        # walks backwards: falls back
    assert r.outcome is Outcome.FALL and r.x_next is None
    r = M.step(np.array([0.2, -0.2]), GAMMA, record=True)
    assert r.outcome is Outcome.STEP and r.trajectory.q.shape[1] == 2
    assert find_gait(M, 0.5).outcome in (Outcome.FALL, Outcome.NO_FIXED_POINT)


def test_bad_state_is_rejected():
    with pytest.raises(ValueError):
        M.step(np.array([0.2, -0.2, 0.0]), GAMMA)
    with pytest.raises(ValueError):
        M.step(np.array([np.nan, -0.2]), GAMMA)

"""Goswami et al. 1998 compass gait: invariants, the published impact law and fixed point."""

import math

import numpy as np
import pytest

from pipeline.dynamics.compass import (GOSWAMI_SLOPE, CompassParameterError, CompassParams,
                                     CompassWalker, energy, impact, kinetic_energy)
from pipeline.dynamics.outcomes import Outcome
from pipeline.dynamics.gait import continue_in_slope, find_gait

P = CompassParams()
M = CompassWalker(P)
# Goswami, Thuilot, Espiau 1998 (m = 5, m_H = 10, a = b = 0.5, φ = 3°): fixed point
# (θ_ns, θ_s, θ̇_ns, θ̇_s) as quoted to 4 decimals in reproductions of the paper.
GOSWAMI_FP = (-0.3234, 0.2187, -0.3772, -1.0918)


def test_energy_conserved_during_swing():
    r = M.step(np.array(GOSWAMI_FP), GOSWAMI_SLOPE, record=True)
    tr = r.trajectory
    # energy() uses vertical heights with the stance foot as datum: the stance foot does
    # not move during the step, so the total is constant.
    e = [energy(P, np.concatenate([q, qd])) for q, qd in zip(tr.q, tr.qd)]
    assert np.ptp(e) < 1e-8 * abs(e[0]) + 1e-9


def test_impact_matches_goswami_closed_form():
    # Goswami eq.: Q⁺(α) q̇⁺ = Q⁻(α) q̇⁻, q = (θ_ns, θ_s), α = half inter-leg angle.
    m, mh, a, b, l = P.m, P.m_H, P.a, P.b, P.l
    y = np.array([0.27, -0.33, -1.7, -1.4])           # just before heel strike
    alpha = 0.5 * (y[0] - y[1])
    c = math.cos(2 * alpha)
    Qm = np.array([[-m * a * b, -m * a * b + (mh * l * l + 2 * m * a * l) * c],
                   [0.0, -m * a * b]])
    Qp = np.array([[m * b * (b - l * c), m * l * (l - b * c) + m * a * a + mh * l * l],
                   [m * b * b, -m * b * l * c]])
    yp = impact(P, y)
    assert yp[:2] == pytest.approx([y[1], y[0]])
    assert Qp @ yp[2:] == pytest.approx(Qm @ y[2:], rel=1e-12, abs=1e-12)
    assert kinetic_energy(P, yp) < kinetic_energy(P, y)


def test_fixed_point_at_3_degrees_matches_published():
    g = find_gait(M, GOSWAMI_SLOPE)
    assert g.outcome is Outcome.CONVERGED
    assert g.state == pytest.approx(GOSWAMI_FP, abs=1e-3)
    assert g.stable and g.max_abs_eigenvalue < 1
    # section constraint: both feet on the slope
    assert g.state[0] + g.state[1] == pytest.approx(-2 * GOSWAMI_SLOPE, abs=1e-12)
    # one trivial multiplier from that constraint, set aside
    assert len(g.trivial_eigenvalues) == 1 and abs(g.trivial_eigenvalues[0]) < 1e-6
    assert len(g.eigenvalues) == 3
    assert g.step_length == pytest.approx(2 * P.l * math.sin(0.5 * (g.state[1] - g.state[0])),
                                          rel=1e-6)


def test_fixed_point_converges_with_tolerance():
    pts = [find_gait(CompassWalker(P, rtol=r, atol=r / 10), GOSWAMI_SLOPE).state
           for r in (1e-7, 1e-9, 1e-12)]
    assert np.max(np.abs(pts[1] - pts[2])) < 1e-7
    assert np.max(np.abs(pts[1] - pts[2])) < np.max(np.abs(pts[0] - pts[2]))


@pytest.mark.slow
def test_period_doubling_between_4_and_5_degrees():
    slopes = np.radians(np.arange(3.0, 5.01, 0.25))
    c = continue_in_slope(M, slopes, find_gait(M, slopes[0]).state)
    lam = [g.max_abs_eigenvalue for g in c.gaits]
    assert all(g.outcome is Outcome.CONVERGED for g in c.gaits)
    i = next(k for k, v in enumerate(lam) if v > 1)
    assert 4.0 < math.degrees(slopes[i]) <= 5.0
    crit = c.gaits[i].eigenvalues[0]
    assert abs(crit.imag) < 1e-9 and crit.real < -1    # flip bifurcation


def test_equal_masses_scale_out():
    # Scaling all masses leaves the motion unchanged; scaling g by s scales time by 1/√s.
    g0 = find_gait(M, GOSWAMI_SLOPE)
    g1 = find_gait(CompassWalker(CompassParams(m=10, m_H=20)), GOSWAMI_SLOPE)
    g2 = find_gait(CompassWalker(CompassParams(g=4 * 9.81)), GOSWAMI_SLOPE)
    assert g1.state == pytest.approx(g0.state, abs=1e-8)
    assert g2.state[:2] == pytest.approx(g0.state[:2], abs=1e-8)
    assert g2.state[2:] == pytest.approx(2 * g0.state[2:], abs=1e-7)
    assert g2.step_period == pytest.approx(g0.step_period / 2, rel=1e-7)


def test_overrides_and_bad_values():
    assert CompassParams().with_overrides(["m_H=8"]).m_H == 8
    with pytest.raises(CompassParameterError, match="allowed"):
        CompassParams().with_overrides(["mass=3"])
    with pytest.raises(CompassParameterError):
        CompassParams(a=-1)
    with pytest.raises(ValueError):
        M.step(np.zeros(3), GOSWAMI_SLOPE)

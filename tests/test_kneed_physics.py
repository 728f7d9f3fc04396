"""Kneed walker physics: conservation laws, symmetry, convergence, engines, compass limit."""

import math
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from pipeline.model import PlanarLeg, PlanarWalker, thesis_nominal
from pipeline.dynamics import _kneed_generated as gen
from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.kneed import KneedWalker, table_3_1_state
from pipeline.dynamics.outcomes import Outcome

SLOPE = math.radians(-3.0)


def _energy(y, p):
    e = np.empty(2)
    gen.energy(y[:6], y[6:12], p, e)
    return e.sum()


@pytest.mark.parametrize("knee", ["plastic", "locked"])
def test_energy_conserved_between_impacts(knee):
    P = thesis_nominal().with_values({"d": 0.0})
    w = KneedWalker(P, knee=knee, heel_strike="bilateral")
    p, kp = w.setup(SLOPE)
    y0 = w.initial_full_state(table_3_1_state(), p)
    mode = np.array([1, 0, 1, int(knee == "locked"), 0])
    mask = np.zeros(E.N_EV, dtype=np.int64)
    if knee == "plastic":
        mask[E.E_KNEE2HIT] = 1
    st, ev, t, y, *_ = E.integrate_fast(y0, 0.0, 0.3, p, mode, kp, mask, 1e-12, 1e-14, 0.0, False)
    assert t > 0.2
    e0, e1 = _energy(y0, p), _energy(y, p)
    assert abs(e1 - e0) / abs(e0) <= 1e-8


def test_energy_drifts_without_rolling_constraint_being_workless():
    """Control: the same check sees the energy a knee damper takes out (test can fail)."""
    P = thesis_nominal()
    w = KneedWalker(P, knee="compliant", heel_strike="bilateral")
    p, kp = w.setup(SLOPE)
    r = w.step(table_3_1_state(), SLOPE, record=True)
    assert r.outcome is Outcome.STEP
    tr = r.trajectory
    y0 = np.concatenate([tr.q[0], tr.qd[0]])
    y1 = np.concatenate([tr.q[-1], tr.qd[-1]])
    assert _energy(y0, p) - _energy(y1, p) > 1e-3


def test_angular_momentum_about_new_contact_conserved_at_heel_strike():
    """Unilateral heel strike (trailing foot leaves): L about the new contact is conserved."""
    w = KneedWalker(thesis_nominal(), knee="plastic", heel_strike="unilateral")
    p, _ = w.setup(SLOPE)
    r = w.step(table_3_1_state(), SLOPE)
    assert r.outcome is Outcome.STEP and not r.metrics["trailing_foot_stays"]
    y = r.metrics["pre_impact_state"]
    qd_post = r.metrics["post_impact_qd"]
    g2 = np.empty(5)
    gen.geom2(y[:6], p, g2)
    L0, L1 = np.empty(1), np.empty(1)
    gen.angular_momentum(y[:6], y[6:12], p, g2[0], 0.0, L0)
    gen.angular_momentum(y[:6], qd_post, p, g2[0], 0.0, L1)
    assert abs(L0[0]) > 0.1
    assert L1[0] == pytest.approx(L0[0], rel=1e-10)
    # and the velocities did jump
    assert np.abs(qd_post - y[6:12]).max() > 0.1


def test_symmetric_legs_left_step_mirrors_right():
    w = KneedWalker(thesis_nominal(), knee="plastic", heel_strike="bilateral")
    a = w.step(table_3_1_state(), SLOPE, stance="outer")
    b = w.step(table_3_1_state(), SLOPE, stance="inner")
    assert a.outcome is Outcome.STEP and w.symmetric
    np.testing.assert_allclose(a.x_next, b.x_next, atol=1e-12)


def test_unequal_legs_stance_argument_selects_the_leg():
    P = thesis_nominal()
    heavy = replace(P.outer, m_B=0.30, I_B=0.0036)
    A = replace(P, outer=heavy)
    B = replace(P, inner=heavy)
    x0 = table_3_1_state()
    ra = KneedWalker(A, knee="plastic", heel_strike="bilateral").step(x0, SLOPE, stance="outer")
    rb = KneedWalker(B, knee="plastic", heel_strike="bilateral").step(x0, SLOPE, stance="inner")
    rc = KneedWalker(A, knee="plastic", heel_strike="bilateral").step(x0, SLOPE, stance="inner")
    assert ra.outcome is rb.outcome is Outcome.STEP
    np.testing.assert_allclose(ra.x_next, rb.x_next, atol=1e-12)
    assert np.abs(ra.x_next - rc.x_next).max() > 1e-4


def test_fixed_step_convergence_order():
    """DOPRI5 fixed steps over single stance: observed order ~5; a whole step converges."""
    P = thesis_nominal()
    x0 = table_3_1_state()
    w = KneedWalker(P, knee="plastic", heel_strike="bilateral")
    p, kp = w.setup(SLOPE)
    y0 = w.initial_full_state(x0, p)
    mode = np.array([1, 0, 1, 0, 0])
    mask = np.zeros(E.N_EV, dtype=np.int64)
    ref = E.integrate_fast(y0, 0.0, 0.25, p, mode, kp, mask, 0.0, 0.0, 2.5e-4, False)[3]
    errs = [np.abs(E.integrate_fast(y0, 0.0, 0.25, p, mode, kp, mask, 0.0, 0.0, h, False)[3]
                   - ref)[:12].max() for h in (8e-3, 4e-3, 2e-3)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    print("single-stance errors", errs, "orders", orders)
    assert min(orders) > 4.5
    # whole step (events, impacts): fixed steps and tolerances converge to the tight solution
    tight = KneedWalker(P, knee="plastic", rtol=1e-13, atol=1e-15, heel_strike="bilateral").step(x0, SLOPE)
    for kw, tol in ((dict(h_fixed=2e-3), 1e-6), (dict(rtol=1e-8, atol=1e-10), 1e-6),
                    (dict(rtol=1e-11, atol=1e-13), 1e-7)):
        r = KneedWalker(P, knee="plastic", **kw, heel_strike="bilateral").step(x0, SLOPE)
        assert np.abs(r.x_next - tight.x_next).max() < tol, kw
    loose = KneedWalker(P, knee="plastic", rtol=1e-5, atol=1e-7, heel_strike="bilateral").step(x0, SLOPE)
    assert np.abs(loose.x_next - tight.x_next).max() > np.abs(r.x_next - tight.x_next).max()


def test_table_3_1_is_in_double_support():
    """Independent geometry (not the generated code): swing foot height at Table 3-1."""
    leg = thesis_nominal().outer
    x = table_3_1_state()

    def foot_centre(tU, tK):  # relative to the hip, slope frame
        phi = tU + tK
        a = lambda b: np.array([math.sin(b), -math.cos(b)])
        pp = lambda b: np.array([math.cos(b), math.sin(b)])
        return leg.L_U * a(tU) + (leg.L_B - leg.R * math.cos(leg.eps)) * a(phi) + leg.R * math.sin(leg.eps) * pp(phi)

    c1 = foot_centre(x[0], x[1])
    c2 = foot_centre(x[2], x[3])
    hip_y = leg.R - c1[1]
    h2 = hip_y + c2[1] - leg.R
    assert abs(h2) < 5e-6
    # and the engine agrees
    w = KneedWalker(thesis_nominal(), heel_strike="bilateral")
    p, kp = w.setup(SLOPE)
    y = w.initial_full_state(x, p)
    assert w.clearance(y[:6], p, kp) == pytest.approx(h2, abs=1e-12)


@pytest.mark.parametrize("knee", ["plastic", "compliant"])
def test_fast_and_reference_engines_agree(knee):
    P = thesis_nominal()
    x0 = table_3_1_state()
    a = KneedWalker(P, engine="fast", knee=knee, heel_strike="bilateral").step(x0, SLOPE)
    b = KneedWalker(P, engine="reference", knee=knee, heel_strike="bilateral").step(x0, SLOPE)
    assert a.outcome is b.outcome is Outcome.STEP
    np.testing.assert_allclose(a.x_next, b.x_next, atol=1e-6)
    assert a.t_step == pytest.approx(b.t_step, abs=1e-6)


def test_compliant_and_plastic_knee_give_nearly_the_same_step():
    P = thesis_nominal()
    x0 = table_3_1_state()
    a = KneedWalker(P, knee="compliant", heel_strike="bilateral").step(x0, SLOPE)
    b = KneedWalker(P, knee="plastic", heel_strike="bilateral").step(x0, SLOPE)
    np.testing.assert_allclose(a.x_next, b.x_next, atol=5e-3)


# -- compass-gait limit -------------------------------------------------------------------

def _compass(m, b, I, L, M, slope):
    """Point-foot compass with rigid legs, written directly (2 DOF, stance foot pivot)."""
    ts, tw, tsd, twd = sp.symbols("ts tw tsd twd")
    a = lambda t: sp.Matrix([sp.sin(t), -sp.cos(t)])
    H = -L * a(ts)
    Gs, Gw = H + b * a(ts), H + b * a(tw)
    q, qd = sp.Matrix([ts, tw]), sp.Matrix([tsd, twd])
    v = lambda r: r.jacobian(q) * qd
    T = (M * v(H).dot(v(H)) + m * v(Gs).dot(v(Gs)) + m * v(Gw).dot(v(Gw))) / 2 + I * (tsd**2 + twd**2) / 2
    g = 9.81
    V = g * sum(mm * (r[1] * sp.cos(slope) + r[0] * sp.sin(slope)) for mm, r in ((M, H), (m, Gs), (m, Gw)))
    Mm = sp.hessian(T, qd)
    rhs = sp.Matrix([sp.diff(T, qi) - sp.diff(V, qi) for qi in q])
    # d/dt(dT/dqd) = M qdd + sum_j dM/dq_j qd_j qd
    Mdot = sum((sp.diff(Mm, qi) * qdi for qi, qdi in zip(q, qd)), sp.zeros(2, 2))
    f_M = sp.lambdify((ts, tw), Mm)
    f_r = sp.lambdify((ts, tw, tsd, twd), rhs - Mdot * qd)
    # angular momentum about a point P for a given kinematic parametrisation
    px, py = sp.symbols("px py")

    def Lmom(Hp, Gs_, Gw_, ws, ww):
        def cross(r, vv):
            return (r[0] - px) * vv[1] - (r[1] - py) * vv[0]
        return M * cross(Hp, v(Hp)) + m * cross(Gs_, v(Gs_)) + m * cross(Gw_, v(Gw_)) + I * (ws + ww)

    L_pre = sp.lambdify((ts, tw, tsd, twd, px, py), Lmom(H, Gs, Gw, tsd, twd))
    # trailing leg (old stance) about the hip
    L_trail_pre = sp.lambdify((ts, tw, tsd, twd),
                              m * ((Gs[0] - H[0]) * v(Gs)[1] - (Gs[1] - H[1]) * v(Gs)[0]) + I * tsd)

    def ode(t, y):
        qdd = np.linalg.solve(np.array(f_M(y[0], y[1]), float), np.array(f_r(*y), float).ravel())
        return [y[2], y[3], qdd[0], qdd[1]]

    def strike(t, y):  # swing foot height, after passing
        return L * math.cos(y[0]) - L * math.cos(y[1]) if y[1] > y[0] else -1.0
    strike.terminal = True
    strike.direction = 1

    def step(x):
        sol = solve_ivp(ode, (0, 3), x, events=strike, rtol=1e-12, atol=1e-13, method="DOP853")
        y = sol.y_events[0][0]
        ts_, tw_, tsd_, twd_ = y
        # new pivot at the swing foot
        hip = np.array([-L * math.sin(ts_), L * math.cos(ts_)])
        P2 = hip + L * np.array([math.sin(tw_), -math.cos(tw_)])
        Lc = L_pre(*y, P2[0], P2[1])
        Lh = L_trail_pre(*y)
        # post: new stance = old swing (angle tw_), new swing = old stance (angle ts_), pivot P2
        def post(ws, ww):
            # hip velocity rotating about P2 with rate ws
            rH = hip - P2
            vH = np.array([-ws * rH[1], ws * rH[0]])
            rGs = hip + b * np.array([math.sin(tw_), -math.cos(tw_)])  # new stance CoM
            rGw = hip + b * np.array([math.sin(ts_), -math.cos(ts_)])  # new swing CoM
            vGs = np.array([-ws * (rGs - P2)[1], ws * (rGs - P2)[0]])
            vGw = vH + np.array([-ww * (rGw - hip)[1], ww * (rGw - hip)[0]])
            cr = lambda r, vv, o: (r[0] - o[0]) * vv[1] - (r[1] - o[1]) * vv[0]
            Lc_ = M * cr(hip, vH, P2) + m * cr(rGs, vGs, P2) + m * cr(rGw, vGw, P2) + I * (ws + ww)
            Lh_ = m * cr(rGw, vGw, hip) + I * ww
            return np.array([Lc_, Lh_])
        A = np.column_stack([post(1, 0), post(0, 1)])
        ws, ww = np.linalg.solve(A, [Lc, Lh])
        return np.array([tw_, ts_, ws, ww]), sol.t_events[0][0]

    return step


def test_locked_point_foot_limit_reproduces_compass_gait():
    leg = PlanarLeg(m_U=2.0, I_U=0.02, L_U=0.5, l_U=0.2, m_B=3.0, I_B=0.03, L_B=0.5, l_B=0.3,
                    l_BX=0.0, R=1e-7, eps=0.0, k=0.0, d=0.0, knee_stop=0.0)
    P = PlanarWalker(outer=leg, inner=leg, M=10.0)
    m = leg.m_U + leg.m_B
    b = (leg.m_U * leg.l_U + leg.m_B * (leg.L_U + leg.l_B)) / m
    I = leg.I_U + leg.I_B + leg.m_U * (leg.l_U - b) ** 2 + leg.m_B * (leg.L_U + leg.l_B - b) ** 2
    compass = _compass(m, b, I, leg.L_U + leg.L_B, P.M, SLOPE)
    x0 = np.array([0.2, 0.0, -0.25, 0.0, -1.1, 0.0, 0.5, 0.0])
    xc, tc = compass(x0[[0, 2, 4, 6]])
    w = KneedWalker(P, knee="locked", ignore_early_scuff=True, foot_arc=(-1.0, 1.0), mu=50.0, heel_strike="bilateral")
    r = w.step(x0, SLOPE)
    assert r.outcome is Outcome.STEP
    assert r.t_step == pytest.approx(tc, abs=1e-6)
    np.testing.assert_allclose(r.x_next[[0, 2, 4, 6]], xc, atol=2e-6)
    assert not r.metrics["trailing_foot_stays"]

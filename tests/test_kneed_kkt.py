"""The kneed walker's constrained dynamics (``kneed_eom.kkt``) and impact (``impulse``)
against the full saddle-point systems solved by numpy, for every constraint set.

Both compiled functions eliminate a locked knee's coordinate (its q̈ or q̇⁺ is 0) and get
the lock's torque from its own row; their scratch arrays live on the stack. The reference
here keeps every constraint as a Lagrange multiplier:

    [M  −Γᵀ] [q̈]   [Q − h]        [M  −Γᵀ] [q̇⁺]   [M q̇]
    [Γ   0 ] [λ] = [  γ  ]   and  [Γ   0 ] [ ι ] = [ 0  ].
"""

import itertools

import numpy as np
import pytest

from pipeline.model import thesis_nominal
from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.kneed import KneedWalker

ROWS = ("f1", "f2", "k1", "k2")


@pytest.fixture(scope="module")
def walker():
    m = KneedWalker(thesis_nominal())
    p, kp = m.setup(np.radians(-2.0), "outer")
    x0 = m.default_guess(np.radians(-2.0))
    return m, p, kp, m.initial_full_state(x0, p)


def _gamma_rows(q, qd, p, active):
    """Γ (m, 6), γ (m,) and the multiplier names of the active constraints, in the
    order [f1 x, f1 n, f2 x, f2 n, k1, k2]."""
    G, g, names = [], [], []
    for leg, (fx, fn) in ((1, ("f1x", "f1n")), (2, ("f2x", "f2n"))):
        if active[leg - 1]:
            J, c = np.empty((2, 6)), np.empty(2)
            (E.PY.contact1 if leg == 1 else E.PY.contact2)(q, qd, p, J, c)
            G += [J[0], J[1]]
            g += [-c[0], -c[1]]
            names += [fx, fn]
    for k, idx in ((2, 3), (3, 5)):
        if active[k]:
            e = np.zeros(6)
            e[idx] = 1.0
            G.append(e)
            g.append(0.0)
            names.append(ROWS[k])
    return np.array(G).reshape(-1, 6), np.array(g), names


def _saddle(M, G, top, bottom):
    m = G.shape[0]
    A = np.zeros((6 + m, 6 + m))
    A[:6, :6] = M
    A[:6, 6:] = -G.T
    A[6:, :6] = G
    return np.linalg.solve(A, np.concatenate([top, bottom]))


def _states(y0, n=6, seed=0):
    rng = np.random.default_rng(seed)
    return [y0 + rng.normal(0.0, 0.05, y0.shape) for _ in range(n)]


LAM_INDEX = {"f1x": E.L_F1, "f1n": E.L_N1, "f2x": E.L_F2, "f2n": E.L_N2, "k1": E.L_T1,
             "k2": E.L_T2}


@pytest.mark.parametrize("ns", [E.FAST, E.PY], ids=["fast", "python"])
@pytest.mark.parametrize("mode", [m for m in itertools.product((0, 1), repeat=5)
                                  if not (m[3] and m[4])])
def test_kkt_matches_the_full_saddle_point_system(walker, ns, mode):
    m, p, kp, y0 = walker
    mode = np.array(mode, dtype=np.int64)
    for y in _states(y0):
        q, qd = y[:6], y[6:12]
        M, h = np.empty((6, 6)), np.empty(6)
        E.PY.mass_matrix(q, p, M)
        E.PY.bias(q, qd, p, h)
        Q = np.zeros(6)
        if mode[E.M_SPRING] and not mode[E.M_K2]:
            Q[5] = min(0.0, -kp[E.KP_K] * (q[5] - kp[E.KP_STOP2]) - kp[E.KP_D] * qd[5])
        G, g, names = _gamma_rows(q, qd, p, [mode[0], mode[1], mode[2], mode[3]])
        ref = _saddle(M, G, Q - h, g)
        qdd, lam = np.empty(6), np.empty(6)
        ns.kkt(y, p, mode, kp, qdd, lam)
        scale = 1.0 + np.max(np.abs(ref))
        assert np.max(np.abs(qdd - ref[:6])) <= 1e-12 * scale
        for name, v in zip(names, ref[6:]):
            assert abs(lam[LAM_INDEX[name]] - v) <= 1e-12 * scale, name
        # the constraints hold and a locked knee does not move
        assert np.max(np.abs(G @ qdd - g), initial=0.0) <= 1e-11 * scale
        if mode[E.M_SPRING] and not mode[E.M_K2]:
            assert lam[E.L_T2] == Q[5]


@pytest.mark.parametrize("ns", [E.FAST, E.PY], ids=["fast", "python"])
def test_impulse_matches_the_full_system_and_dissipates(walker, ns):
    m, p, kp, y0 = walker
    for k in range(1, 5):
        for rows in itertools.combinations(range(4), k):
            active = np.zeros(4, dtype=np.int64)
            active[list(rows)] = 1
            for y in _states(y0, seed=k):
                q, qd = y[:6], y[6:12]
                M = np.empty((6, 6))
                E.PY.mass_matrix(q, p, M)
                G, _, names = _gamma_rows(q, qd, p, active)
                ref = _saddle(M, G, M @ qd, np.zeros(G.shape[0]))
                qd_p, imp = np.empty(6), np.empty(6)
                ns.impulse(q, qd, p, active, qd_p, imp)
                scale = 1.0 + np.max(np.abs(ref))
                assert np.max(np.abs(qd_p - ref[:6])) <= 1e-12 * scale
                slot = {"f1x": 0, "f1n": 1, "f2x": 2, "f2n": 3, "k1": 4, "k2": 5}
                for name, v in zip(names, ref[6:]):
                    assert abs(imp[slot[name]] - v) <= 1e-12 * scale, name
                assert np.max(np.abs(G @ qd_p)) <= 1e-11 * scale
                # a perfectly inelastic impact never adds kinetic energy
                assert qd_p @ M @ qd_p <= qd @ M @ qd * (1 + 1e-12)


def test_impact_names_its_impulses(walker):
    m, p, kp, y0 = walker
    qd_p, imp = m.impact(y0, p, ["f2", "k2", "f1"])
    assert set(imp) == {"f2x", "f2n", "k2", "f1x", "f1n"}
    assert qd_p[5] == 0.0

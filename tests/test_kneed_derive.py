"""Kneed walker derivation: generated code up to date, mass matrix vs thesis appendix A."""

import math

import numpy as np
import pytest

from pipeline.dynamics import _kneed_generated as gen
from pipeline.dynamics import kneed_derive


def _random_params(rng, l_UX=0.0):
    p = np.zeros(kneed_derive.N_P)
    p[0], p[1], p[2] = rng.uniform(1, 4), 9.81, rng.uniform(-0.1, 0.1)
    for i in range(2):
        leg = dict(m_U=rng.uniform(0.2, 1), I_U=rng.uniform(1e-3, 1e-2), L_U=rng.uniform(0.2, 0.4),
                   l_U=rng.uniform(0.05, 0.2), l_UX=l_UX, m_B=rng.uniform(0.1, 0.5),
                   I_B=rng.uniform(1e-3, 1e-2), L_B=rng.uniform(0.2, 0.4), l_B=rng.uniform(0.05, 0.2),
                   l_BX=rng.uniform(-0.03, 0.03), R=rng.uniform(0.05, 0.2), eps=rng.uniform(0, 0.5))
        for j, f in enumerate(kneed_derive.LEG_FIELDS):
            p[3 + 12 * i + j] = leg[f]
    return p


def _leg(p, i):
    return {f: p[3 + 12 * i + j] for j, f in enumerate(kneed_derive.LEG_FIELDS)}


def appendix_a(q, p):
    """Thesis appendix A entries, written out from the (OCR-garbled) text."""
    M = p[0]
    out = {}
    l1, l2 = _leg(p, 0), _leg(p, 1)
    mt = M + l1["m_B"] + l2["m_B"] + l1["m_U"] + l2["m_U"]
    out[(0, 0)] = out[(1, 1)] = mt
    out[(0, 1)] = 0.0
    for i, (leg, tU, tK) in enumerate(((l1, q[2], q[3]), (l2, q[4], q[5]))):
        a, b = 2 + 2 * i, 3 + 2 * i
        phi = tU + tK
        mB, mU, lB, lBX, LU, lU = leg["m_B"], leg["m_U"], leg["l_B"], leg["l_BX"], leg["L_U"], leg["l_U"]
        cx = lB * math.cos(phi) - lBX * math.sin(phi)
        cy = lBX * math.cos(phi) + lB * math.sin(phi)
        out[(0, a)] = mB * (cx + LU * math.cos(tU)) + lU * mU * math.cos(tU)
        out[(0, b)] = mB * cx
        out[(1, a)] = mB * (cy + LU * math.sin(tU)) + lU * mU * math.sin(tU)
        out[(1, b)] = mB * cy
        out[(a, a)] = (leg["I_B"] + leg["I_U"] + mB * ((cx + LU * math.cos(tU)) ** 2
                       + (cy + LU * math.sin(tU)) ** 2) + mU * lU ** 2)
        out[(a, b)] = leg["I_B"] + mB * (cx * (cx + LU * math.cos(tU)) + cy * (cy + LU * math.sin(tU)))
        out[(b, b)] = leg["I_B"] + mB * (cx ** 2 + cy ** 2)
    for i, j in ((2, 4), (2, 5), (3, 4), (3, 5)):
        out[(i, j)] = 0.0
    return out


def test_mass_matrix_symmetric_positive_definite():
    rng = np.random.default_rng(1)
    for _ in range(50):
        p = _random_params(rng, l_UX=rng.uniform(-0.02, 0.02))
        q = rng.uniform(-1, 1, 6)
        M = np.empty((6, 6))
        gen.mass_matrix(q, p, M)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0


def test_mass_matrix_matches_appendix_a():
    rng = np.random.default_rng(2)
    for _ in range(30):
        p = _random_params(rng)
        q = rng.uniform(-1, 1, 6)
        M = np.empty((6, 6))
        gen.mass_matrix(q, p, M)
        for (i, j), v in appendix_a(q, p).items():
            assert M[i, j] == pytest.approx(v, abs=1e-12), (i, j)
            assert M[j, i] == pytest.approx(v, abs=1e-12), (j, i)


def test_kinetic_energy_is_half_qd_M_qd():
    rng = np.random.default_rng(3)
    p = _random_params(rng, l_UX=0.01)
    q, qd = rng.uniform(-1, 1, 6), rng.uniform(-2, 2, 6)
    M = np.empty((6, 6))
    gen.mass_matrix(q, p, M)
    e = np.empty(2)
    gen.energy(q, qd, p, e)
    assert e[0] == pytest.approx(0.5 * qd @ M @ qd, rel=1e-12)


@pytest.mark.slow
def test_generated_module_is_up_to_date():
    assert kneed_derive.generate_source() == kneed_derive.GENERATED.read_text()

"""The package's one LU solver (:mod:`pipeline.dynamics.numerics.lu`): solutions against
numpy.linalg.solve, the documented statuses of singular and non-finite matrices, and
bit-identity with the two eliminations it replaced (written out below in plain Python:
the KKT solve's Gaussian elimination with divided multipliers, and the BDF's
factor/solve with reciprocal ones)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.dynamics.numerics.lu import LU_NONFINITE, LU_OK, LU_SINGULAR, lu_factor, lu_solve


def _system(rng, n):
    """A well-conditioned n × n system (cond < 1e3), with rows that need pivoting."""
    while True:
        a = rng.normal(size=(n, n))
        a[0, 0] = 1e-3 * a[0, 0]          # a small leading entry: the first step must pivot
        if np.linalg.cond(a) < 1e3:
            return a, rng.normal(size=n)


def _solve(a, b, n, divide, size=10):
    """Factor and solve in the leading block of larger buffers (as the KKT solve does)."""
    A = np.full((size, size), np.nan)
    A[:n, :n] = a
    x = np.full(size, np.nan)
    x[:n] = b
    piv = np.full(size, -1, dtype=np.int64)
    status = lu_factor(A, piv, n, divide)
    if status == LU_OK:
        lu_solve(A, piv, x, n)
    return status, x[:n]


@pytest.mark.parametrize("divide", [True, False])
@pytest.mark.parametrize("n", range(1, 11))
def test_random_systems_match_numpy(n, divide):
    rng = np.random.default_rng(n)
    for _ in range(20):
        a, b = _system(rng, n)
        status, x = _solve(a, b, n, divide)
        assert status == LU_OK
        ref = np.linalg.solve(a, b)
        assert np.max(np.abs(x - ref)) <= 1e-12 * (1.0 + np.max(np.abs(ref)))


def test_pivoting_handles_a_zero_leading_entry():
    a = np.array([[0.0, 1.0], [1.0, 0.0]])
    status, x = _solve(a, np.array([2.0, 3.0]), 2, True)
    assert status == LU_OK
    np.testing.assert_array_equal(x, [3.0, 2.0])


@pytest.mark.parametrize("divide", [True, False])
def test_singular_matrices_are_reported(divide):
    zero_column = np.array([[1.0, 0.0, 2.0], [3.0, 0.0, 1.0], [0.5, 0.0, 4.0]])
    rank_one = np.array([[1.0, 2.0], [2.0, 4.0]])     # the elimination leaves an exact 0
    for a in (zero_column, rank_one, np.zeros((3, 3))):
        n = a.shape[0]
        assert _solve(a, np.ones(n), n, divide)[0] == LU_SINGULAR


@pytest.mark.parametrize("divide", [True, False])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_matrices_are_reported(divide, bad):
    a = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]])
    a[1, 1] = bad                      # reached as a pivot candidate at step 1
    assert _solve(a, np.ones(3), 3, divide)[0] == LU_NONFINITE
    a = np.eye(3)
    a[2, 0] = bad                      # in the first column, below the pivot
    status = _solve(a, np.ones(3), 3, divide)[0]
    # inf is the column's largest magnitude; NaN compares false and is not chosen as the
    # pivot, but it poisons the rows below: the next pivot column is then NaN
    assert status == LU_NONFINITE


# -- the eliminations the solver replaced, in plain Python ------------------------------

def _old_kkt_solve(a, x, n):
    """The KKT solve's former Gaussian elimination (multipliers a_ik / a_kk, b eliminated
    alongside, rows swapped as it goes)."""
    for k in range(n):
        piv, big = k, abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big, piv = abs(a[i, k]), i
        if big == 0.0:
            raise ZeroDivisionError("singular KKT matrix")
        if piv != k:
            a[[k, piv]] = a[[piv, k]]
            x[k], x[piv] = x[piv], x[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        acc = x[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * x[j]
        x[k] = acc / a[k, k]


def _old_bdf_solve(A, b):
    """The BDF's former factor/solve (multipliers a_ik · (1 / a_kk), swaps recorded)."""
    n = A.shape[0]
    piv = np.zeros(n, dtype=np.int64)
    for k in range(n):
        pk, amax = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax, pk = abs(A[i, k]), i
        piv[k] = pk
        if pk != k:
            A[[k, pk]] = A[[pk, k]]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    for k in range(n):
        if piv[k] != k:
            b[k], b[piv[k]] = b[piv[k]], b[k]
    for i in range(n):
        for j in range(i):
            b[i] -= A[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@pytest.mark.parametrize("n", [3, 6, 7, 9, 10, 15])
def test_bit_identical_to_the_replaced_eliminations(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(30):
        a, b = _system(rng, n)
        old = b.copy()
        _old_kkt_solve(a.copy(), old, n)
        np.testing.assert_array_equal(_solve(a, b, n, True, size=max(n, 10))[1], old)
        old = b.copy()
        _old_bdf_solve(a.copy(), old)
        np.testing.assert_array_equal(_solve(a, b, n, False, size=max(n, 10))[1], old)


def test_the_two_roundings_differ():
    """Why ``divide`` exists: the two multiplier roundings give different last bits."""
    rng = np.random.default_rng(7)
    differ = 0
    for _ in range(50):
        a, b = _system(rng, 10)
        differ += not np.array_equal(_solve(a, b, 10, True)[1], _solve(a, b, 10, False)[1])
    assert differ > 0

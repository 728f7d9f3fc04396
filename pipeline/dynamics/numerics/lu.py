"""LU factorisation with partial pivoting for the small dense systems of the dynamics.

The one linear solver of :mod:`pipeline.dynamics`: the kneed walker's constrained
dynamics and impacts (:func:`pipeline.dynamics.kneed_eom.constrained`, a new KKT matrix of
order ≤ 10 at every right-hand-side evaluation) and the BDF's Newton matrix I − c J
(:mod:`pipeline.dynamics.numerics.bdf`, factored once and reused over steps and replays).

``lu_factor(a, piv, n, divide)`` overwrites the leading ``n × n`` block of ``a`` with its
factors P a = L U (U on and above the diagonal, the multipliers of the unit lower
triangular L below it) and ``piv[:n]`` with the row swaps (row k was swapped with row
``piv[k]`` at step k); ``lu_solve(a, piv, b, n)`` then overwrites ``b[:n]`` with the
solution of a x = b. Both are numba-compiled and allocate nothing.

Singular matrices
-----------------
``lu_factor`` returns a status: :data:`LU_OK`, or it stops at the first pivot column
whose largest magnitude is 0 (:data:`LU_SINGULAR`: the matrix is singular) or not finite
(:data:`LU_NONFINITE`: NaN or inf in the matrix). After a status other than ``LU_OK``
``a`` and ``piv`` are partly overwritten and must not be passed to ``lu_solve``; the
caller decides what the failure means (the KKT solve raises ``ZeroDivisionError`` for a
singular matrix and returns NaN for a non-finite one; the BDF counts either as a failed
Newton iteration). Near-singular matrices are not detected: their solutions are as
accurate as partial pivoting makes them.

Rounding of the multipliers
---------------------------
``divide`` selects how the multipliers are rounded: ``l_ik = a_ik / u_kk`` (True, the KKT
solve) or ``l_ik = a_ik · (1 / u_kk)`` (False, the BDF: one division per column). The two
differ in the last bit; each caller keeps the one its pinned results were computed with
(``tests/data/engine_fingerprint.json`` and the committed maps, whose max |λ| are finite
differences of 1e-8 and so move with any last-bit change).
"""

from __future__ import annotations

import numpy as np
from numba import njit

LU_OK, LU_SINGULAR, LU_NONFINITE = 0, 1, 2


@njit(cache=True, inline="always")
def lu_factor(a, piv, n, divide):
    """Factor ``a[:n, :n]`` in place (P a = L U, partial pivoting).

    Parameters
    ----------
    a : ndarray (≥ n, ≥ n), float64
        The matrix; overwritten with U (on and above the diagonal) and the multipliers
        of L (below it).
    piv : ndarray (≥ n,), int64
        Filled with the row swaps: at step k row k was swapped with row ``piv[k]`` ≥ k.
    n : int
        Order of the system.
    divide : bool
        Multipliers rounded as ``a_ik / u_kk`` (True) or ``a_ik · (1 / u_kk)`` (False).

    Returns
    -------
    int
        :data:`LU_OK`, :data:`LU_SINGULAR` or :data:`LU_NONFINITE` (module docstring).
    """
    for k in range(n):
        pk = k
        amax = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > amax:
                amax = v
                pk = i
        if amax == 0.0:
            return LU_SINGULAR
        if not np.isfinite(amax):
            return LU_NONFINITE
        piv[k] = pk
        if pk != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[pk, j]
                a[pk, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            if divide:
                a[i, k] = a[i, k] / a[k, k]
            else:
                a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return LU_OK


@njit(cache=True, inline="always")
def lu_solve(a, piv, b, n):
    """Overwrite ``b[:n]`` with the solution x of the factored system (``a``, ``piv`` from
    :func:`lu_factor` with status ``LU_OK``): the row swaps, then forward substitution
    with L and back substitution with U."""
    for k in range(n):
        pk = piv[k]
        if pk != k:
            tmp = b[k]
            b[k] = b[pk]
            b[pk] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]

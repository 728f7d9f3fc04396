"""Numba variable-order (1–5) variable-step NDF/BDF integrator with event location.

A drop-in alternative to :mod:`pipeline.dynamics.numerics.dopri5` (Dormand–Prince 5(4)) for stiff
phases: ``bind(rhs, mon, tag)`` returns compiled ``(integrate, replay)``;
``integrate(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record, n_ev, n_acc,
tape_ops, tape_lu, tape_piv, tape_n, max_steps=200000)`` has the same arguments (but
the tape's), the same event/accumulator/trajectory semantics and the same return value
``(status, event, t, y, acc, traj_t, traj_y, n_steps)`` (statuses
:data:`~pipeline.dynamics.numerics.dopri5.STATUS_EVENT` … ``STATUS_HMIN``).

Tape: with buffers from :func:`new_tape` (:func:`no_tape`: none) ``integrate`` records
its decisions (the initial step, every rescaling of ``D``, the orders, and per accepted
step its end time, its number of Newton corrections and the LU they used);
:func:`replay` repeats exactly those operations from a nearby start and ends on the
recorded event's root on the last step's dense output: a smooth function of the start
(the adaptive BDF's own map jumps with its Newton and order decisions).

Code: :func:`integrate` is the step loop. A step is the predictor (:func:`_predict`), the
Newton corrector (:func:`_correct`: :func:`_newton` with the LU of I − c J from
:func:`_newton_matrix` and :mod:`~pipeline.dynamics.numerics.lu`, and on a failure the
finite-difference Jacobian :func:`_num_jac`), error control (:func:`_error_norm`, the
rejection factor, :func:`_rescale` of the differences), event location on the accepted
step (:func:`_locate_events`) and, after ``k + 1`` equal steps, the order and step-size
selection (:func:`_select_order`); the first step size is :func:`_initial_step`'s. The
functions that call ``rhs``/``mon`` or another file's functions are templates compiled
per (rhs, mon) pair by :func:`bind`.

What is scipy's
---------------
The stepping algorithm is a faithful port of :class:`scipy.integrate.BDF`
(``scipy/integrate/_ivp/bdf.py``, scipy 1.17): the NDF coefficients ``kappa`` (Shampine &
Reichelt, the MATLAB ode15s formulas), the modified-divided-difference array ``D``
(``MAX_ORDER + 3`` rows) rescaled by ``change_D`` whenever the step size changes, the
simplified Newton iteration (at most 4 iterations, scipy's convergence-rate test and
tolerance ``max(10 eps / rtol, min(0.03, sqrt(rtol)))``) with an LU factorisation of
``I - (h / alpha_k) J`` that is reused across steps and refactored only after an
order/step change, a Newton failure or the cut of the last step to ``t_end`` (as in
scipy it is kept after an error-test rejection), the Jacobian recomputed (at the
predictor) only when Newton fails with a Jacobian that was not fresh (a failure with a
fresh one halves the step), the local error estimate ``error_const[k] * d``
in the RMS norm scaled by ``atol + rtol |y_new|``, the step rejection factor
``max(0.2, safety * err ** (-1 / (k + 1)))``, and the order/step selection after
``k + 1`` equal steps among orders ``k - 1, k, k + 1`` (growth capped at 10). The
finite-difference Jacobian is scipy's ``num_jac`` (forward differences along the sign
of ``f``, per-component factor starting at ``sqrt(eps)``, scaled by ``max(|y|, atol)``,
adapted from call to call; dense version). The initial step is scipy's
``select_initial_step`` (error-estimator order 1), additionally capped at 1e-3 s as in
:mod:`~pipeline.dynamics.numerics.dopri5`.

What differs
------------
* Events are located on the accepted step's **dense output** (scipy's
  ``BdfDenseOutput``: the Newton backward-difference polynomial of the step's order
  through ``y_n, y_{n-1}, …`` built from ``D``), by Illinois regula falsi on the time
  (to ~1e-13 max(1, |t|)); the event state is the dense output at the event time. (The
  DOPRI5 engine instead takes a fresh RK step of length ``tau``; a fresh BDF step would
  need the multistep history of a different step size.) The polynomial used is the
  one of the step just taken (its order and size), before the order/step change that
  may follow the step.
* Event semantics as :mod:`~pipeline.dynamics.numerics.dopri5`: event k (``mask[k] != 0``)
  fires when ``g[k]`` goes from ``>= 0`` (at the step start) to ``< 0`` (at the step
  end) within an accepted step; ``mask[k] == 2``: a start value below 0 counts as 0.
  The earliest firing event wins and the integration returns at it.
* Accumulators (start −inf) keep the max of ``a`` over the start state, every accepted
  step's end state and the event state.
* ``h_fixed`` is **ignored** (BDF is always adaptive).
* Robustness: a non-finite ``rhs``/state at the start returns ``STATUS_NONFINITE``; a
  non-finite value during a Newton iteration counts as a Newton failure, a non-finite
  Newton solution or error norm as a rejected step (scipy would accept a NaN error
  norm); a singular ``I - (h / alpha_k) J`` counts as a Newton failure. Step sizes below
  ``10 ulp(t)`` give ``STATUS_HMIN`` (scipy's "step size too small"), or
  ``STATUS_NONFINITE`` if the rejections of that step were caused by non-finite values
  (the DOPRI5 engine returns ``STATUS_HMIN`` there), so the integration always
  terminates. No ``max_step``.
* The number of RHS evaluations is not returned (the 8-tuple is kept); count them with a
  counting ``rhs`` if needed (see ``benchmarks/bench_bdf.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pipeline.dynamics.numerics.dopri5 import (  # noqa: F401  (STATUS_* re-exported)
    GRAZE_BELOW, MASK_GRAZE, STATUS_EVENT, STATUS_HMIN, STATUS_MAXSTEPS, STATUS_NONFINITE,
    STATUS_TEND, all_finite, mon, record_sample, rhs, secant_update, start_events)
from pipeline.dynamics.numerics.lu import LU_OK, lu_factor, lu_solve
from pipeline.dynamics.numerics.specialise import specialise

MAX_ORDER = 5
NEWTON_MAXITER = 4
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps

_KAPPA = np.array([0.0, -0.1850, -1 / 9, -0.0823, -0.0415, 0.0])
_GAMMA = np.concatenate(([0.0], np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
_ALPHA = (1.0 - _KAPPA) * _GAMMA
_ERROR_CONST = _KAPPA * _GAMMA + 1.0 / np.arange(1, MAX_ORDER + 2)

# scipy.integrate._ivp.common num_jac constants
_NJ_DIFF_REJECT = EPS ** 0.875
_NJ_DIFF_SMALL = EPS ** 0.75
_NJ_DIFF_BIG = EPS ** 0.25
_NJ_MIN_FACTOR = 1e3 * EPS
_NJ_INCREASE = 10.0
_NJ_DECREASE = 0.1


# ---------------------------------------------------------------------------------------
# Pure helpers (they call only this file's functions: cached as they are)


@njit(cache=True)
def _compute_R(order, factor):
    """scipy ``compute_R``: matrix (order+1, order+1) changing the differences array."""
    m = np.zeros((order + 1, order + 1))
    for j in range(order + 1):
        m[0, j] = 1.0
    for i in range(1, order + 1):
        for j in range(1, order + 1):
            m[i, j] = (i - 1 - factor * j) / i
    for i in range(1, order + 1):
        for j in range(order + 1):
            m[i, j] *= m[i - 1, j]
    return m


@njit(cache=True)
def _change_D(D, order, factor):
    """scipy ``change_D``: rescale ``D[:order+1]`` in place for a step-size factor."""
    R = _compute_R(order, factor)
    U = _compute_R(order, 1.0)
    k = order + 1
    RU = R @ U
    n = D.shape[1]
    new = np.zeros((k, n))
    for i in range(k):
        for j in range(k):
            c = RU[j, i]
            if c != 0.0:
                for q in range(n):
                    new[i, q] += c * D[j, q]
    D[:k] = new


@njit(cache=True)
def _rms(x, scale):
    s = 0.0
    for i in range(x.shape[0]):
        s += (x[i] / scale[i]) ** 2
    return np.sqrt(s / x.shape[0])


@njit(cache=True)
def _predict(D, order, y_predict, psi):
    """scipy's predictor ``y_predict`` = Σ_{j≤k} D_j and ``psi`` = Σ_{1≤j≤k} γ_j D_j / α_k
    of a step of order k from the differences D."""
    n = D.shape[1]
    for i in range(n):
        s = 0.0
        for j in range(order + 1):
            s += D[j, i]
        y_predict[i] = s
        q = 0.0
        for j in range(1, order + 1):
            q += D[j, i] * _GAMMA[j]
        psi[i] = q / _ALPHA[order]


@njit(cache=True)
def _update_D(D, d, order):
    """scipy's update of the differences after an accepted step with correction d."""
    n = D.shape[1]
    for i in range(n):
        D[order + 2, i] = d[i] - D[order + 1, i]
        D[order + 1, i] = d[i]
    for j in range(order, -1, -1):
        for i in range(n):
            D[j, i] += D[j + 1, i]


@njit(cache=True)
def _dense(tq, t_new, h, order, D, out):
    """scipy ``BdfDenseOutput`` at ``tq`` for the step ending at ``t_new`` of size h."""
    n = D.shape[1]
    for i in range(n):
        out[i] = D[0, i]
    pr = 1.0
    for j in range(order):
        pr *= (tq - (t_new - h * j)) / (h * (j + 1))
        for i in range(n):
            out[i] += D[j + 1, i] * pr


@njit(cache=True)
def _pow_neg(e, q):
    """``e ** (-1/q)`` with numpy's errstate(divide='ignore') semantics for 0 and inf."""
    if e == 0.0:
        return np.inf
    if e == np.inf:
        return 0.0
    return e ** (-1.0 / q)


@njit(cache=True)
def _error_norm(order, d, y_new, rtol, atol, scale, err):
    """The local error estimate's RMS norm ``error_const[k] · d`` scaled by ``atol + rtol
    |y_new|`` (fills ``scale`` and ``err``, which the order selection reuses)."""
    for i in range(y_new.shape[0]):
        scale[i] = atol + rtol * abs(y_new[i])
        err[i] = _ERROR_CONST[order] * d[i]
    return _rms(err, scale)


@njit(cache=True)
def _select_order(D, order, error_norm, safety, scale, err):
    """scipy's order and step-size selection after ``order + 1`` equal steps: among
    orders k − 1, k, k + 1 the one whose error estimate allows the largest step.
    Returns ``(delta, factor)``: the order change (−1, 0, 1) and the step-size factor
    (capped at ``MAX_FACTOR``). ``err`` scratch."""
    n = D.shape[1]
    if order > 1:
        for i in range(n):
            err[i] = _ERROR_CONST[order - 1] * D[order, i]
        e_m = _rms(err, scale)
    else:
        e_m = np.inf
    if order < MAX_ORDER:
        for i in range(n):
            err[i] = _ERROR_CONST[order + 1] * D[order + 2, i]
        e_p = _rms(err, scale)
    else:
        e_p = np.inf
    fm = _pow_neg(e_m, order)
    fk = _pow_neg(error_norm, order + 1)
    fp = _pow_neg(e_p, order + 2)
    delta = -1
    fmax = fm
    if fk > fmax:
        delta = 0
        fmax = fk
    if fp > fmax:
        delta = 1
        fmax = fp
    return delta, min(MAX_FACTOR, safety * fmax)


# tape: the decisions of an integration, to replay it from a nearby start (``replay``)
OP_INIT, OP_CHANGE, OP_ORDER, OP_STEP = 0, 1, 2, 3
TAPE_OPS, TAPE_LUS, TAPE_OVERFLOW = 0, 1, 2     # tape_n slots


@njit(cache=True)
def _tape_op(ops, tape_n, code, a, b, c):
    k = tape_n[TAPE_OPS]
    if k < ops.shape[0]:
        ops[k, 0] = code
        ops[k, 1] = a
        ops[k, 2] = b
        ops[k, 3] = c
        tape_n[TAPE_OPS] = k + 1
    else:
        tape_n[TAPE_OVERFLOW] = 1


@njit(cache=True)
def _tape_lu(tape_lu, tape_piv, tape_n, LU, piv):
    k = tape_n[TAPE_LUS]
    if k < tape_lu.shape[0]:
        tape_lu[k] = LU
        tape_piv[k] = piv
        tape_n[TAPE_LUS] = k + 1
        return k
    tape_n[TAPE_OVERFLOW] = 1
    return -1


def no_tape(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Empty tape arguments ``(tape_ops, tape_lu, tape_piv, tape_n)``: record nothing."""
    return (np.empty((0, 4)), np.empty((0, n, n)), np.empty((0, n), dtype=np.int64),
            np.zeros(3, dtype=np.int64))


def new_tape(n: int, capacity: int = 8192, lu_capacity: int = 1024):
    """Tape buffers ``(tape_ops, tape_lu, tape_piv, tape_n)`` for ``integrate`` to record
    its decisions into: the operations on its difference array (initial step, rescalings,
    order changes, accepted steps with their Newton iteration count and LU) and the LU
    factorisations; ``tape_n`` = [operations, LUs, overflow flag]."""
    return (np.empty((capacity, 4)), np.empty((lu_capacity, n, n)),
            np.empty((lu_capacity, n), dtype=np.int64), np.zeros(3, dtype=np.int64))


# ---------------------------------------------------------------------------------------
# The integration's pieces that call the model or another file: templates compiled per
# (rhs, mon) pair by :func:`bind`.


@njit(cache=True)
def _rescale(D, order, factor, tape_ops, tape_n):
    """Rescale the differences ``D`` for a step-size change by ``factor`` (scipy
    ``change_D``) and record it on the tape."""
    _change_D(D, order, factor)
    if tape_ops.shape[0] > 0:
        _tape_op(tape_ops, tape_n, OP_CHANGE, factor, 0.0, 0.0)


def _initial_step(t, y, f0, t_end, rtol, atol, p, mode, kp):
    """scipy ``select_initial_step`` (error-estimator order 1), capped at 1e-3 s: the
    first step size [s] from ``y`` and its derivative ``f0`` (one ``rhs`` call)."""
    n = y.shape[0]
    scale = np.empty(n)
    for i in range(n):
        scale[i] = atol + rtol * abs(y[i])
    d0 = _rms(y, scale)
    d1 = _rms(f0, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_end - t)
    y1 = np.empty(n)
    f1 = np.empty(n)
    for i in range(n):
        y1[i] = y[i] + h0 * f0[i]
    rhs(t + h0, y1, p, mode, kp, f1)
    for i in range(n):
        y1[i] = f1[i] - f0[i]
    d2 = _rms(y1, scale) / h0
    if not np.isfinite(d2):
        h_abs = h0
    else:
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** 0.5
        h_abs = min(100.0 * h0, h1, t_end - t)
    return min(h_abs, 1e-3)


def _num_jac(t, y, f, threshold, factor, p, mode, kp, J):
    """scipy ``num_jac`` (dense): forward-difference Jacobian into J, adapts factor."""
    n = y.shape[0]
    h = np.empty(n)
    ys = np.empty(n)
    yp = y.copy()
    fnew = np.empty(n)
    diff = np.empty(n)
    for i in range(n):
        sgn = 1.0 if f[i] >= 0.0 else -1.0
        ys[i] = sgn * max(threshold, abs(y[i]))
        h[i] = (y[i] + factor[i] * ys[i]) - y[i]
        it = 0
        while h[i] == 0.0 and it < 40:
            factor[i] *= 10.0
            h[i] = (y[i] + factor[i] * ys[i]) - y[i]
            it += 1
        if h[i] == 0.0:
            h[i] = 1e-300 if ys[i] >= 0.0 else -1e-300
    for j in range(n):
        yp[j] = y[j] + h[j]
        rhs(t, yp, p, mode, kp, fnew)
        yp[j] = y[j]
        imax = 0
        dmax = -1.0
        for i in range(n):
            diff[i] = fnew[i] - f[i]
            if abs(diff[i]) > dmax:
                dmax = abs(diff[i])
                imax = i
        scale = max(abs(f[imax]), abs(fnew[imax]))
        if dmax < _NJ_DIFF_REJECT * scale:
            # retry with a larger perturbation; keep it if it separates better
            nf = _NJ_INCREASE * factor[j]
            hn = (y[j] + nf * ys[j]) - y[j]
            yp[j] = y[j] + hn
            rhs(t, yp, p, mode, kp, fnew)
            yp[j] = y[j]
            imax2 = 0
            dmax2 = -1.0
            for i in range(n):
                d2 = abs(fnew[i] - f[i])
                if d2 > dmax2:
                    dmax2 = d2
                    imax2 = i
            scale2 = max(abs(f[imax2]), abs(fnew[imax2]))
            if dmax * scale2 < dmax2 * scale:
                factor[j] = nf
                h[j] = hn
                for i in range(n):
                    diff[i] = fnew[i] - f[i]
                scale = scale2
                dmax = dmax2
        for i in range(n):
            J[i, j] = diff[i] / h[j]
        if dmax < _NJ_DIFF_SMALL * scale:
            factor[j] *= _NJ_INCREASE
        elif dmax > _NJ_DIFF_BIG * scale:
            factor[j] *= _NJ_DECREASE
        factor[j] = max(factor[j], _NJ_MIN_FACTOR)


def _newton_matrix(J, c, LU, piv, tape_lu, tape_piv, tape_n):
    """Factor the Newton matrix I − c J into ``LU``, ``piv`` (and record it on the tape).
    Returns ``(singular, lu_id)``: a singular or non-finite matrix (:mod:`~pipeline.dynamics
    .numerics.lu`), and the factorisation's index on the tape (-1: none)."""
    n = J.shape[0]
    for i in range(n):
        for j in range(n):
            LU[i, j] = -c * J[i, j]
        LU[i, i] += 1.0
    singular = lu_factor(LU, piv, n, False) != LU_OK
    lu_id = -1
    if tape_lu.shape[0] > 0:
        lu_id = _tape_lu(tape_lu, tape_piv, tape_n, LU, piv)
    return singular, lu_id


def _newton(t_new, y_predict, c, psi, LU, piv, scale, tol, p, mode, kp, y, d):
    """scipy ``solve_bdf_system``: simplified Newton.

    Returns ``(converged, n_iter, nonfinite)``; ``nonfinite`` flags a failure caused by a
    non-finite rhs value or Newton correction (not in scipy).
    """
    n = y.shape[0]
    f = np.empty(n)
    dy = np.empty(n)
    for i in range(n):
        y[i] = y_predict[i]
        d[i] = 0.0
    dy_norm_old = -1.0
    converged = False
    nonfinite = False
    k = 0
    for k in range(NEWTON_MAXITER):
        rhs(t_new, y, p, mode, kp, f)
        if not all_finite(f):
            nonfinite = True
            break
        for i in range(n):
            dy[i] = c * f[i] - psi[i] - d[i]
        lu_solve(LU, piv, dy, n)
        dy_norm = _rms(dy, scale)
        if not np.isfinite(dy_norm):
            nonfinite = True
            break
        has_rate = dy_norm_old >= 0.0
        rate = dy_norm / dy_norm_old if (has_rate and dy_norm_old > 0.0) else 0.0
        if has_rate and (rate >= 1.0 or
                         rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * dy_norm > tol):
            break
        for i in range(n):
            y[i] += dy[i]
            d[i] += dy[i]
        if dy_norm == 0.0 or (has_rate and rate / (1.0 - rate) * dy_norm < tol):
            converged = True
            break
        dy_norm_old = dy_norm
    return converged, k + 1, nonfinite


def _correct(t_new, c, y_predict, psi, scale, newton_tol, atol, J, jac_factor, f1, LU, piv,
             lu_ok, lu_singular, lu_id, current_jac, p, mode, kp, y_new, d, tape_lu,
             tape_piv, tape_n):
    """The Newton corrector of a step to ``t_new`` (c = h / α_k) from the predictor
    ``y_predict``, ``psi``: simplified Newton with the current LU of I − c J (refactored
    first unless ``lu_ok``); on a failure, unless J is already current (recomputed during
    this step: ``current_jac``), J is recomputed at the predictor (``jac_factor``
    adapted, ``f1`` scratch) and Newton tried once more. A singular LU counts as a
    failure.

    Fills ``y_new`` and the correction ``d`` (n,). Returns ``(converged, n_iter, nonfinite,
    lu_ok, lu_singular, lu_id, current_jac)``: ``nonfinite`` a failure was caused by
    non-finite values; the LU's and J's state for the next attempt.
    """
    converged = False
    nonfinite = False
    n_iter = 1
    while not converged:
        if not lu_ok:
            lu_singular, lu_id = _newton_matrix(J, c, LU, piv, tape_lu, tape_piv, tape_n)
            lu_ok = True
        if lu_singular:
            nonfinite = nonfinite or not all_finite(J.ravel())
        else:
            converged, n_iter, bad = _newton(t_new, y_predict, c, psi, LU, piv, scale,
                                             newton_tol, p, mode, kp, y_new, d)
            nonfinite = nonfinite or bad
        if not converged:
            if current_jac:
                break
            rhs(t_new, y_predict, p, mode, kp, f1)
            _num_jac(t_new, y_predict, f1, atol, jac_factor, p, mode, kp, J)
            lu_ok = False
            current_jac = True
    return converged, n_iter, nonfinite, lu_ok, lu_singular, lu_id, current_jac


def _locate_events(t, t_new, h, order, D, g0, g1, mask, p, mode, kp, gt, a, ai, ytau):
    """The earliest event within the accepted step [t, t_new] (h = t_new − t): event k
    fires when ``g0[k]`` (start) ≥ 0 and ``g1[k]`` (end) < 0, or, for ``MASK_GRAZE``, when
    the dense output at 1/4, 1/2 or 3/4 of the step dips below 0 between non-negative
    ends below ``GRAZE_BELOW``. Its time is found by Illinois regula falsi on the dense
    output (to 1e-13 max(1, |t|)). Returns ``(event, tau)``: the event (-1: none) and its
    offset from t [s]. ``gt``, ``a``, ``ai``, ``ytau``: scratch."""
    best = -1
    best_tau = h
    for k in range(g0.shape[0]):
        hk, gk = h, g1[k]
        if mask[k] == MASK_GRAZE and g0[k] >= 0.0 and gk >= 0.0 and \
                min(g0[k], gk) < GRAZE_BELOW:
            # a dip below 0 between two non-negative ends: look inside the step
            for q in range(1, 4):
                _dense(t + 0.25 * q * h, t_new, h, order, D, ytau)
                mon(ytau, p, mode, kp, gt, ai)
                if gt[k] < 0.0:
                    hk, gk = 0.25 * q * h, gt[k]
                    break
        if mask[k] != 0 and g0[k] >= 0.0 and gk < 0.0:
            lo, hi = 0.0, hk
            glo, ghi = g0[k], gk
            side = 0
            tau = h
            for _ in range(80):
                if glo - ghi != 0.0:
                    tau = hi - ghi * (hi - lo) / (ghi - glo)
                else:
                    tau = 0.5 * (lo + hi)
                if not (lo < tau < hi):
                    tau = 0.5 * (lo + hi)
                _dense(t + tau, t_new, h, order, D, ytau)
                mon(ytau, p, mode, kp, gt, a)
                gv = gt[k]
                if gv < 0.0:
                    hi, ghi = tau, gv
                    if side == -1:
                        glo *= 0.5
                    side = -1
                else:
                    lo, glo = tau, gv
                    if side == 1:
                        ghi *= 0.5
                    side = 1
                if gv == 0.0:   # on the root: the event is here
                    hi = tau
                    break
                if hi - lo <= 1e-13 * max(1.0, abs(t)):
                    break
            tau = hi
            if tau < best_tau or best == -1:
                best_tau = tau
                best = k
    return best, best_tau


def integrate(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
              n_ev, n_acc, tape_ops, tape_lu, tape_piv, tape_n, max_steps=200000):
    """Integrate y' = rhs from ``t0`` until the first event, ``t_end`` or a failure.

    Template: only the versions compiled by :func:`bind` (with ``rhs``/``mon`` bound)
    are callable.

    Parameters
    ----------
    y0 : ndarray (n,)
        Initial state (not modified).
    t0, t_end : float
        Start and end time (``t_end > t0``; forward integration only).
    p, mode, kp : ndarray
        The model's arguments, passed to every ``rhs``/``mon`` call.
    mask : ndarray of int (n_ev,)
        0 event off, 1 on, 2 on with a negative start value counted as 0, ``MASK_GRAZE``
        also looked for inside a step.
    rtol, atol : float
        Relative and absolute tolerance (scalars).
    h_fixed : float
        Ignored (BDF is always adaptive); kept for interface compatibility.
    record : bool
        Return the trajectory samples (start, accepted steps, event).
    n_ev, n_acc : int
        Sizes of ``g`` and ``a`` filled by ``mon``.
    tape_ops, tape_lu, tape_piv, tape_n
        Tape buffers (:func:`new_tape`, or :func:`no_tape`: record nothing).
    max_steps : int
        Accepted-step limit (``STATUS_MAXSTEPS``).

    Returns
    -------
    status : int
        0 event, 1 ``t_end`` reached, 2 non-finite, 3 too many steps, 4 step underflow.
    event : int
        Index of the event that fired, or -1.
    t : float
        Final time (event time, ``t_end`` or where it stopped).
    y : ndarray (n,)
        State at ``t`` (dense output at an event).
    acc : ndarray (n_acc,)
        Max of ``a`` over the start, accepted steps and event state (−inf initially).
    traj_t, traj_y : ndarray (m,), (m, n)
        Trajectory samples (empty unless ``record``).
    n_steps : int
        Number of accepted steps.
    """
    n = y0.shape[0]
    y = y0.copy()
    t = t0
    f0 = np.empty(n)
    f1 = np.empty(n)
    g0 = np.empty(n_ev)
    g1 = np.empty(n_ev)
    gt = np.empty(n_ev)
    a = np.empty(n_acc)
    ai = np.empty(n_acc)     # samples of interior (graze) checks: not accumulated
    acc = np.full(n_acc, -np.inf)
    tr_t = np.empty(64 if record else 1)
    tr_y = np.empty((tr_t.shape[0], n))
    nrec = 0

    rhs(t, y, p, mode, kp, f0)
    if not (all_finite(y) and all_finite(f0)):
        return STATUS_NONFINITE, -1, t, y, acc, tr_t[:0], tr_y[:0], 0
    mon(y, p, mode, kp, g0, a)
    start_events(g0, a, acc, mask)
    if record:
        tr_t[0] = t
        tr_y[0] = y
        nrec = 1
    if not (t_end > t):
        return STATUS_TEND, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], 0

    h_abs = _initial_step(t, y, f0, t_end, rtol, atol, p, mode, kp)
    taping = tape_ops.shape[0] > 0
    lu_id = -1
    if taping:
        _tape_op(tape_ops, tape_n, OP_INIT, h_abs, 0.0, 0.0)

    newton_tol = max(10.0 * EPS / rtol, min(0.03, rtol ** 0.5))
    jac_factor = np.full(n, EPS ** 0.5)
    J = np.empty((n, n))
    _num_jac(t, y, f0, atol, jac_factor, p, mode, kp, J)

    D = np.zeros((MAX_ORDER + 3, n))
    D[0] = y
    for i in range(n):
        D[1, i] = f0[i] * h_abs
    order = 1
    n_equal_steps = 0
    LU = np.empty((n, n))
    piv = np.zeros(n, dtype=np.int64)
    lu_ok = False          # LU holds a valid factorisation of I - c J for the current c
    lu_singular = False    # the current LU failed (singular): counts as Newton failure
    scale = np.empty(n)
    y_predict = np.empty(n)
    psi = np.empty(n)
    y_new = np.empty(n)
    d = np.empty(n)
    err = np.empty(n)
    ytau = np.empty(n)

    steps = 0
    while True:
        if steps >= max_steps:
            return STATUS_MAXSTEPS, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        if t_end - t <= 1e-14 * max(1.0, abs(t)):
            return STATUS_TEND, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            _rescale(D, order, min_step / h_abs, tape_ops, tape_n)
            h_abs = min_step
            n_equal_steps = 0

        # -- one step: predictor, Newton corrector, error test; smaller until accepted
        current_jac = False   # J was recomputed during this step
        nonfinite = False   # a rejection of this step was caused by non-finite values
        accepted = False
        n_iter = 1
        safety = 0.9
        error_norm = 0.0
        h = h_abs
        t_new = t
        last = False
        while not accepted:
            if h_abs < min_step:
                st = STATUS_NONFINITE if nonfinite else STATUS_HMIN
                return st, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
            h = h_abs
            t_new = t + h
            last = False
            if t_new >= t_end:
                last = True
                if t_new > t_end:
                    t_new = t_end
                    _rescale(D, order, (t_new - t) / h_abs, tape_ops, tape_n)
                    n_equal_steps = 0
                    lu_ok = False
            h = t_new - t
            h_abs = h
            if not (h > 0.0):
                return STATUS_HMIN, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps

            _predict(D, order, y_predict, psi)
            for i in range(n):
                scale[i] = atol + rtol * abs(y_predict[i])
            c = h / _ALPHA[order]
            converged, n_iter, bad, lu_ok, lu_singular, lu_id, current_jac = _correct(
                t_new, c, y_predict, psi, scale, newton_tol, atol, J, jac_factor, f1, LU,
                piv, lu_ok, lu_singular, lu_id, current_jac, p, mode, kp, y_new, d,
                tape_lu, tape_piv, tape_n)
            nonfinite = nonfinite or bad
            if not converged:
                h_abs *= 0.5
                _rescale(D, order, 0.5, tape_ops, tape_n)
                n_equal_steps = 0
                lu_ok = False
                continue

            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            error_norm = _error_norm(order, d, y_new, rtol, atol, scale, err)
            if not (all_finite(y_new) and np.isfinite(error_norm)):
                # not in scipy: never accept a non-finite solution
                nonfinite = True
                h_abs *= 0.25
                _rescale(D, order, 0.25, tape_ops, tape_n)
                n_equal_steps = 0
                lu_ok = False
                continue
            if error_norm > 1.0:
                factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
                h_abs *= factor
                _rescale(D, order, factor, tape_ops, tape_n)
                n_equal_steps = 0
                # as scipy: Newton converged, so the LU (of the old c) is kept
            else:
                accepted = True

        steps += 1
        n_equal_steps += 1
        if taping:
            _tape_op(tape_ops, tape_n, OP_STEP, t_new, float(n_iter), float(lu_id))
        _update_D(D, d, order)

        # -- events on the accepted step, located on its dense output
        mon(y_new, p, mode, kp, g1, a)
        best, best_tau = _locate_events(t, t_new, h, order, D, g0, g1, mask, p, mode, kp,
                                        gt, a, ai, ytau)
        if best >= 0:
            if best_tau >= h:
                t = t_new
                y[:] = y_new
            else:
                t = t + best_tau
                _dense(t, t_new, h, order, D, ytau)
                y[:] = ytau
            mon(y, p, mode, kp, g1, a)
            for i in range(n_acc):
                acc[i] = max(acc[i], a[i])
            if record:
                tr_t, tr_y = record_sample(tr_t, tr_y, nrec, t, y)
                nrec += 1
            return STATUS_EVENT, best, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        for i in range(n_acc):
            acc[i] = max(acc[i], a[i])
        t = t_new
        y[:] = y_new
        for k in range(n_ev):
            g0[k] = g1[k]
        if record:
            tr_t, tr_y = record_sample(tr_t, tr_y, nrec, t, y)
            nrec += 1
        if last:
            return STATUS_TEND, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps

        # -- order and step size for the next step, after order + 1 equal steps
        if n_equal_steps < order + 1:
            continue
        delta, factor = _select_order(D, order, error_norm, safety, scale, err)
        order += delta
        h_abs *= factor
        _change_D(D, order, factor)
        if taping:
            _tape_op(tape_ops, tape_n, OP_ORDER, float(order), 0.0, 0.0)
            _tape_op(tape_ops, tape_n, OP_CHANGE, factor, 0.0, 0.0)
        n_equal_steps = 0
        lu_ok = False


def replay(y0, t0, ops, n_ops, tape_lu, tape_piv, ev, tau0, p, mode, kp, n_ev, n_acc):
    """Re-run a recorded integration (its tape ``ops[:n_ops]``, ``tape_lu``, ``tape_piv``)
    from a nearby ``y0``: the same step sizes, orders and rescalings, and in each step the
    same number of simplified-Newton corrections with the same LU; then the event
    ``ev``'s root on the last step's dense output (secant from the recorded offset
    ``tau0`` from that step's start).

    The result is a smooth function of ``y0`` (no decisions are taken), so its finite
    differences are those of one fixed discretisation. Returns ``(ok, t, y)``; ``ok``
    False when the root is not found or a value is not finite.
    """
    n = y0.shape[0]
    t = t0
    f = np.empty(n)
    rhs(t, y0, p, mode, kp, f)
    D = np.zeros((MAX_ORDER + 3, n))
    D[0] = y0
    order = 1
    y_predict = np.empty(n)
    psi = np.empty(n)
    y = np.empty(n)
    d = np.empty(n)
    dy = np.empty(n)
    t_prev = t
    h = 0.0
    for k in range(n_ops):
        code = int(ops[k, 0])
        if code == OP_INIT:
            for i in range(n):
                D[1, i] = f[i] * ops[k, 1]
        elif code == OP_CHANGE:
            _change_D(D, order, ops[k, 1])
        elif code == OP_ORDER:
            order = int(ops[k, 1])
        else:
            t_new = ops[k, 1]
            n_iter = int(ops[k, 2])
            lu = int(ops[k, 3])
            h = t_new - t
            _predict(D, order, y_predict, psi)
            c = h / _ALPHA[order]
            for i in range(n):
                y[i] = y_predict[i]
                d[i] = 0.0
            for _ in range(n_iter):
                rhs(t_new, y, p, mode, kp, f)
                for i in range(n):
                    dy[i] = c * f[i] - psi[i] - d[i]
                lu_solve(tape_lu[lu], tape_piv[lu], dy, n)
                for i in range(n):
                    y[i] += dy[i]
                    d[i] += dy[i]
            _update_D(D, d, order)
            t_prev = t
            t = t_new
    if not all_finite(D[0]):
        return False, t, D[0].copy()
    g = np.empty(n_ev)
    a = np.empty(n_acc)
    yt = np.empty(n)
    ta, tb = tau0, tau0 + 1e-7 * max(abs(tau0), 1e-6)
    _dense(t_prev + ta, t, h, order, D, yt)
    mon(yt, p, mode, kp, g, a)
    ga = g[ev]
    status = 0
    for _ in range(60):
        _dense(t_prev + tb, t, h, order, D, yt)
        mon(yt, p, mode, kp, g, a)
        ta, ga, tb, status = secant_update(ta, ga, tb, g[ev], max(1.0, abs(t)))
        if status != 0:
            break
    if status != 1:
        return False, t, yt
    _dense(t_prev + tb, t, h, order, D, yt)
    return all_finite(yt), t_prev + tb, yt


def bind(rhs, mon, tag: str):
    """Compiled BDF ``(integrate, replay)`` for the given numba ``rhs`` and ``mon``.

    Parameters
    ----------
    rhs : numba function
        ``rhs(t, y, p, mode, kp, out)`` fills ``out`` (n,) with y'.
    mon : numba function
        ``mon(y, p, mode, kp, g, a)`` fills event values ``g`` (n_ev,) and
        accumulator samples ``a`` (n_acc,).
    tag : str
        Unique per (rhs, mon) pair: part of the compiled functions' cache names
        (:func:`~pipeline.dynamics.numerics.specialise.specialise`).

    Returns
    -------
    integrate : numba function
        ``integrate(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
        n_ev, n_acc, tape_ops, tape_lu, tape_piv, tape_n, max_steps=200000)`` returning
        ``(status, event, t, y, acc, traj_t, traj_y, n_steps)``; see :func:`integrate`.
    replay : numba function
        :func:`replay`.
    """
    def compile_(template, **callees):
        return specialise(template, f"bdf_{tag}", **callees)

    num_jac = compile_(_num_jac, rhs=rhs)
    correct = compile_(_correct, rhs=rhs, _num_jac=num_jac,
                       _newton=compile_(_newton, rhs=rhs),
                       _newton_matrix=compile_(_newton_matrix))
    integrate_ = compile_(integrate, rhs=rhs, mon=mon, _num_jac=num_jac, _correct=correct,
                          _initial_step=compile_(_initial_step, rhs=rhs),
                          _locate_events=compile_(_locate_events, mon=mon))
    return integrate_, compile_(replay, rhs=rhs, mon=mon)

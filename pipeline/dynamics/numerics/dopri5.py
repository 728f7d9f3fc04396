"""Numba Dormand–Prince 5(4) integrator with event location (adaptive or fixed step).

``bind(rhs, mon, tag)`` returns compiled ``(integrate, replay)`` for the numba-compiled
``rhs(t, y, p, mode, kp, out)`` and ``mon`` (compiled over them by
:func:`~pipeline.dynamics.numerics.specialise.specialise`; ``tag`` unique per (rhs, mon)
pair): ``integrate(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record, n_ev,
n_acc, err_weight, tape_h, tape_n)`` integrates y' = rhs from ``t0`` until the first
event, ``t_end``, a non-finite value or a step-count limit. The model's arguments ``p``,
``mode`` and ``kp`` (parameters, integer flags, phase parameters) are passed through to
every ``rhs`` and ``mon`` call unchanged.

Tape: with buffers from :func:`new_tape` (:func:`no_tape`: none) ``integrate`` records
the sizes of its accepted full steps; :func:`replay` re-runs them from a nearby start and
ends on the recorded event's root, a smooth function of the start (for finite-difference
sensitivities of an event map: the adaptive integration's own map jumps with its
step-size decisions).

Error control: the RMS over components of the embedded error estimate, component i
scaled by ``(atol + rtol·|y_i|)·err_weight[i]`` (``err_weight`` (n,): per-component
tolerance factors, e.g. > 1 for a strongly damped component whose local errors decay
at once).

Events: ``mon(y, p, mode, kp, g, a)`` fills event values ``g`` (n_ev,) and accumulator
samples ``a`` (n_acc,). Event k (``mask[k] != 0``) fires when ``g[k]`` goes from ``>= 0`` to
``< 0`` within a step (``mask[k] == 2``: a start value below 0 counts as 0, i.e. a
function starting at 0 that goes negative fires at once; ``mask[k] == MASK_GRAZE`` (3):
also when it dips below 0 and back within a step whose ends are both below
``GRAZE_BELOW``, found at 1/4, 1/2, 3/4 of the step). Its time is located by
regula falsi (Illinois) on the length ``tau`` of a fresh RK step from the step start, so
the event state is the integrator's own solution (same order as the steps). The earliest
of all firing events wins. Accumulators keep the maximum of ``a`` over accepted steps
(return a negative to get a minimum).

Returns ``(status, event, t, y, acc, traj_t, traj_y, n_steps)``; status 0 event, 1
``t_end`` reached, 2 non-finite state, 3 too many steps, 4 step size underflow.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pipeline.dynamics.numerics.specialise import specialise

STATUS_EVENT, STATUS_TEND, STATUS_NONFINITE, STATUS_MAXSTEPS, STATUS_HMIN = 0, 1, 2, 3, 4


def rhs(t, y, p, mode, kp, out):
    """The model's right-hand side: y' (n,) at (t, y) into ``out``. A template callee:
    :func:`bind` (and :func:`pipeline.dynamics.numerics.bdf.bind`) bind the model's own."""
    raise NotImplementedError("rhs is bound by bind(rhs, mon, tag)")


def mon(y, p, mode, kp, g, a):
    """The model's monitor: event values ``g`` (n_ev,) and accumulator samples ``a``
    (n_acc,) at ``y``. A template callee, bound as :func:`rhs`."""
    raise NotImplementedError("mon is bound by bind(rhs, mon, tag)")


# Dormand–Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.zeros((7, 7))
_A[1, 0] = 1 / 5
_A[2, :2] = [3 / 40, 9 / 40]
_A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
_A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
_A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
_A[6, :6] = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
_B5 = _A[6].copy()
_B4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_E = _B5 - _B4


def _rk_step(t, y, h, k0, p, mode, kp, K, ynew):
    """One DOPRI5 step of size h from (t, y) with k0 = f(t, y); K (7, n) stages."""
    n = y.shape[0]
    K[0, :] = k0
    tmp = np.empty(n)
    for s in range(1, 7):
        for i in range(n):
            acc = y[i]
            for j in range(s):
                acc += h * _A[s, j] * K[j, i]
            tmp[i] = acc
        rhs(t + _C[s] * h, tmp, p, mode, kp, K[s])
    # stage 7 is at the 5th-order solution (FSAL)
    for i in range(n):
        ynew[i] = tmp[i]


# mask value of an event that can graze (dip below 0 and back within one step, e.g. a
# foot's clearance): a step whose end values are both >= 0 and one below GRAZE_BELOW is
# also checked at 1/4, 1/2 and 3/4 of it (cubic Hermite interpolant of the states,
# confirmed by a fresh step), so a dip that wide is not stepped over.
MASK_GRAZE = 3
GRAZE_BELOW = 1e-3


@njit(cache=True)
def _hermite(y0, f0, y1, f1, h, th, out):
    """Cubic Hermite interpolant at fraction ``th`` of a step of size h."""
    h00 = (1.0 + 2.0 * th) * (1.0 - th) ** 2
    h10 = th * (1.0 - th) ** 2
    h01 = th * th * (3.0 - 2.0 * th)
    h11 = th * th * (th - 1.0)
    for i in range(y0.shape[0]):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


@njit(cache=True)
def _err_norm(y, ynew, K, h, rtol, atol, wt):
    n = y.shape[0]
    s = 0.0
    for i in range(n):
        e = 0.0
        for j in range(7):
            e += _E[j] * K[j, i]
        e *= h
        sc = (atol + rtol * max(abs(y[i]), abs(ynew[i]))) * wt[i]
        s += (e / sc) ** 2
    return np.sqrt(s / n)


@njit(cache=True)
def record_sample(tr_t, tr_y, nrec, t, y):
    """Store (t, y) as trajectory sample ``nrec``, doubling the buffers when full."""
    if nrec >= tr_t.shape[0]:
        cap = 2 * tr_t.shape[0]
        nt = np.empty(cap)
        ny = np.empty((cap, tr_y.shape[1]))
        nt[:nrec] = tr_t[:nrec]
        ny[:nrec] = tr_y[:nrec]
        tr_t, tr_y = nt, ny
    tr_t[nrec] = t
    tr_y[nrec] = y
    return tr_t, tr_y


@njit(cache=True)
def start_events(g0, a, acc, mask):
    """Book the monitor's values at the start of an integration: accumulators ``acc``
    take the samples ``a``; an event with ``mask == 2`` that starts below 0 counts as 0."""
    for i in range(acc.shape[0]):
        acc[i] = max(acc[i], a[i])
    for k in range(g0.shape[0]):
        if mask[k] == 2 and g0[k] < 0.0:
            g0[k] = 0.0


@njit(cache=True)
def all_finite(y):
    """Every entry of the 1-d array ``y`` is finite."""
    for v in y:
        if not np.isfinite(v):
            return False
    return True


def integrate(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
              n_ev, n_acc, err_weight, tape_h, tape_n, max_steps=200000):
    """Integrate y' = rhs from ``t0`` until the first event, ``t_end`` or a failure (the
    module docstring; a template: call the version compiled by :func:`bind`).

    ``h_fixed`` > 0: fixed steps of that size, else adaptive at ``rtol``/``atol`` with the
    component weights ``err_weight`` (n,); ``record``: return the trajectory samples;
    ``tape_h``, ``tape_n``: :func:`new_tape` or :func:`no_tape`; ``max_steps``: accepted
    step limit. Returns ``(status, event, t, y, acc, traj_t, traj_y, n_steps)``.
    """
    n = y0.shape[0]
    y = y0.copy()
    t = t0
    K = np.empty((7, n))
    k0 = np.empty(n)
    ynew = np.empty(n)
    ytau = np.empty(n)
    Ktau = np.empty((7, n))
    g0 = np.empty(n_ev)
    g1 = np.empty(n_ev)
    gt = np.empty(n_ev)
    a = np.empty(n_acc)
    ai = np.empty(n_acc)     # samples of interior (graze) checks: not accumulated
    acc = np.full(n_acc, -np.inf)
    tr_t = np.empty(64 if record else 1)
    tr_y = np.empty((tr_t.shape[0], n))
    nrec = 0

    rhs(t, y, p, mode, kp, k0)
    if not (all_finite(y) and all_finite(k0)):
        return STATUS_NONFINITE, -1, t, y, acc, tr_t[:0], tr_y[:0], 0
    mon(y, p, mode, kp, g0, a)
    start_events(g0, a, acc, mask)
    if record:
        tr_t[0] = t
        tr_y[0] = y
        nrec = 1

    if h_fixed > 0.0:
        h = h_fixed
    else:
        # initial step from the scale of the derivative
        d0 = 0.0
        d1 = 0.0
        for i in range(n):
            sc = (atol + rtol * abs(y[i])) * err_weight[i]
            d0 += (y[i] / sc) ** 2
            d1 += (k0[i] / sc) ** 2
        d0 = np.sqrt(d0 / n)
        d1 = np.sqrt(d1 / n)
        h = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h = min(h, 1e-3)
    steps = 0
    err = 1.0
    while True:
        if steps >= max_steps:
            return STATUS_MAXSTEPS, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        last = False
        if t + h >= t_end:
            h = t_end - t
            last = True
        if h <= 1e-14 * max(1.0, abs(t)):
            if last:
                return STATUS_TEND, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
            return STATUS_HMIN, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        _rk_step(t, y, h, k0, p, mode, kp, K, ynew)
        if h_fixed > 0.0:
            ok = all_finite(ynew)
            if not ok:
                return STATUS_NONFINITE, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        else:
            if not all_finite(ynew):
                h *= 0.25
                continue
            err = _err_norm(y, ynew, K, h, rtol, atol, err_weight)
            if not np.isfinite(err):
                h *= 0.25
                continue
            if err > 1.0:
                h *= max(0.2, 0.9 * err ** -0.2)
                continue
        steps += 1
        # events on the accepted step
        mon(ynew, p, mode, kp, g1, a)
        best = -1
        best_tau = h
        for k in range(n_ev):
            hk, gk = h, g1[k]
            if mask[k] == MASK_GRAZE and g0[k] >= 0.0 and gk >= 0.0 and \
                    min(g0[k], gk) < GRAZE_BELOW:
                # a dip below 0 between two non-negative ends: look inside the step
                for q in range(1, 4):
                    th = 0.25 * q
                    _hermite(y, k0, ynew, K[6], h, th, ytau)
                    mon(ytau, p, mode, kp, gt, ai)
                    if gt[k] < 0.0:
                        _rk_step(t, y, th * h, k0, p, mode, kp, Ktau, ytau)
                        mon(ytau, p, mode, kp, gt, ai)
                        if gt[k] < 0.0:
                            hk, gk = th * h, gt[k]
                        break
            if mask[k] != 0 and g0[k] >= 0.0 and gk < 0.0:
                # Illinois regula falsi on tau in (0, hk]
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
                    _rk_step(t, y, tau, k0, p, mode, kp, Ktau, ytau)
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
        if best >= 0:
            _rk_step(t, y, best_tau, k0, p, mode, kp, Ktau, ytau)
            t = t + best_tau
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
        t = t + h
        y[:] = ynew
        k0[:] = K[6]
        if tape_h.shape[0] > 0:
            _tape_step(tape_h, tape_n, h)
        for k in range(n_ev):
            g0[k] = g1[k]
        if record:
            tr_t, tr_y = record_sample(tr_t, tr_y, nrec, t, y)
            nrec += 1
        if last:
            return STATUS_TEND, -1, t, y, acc, tr_t[:nrec], tr_y[:nrec], steps
        if h_fixed <= 0.0:
            h *= min(5.0, max(0.2, 0.9 * max(err, 1e-10) ** -0.2))


@njit(cache=True)
def secant_update(ta, ga, tb, gb, scale):
    """One secant iteration on g(τ) = 0 from the points (ta, ga), (tb, gb): returns the new
    (ta, ga, tb, status); status 0 go on, 1 converged (the root is tb, to 4e-16 ×
    ``scale``), -1 failed (a non-finite g or a flat secant away from the root)."""
    if not np.isfinite(gb):
        return ta, ga, tb, -1
    tol = 4e-16 * scale
    if gb == 0.0:
        return ta, ga, tb, 1
    if gb == ga:
        return ta, ga, tb, 1 if abs(tb - ta) <= tol else -1
    tn = tb - gb * (tb - ta) / (gb - ga)
    return tb, gb, tn, 1 if abs(tn - tb) <= tol else 0


@njit(cache=True)
def _tape_step(tape_h, tape_n, h):
    if tape_n[0] < tape_h.shape[0]:
        tape_h[tape_n[0]] = h
        tape_n[0] += 1
    else:
        tape_n[1] = 1


def no_tape() -> tuple[np.ndarray, np.ndarray]:
    """Empty ``(tape_h, tape_n)`` arguments: record nothing."""
    return np.empty(0), np.zeros(2, dtype=np.int64)


def new_tape(capacity: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """``(tape_h, tape_n)`` buffers for ``integrate`` to record its accepted full steps'
    sizes into (``tape_n`` = [count, overflow flag])."""
    return np.empty(capacity), np.zeros(2, dtype=np.int64)


def replay(y0, t0, hs, ev, tau0, p, mode, kp, n_ev, n_acc):
    """Re-run a recorded integration from a nearby ``y0`` with the recorded decisions: the
    step sizes ``hs`` (m,) of its full steps, then one RK step of length τ from the last
    of them with τ the root of event ``ev`` (secant from the recorded ``tau0``; none
    with ``ev`` < 0, for a recording that ended at ``t_end``).

    The result is a smooth function of ``y0`` (no step-size control, no event search
    over steps): its finite differences are those of one fixed discretisation, not
    noise. Returns ``(ok, t, y)``; ``ok`` False when the root is not found or a value is
    not finite.
    """
    y, t = y0.copy(), t0
    K = np.empty((7, y.shape[0]))
    k0, ynew = np.empty_like(y), np.empty_like(y)
    rhs(t, y, p, mode, kp, k0)
    for i in range(hs.shape[0]):
        _rk_step(t, y, hs[i], k0, p, mode, kp, K, ynew)
        t = t + hs[i]
        y[:] = ynew
        k0[:] = K[6]
    if not (all_finite(y) and all_finite(k0)):
        return False, t, y
    if ev < 0:          # the recording ended at a fixed time: no root to find
        return True, t, y
    g = np.empty(n_ev)
    a = np.empty(n_acc)
    ta, tb = tau0, tau0 + 1e-7 * max(abs(tau0), 1e-6)
    _rk_step(t, y, ta, k0, p, mode, kp, K, ynew)
    mon(ynew, p, mode, kp, g, a)
    ga = g[ev]
    status = 0
    for _ in range(60):
        _rk_step(t, y, tb, k0, p, mode, kp, K, ynew)
        mon(ynew, p, mode, kp, g, a)
        ta, ga, tb, status = secant_update(ta, ga, tb, g[ev], max(1.0, abs(t)))
        if status != 0:
            break
    if status != 1:
        return False, t, y
    _rk_step(t, y, tb, k0, p, mode, kp, K, ynew)
    return all_finite(ynew), t + tb, ynew


def bind(rhs, mon, tag: str):
    """Compiled ``(integrate, replay)`` for the given numba functions (see the module
    docstring and :func:`replay`); ``tag`` is unique per (rhs, mon) pair."""
    step = specialise(_rk_step, tag, rhs=rhs)
    return (specialise(integrate, tag, rhs=rhs, mon=mon, _rk_step=step),
            specialise(replay, tag, rhs=rhs, mon=mon, _rk_step=step))

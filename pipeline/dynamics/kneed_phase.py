"""Integration of one phase of a kneed walker's step: the fast (numba) and the reference
(scipy) engine, with the same arguments and return value (:mod:`pipeline.dynamics.kneed`)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.kneed_model import KneedOptions
from pipeline.dynamics.kneed_replay import (PhaseTape, StepTape, nonfinite_result,
                                            record_segment, replay_phase)
from pipeline.dynamics.numerics import dopri5
from pipeline.dynamics.numerics.bdf import new_tape as bdf_tape
from pipeline.dynamics.numerics.dopri5 import STATUS_EVENT, STATUS_NONFINITE, STATUS_TEND


def stop_rate(y, p, mode, kp) -> float:
    """−∂θ̈wK/∂θ̇wK [1/s] at state ``y``: the engaged stop's damping rate d/I_eff (the
    stiff mode of that phase; I_eff the knee's inertia under the active constraints),
    plus the velocity terms' small share."""
    f0, f1 = np.empty(E.NY), np.empty(E.NY)
    E.FAST.rhs(0.0, y, p, mode, kp, f0)
    y1 = np.array(y, dtype=float)
    eps = 1e-6 * max(1.0, abs(y1[E.Y_QD2K]))
    y1[E.Y_QD2K] += eps
    E.FAST.rhs(0.0, y1, p, mode, kp, f1)
    return float(-(f1[E.Y_QD2K] - f0[E.Y_QD2K]) / eps)


def integrate_phase_fast(y0, t0, t_end, p, mode, kp, mask, opts: KneedOptions, record,
                         stiff=False, tape: StepTape | None = None):
    """Integrate one phase (mode ``mode``, events ``mask``) of a step from (t0, y0) until
    an event or ``t_end`` with the numba integrators (:mod:`pipeline.dynamics.kneed`,
    "Integration"): DOPRI5, or for the engaged stop (``stiff``) with ``opts.stiff_bdf``
    the BDF, after a DOPRI5 segment of ``opts.stiff_start_decays`` / :func:`stop_rate`
    seconds. ``tape``: record the phase into it, or replay it from it
    (:mod:`pipeline.dynamics.kneed_replay`).

    Returns the integrators' ``(status, event, t, y, acc, traj_t, traj_y, n_steps)``; any
    status but an event or ``t_end``, and any exception of the compiled code (a singular
    KKT system raises ``ZeroDivisionError``), is ``STATUS_NONFINITE``.
    """
    use_bdf = stiff and opts.stiff_bdf and opts.h_fixed <= 0
    try:
        if tape is not None and tape.replaying:
            return replay_phase(y0, t0, p, mode, kp, tape)
        w = np.ones(E.NY)
        if stiff:
            w[E.Y_QD2K] = opts.stop_rate_tol_factor    # the stop's damped rate
        # (integrator is BDF, end time) of each segment: with stiff_start_decays the
        # stop's fast transient (e^{-rate t}) on DOPRI5 first
        plan = [(use_bdf, t_end)]
        if use_bdf and opts.stiff_start_decays > 0:
            rate = stop_rate(y0, p, mode, kp)
            if rate > 0:
                plan = [(False, min(t_end, t0 + opts.stiff_start_decays / rate)), plan[0]]
        segments, outs = [], []
        y, t = y0, t0
        for seg_bdf, seg_end in plan:
            args = (y, t, seg_end, p, mode, kp, mask, opts.rtol, opts.atol, opts.h_fixed,
                    record)
            buffers = None
            if tape is not None:
                buffers = bdf_tape(E.NY) if seg_bdf else dopri5.new_tape()
            if seg_bdf:
                out = E.integrate_stiff(*args, tape=buffers)
            else:
                out = E.integrate_fast(*args, w, tape=buffers)
            outs.append(out)
            if tape is not None:
                segments.append(record_segment(seg_bdf, out, t, buffers))
            if out[0] != STATUS_TEND or out[2] >= t_end:
                break
            y, t = out[3], out[2]
        st, ev, t, y, acc, tt, ty = outs[-1][:7]
        n_steps = sum(int(o[7]) for o in outs)
        if len(outs) > 1:
            acc = np.maximum(outs[0][4], acc)
            if record:
                tt = np.concatenate([outs[0][5], tt[1:]])
                ty = np.vstack([outs[0][6], ty[1:]])
        if tape is not None:
            if st != STATUS_EVENT or any(sg is None for sg in segments):
                tape.complete = False
            else:
                tape.phases.append(PhaseTape(np.array(mode, copy=True), acc.copy(),
                                             segments))
    except Exception:  # a singular KKT system, or any failure of the compiled code
        return nonfinite_result(t0, y0)
    if st not in (STATUS_EVENT, STATUS_TEND):
        st = STATUS_NONFINITE
    return st, ev, t, y, acc, tt, ty, int(n_steps)


def integrate_phase_reference(y0, t0, t_end, p, mode, kp, mask, opts: KneedOptions, record,
                              stiff=False, tape=None):
    """:func:`integrate_phase_fast` with scipy's DOP853 (``solve_ivp``) at ``opts.ref_rtol``
    / ``opts.ref_atol`` on the Python kernels (``kneed_eom.PY``); ``stiff`` is ignored, and
    it cannot record or replay (``tape``)."""
    if tape is not None:
        raise ValueError("recording and replaying steps needs the fast engine")

    ns = E.PY
    g = np.empty(E.N_EV)
    a = np.empty(E.N_ACC)

    def f(t, y):
        out = np.empty(E.NY)
        ns.rhs(t, y, p, mode, kp, out)
        return out

    events = []
    ids = []
    for k in range(E.N_EV):
        if mask[k]:
            def ev(t, y, k=k):
                ns.monitor(y, p, mode, kp, g, a)
                return g[k]
            ev.terminal = True
            ev.direction = -1
            events.append(ev)
            ids.append(k)
    try:
        sol = solve_ivp(f, (t0, t_end), y0, method="DOP853", rtol=opts.ref_rtol,
                        atol=opts.ref_atol, events=events)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return STATUS_NONFINITE, -1, t0, y0, np.full(E.N_ACC, -np.inf), None, None, 0
    acc = np.full(E.N_ACC, -np.inf)
    ts, ys = sol.t, sol.y.T
    n_steps = len(sol.t) - 1
    ev_k, t_ev, y_ev = -1, None, None
    for i, k in enumerate(ids):
        if sol.t_events[i].size:
            if t_ev is None or sol.t_events[i][0] < t_ev:
                t_ev, y_ev, ev_k = sol.t_events[i][0], sol.y_events[i][0], k
    if t_ev is not None:
        keep = ts < t_ev
        ts = np.append(ts[keep], t_ev)
        ys = np.vstack([ys[keep], y_ev])
    for y in ys:
        if not np.all(np.isfinite(y)):
            return STATUS_NONFINITE, -1, ts[-1], y, acc, None, None, n_steps
        ns.monitor(y, p, mode, kp, g, a)
        acc = np.maximum(acc, a)
    if t_ev is not None:
        return STATUS_EVENT, ev_k, t_ev, y_ev, acc, ts, ys, n_steps
    status = STATUS_TEND if sol.status == 0 else STATUS_NONFINITE
    return status, -1, ts[-1], ys[-1], acc, ts, ys, n_steps

"""Numeric equations of motion of the planar kneed walker (constrained, KKT form).

The generated functions of :mod:`pipeline.dynamics._kneed_generated` (M(q), bias h, contact
Jacobians) are combined here into the phase dynamics

    M q̈ + h = Q + Γᵀ λ,     Γ q̈ = −Γ̇ q̇,

solved as one linear (KKT) system. Γ stacks the active constraints in this order: foot 1
rolling (rows x, y), foot 2 rolling (x, y), knee 1 lock, knee 2 lock. λ for a foot is the
ground force on the foot (tangential Fx, normal N) [N]; for a knee it is the torque on
the shank about the knee in the +θK (hyperextension) direction [N m] — a stop can only
give λ ≤ 0. Q holds the one-sided knee-2 stop torque when ``mode[M_SPRING]`` (the stop is
engaged: set and cleared by the phase logic at the stop, so the torque is smooth across
θ2K = stop within a phase).

The kernels (:func:`constrained`, :func:`kkt`, :func:`impulse`, :func:`violations`,
:func:`rhs`, :func:`arc_clearance`, :func:`monitor`) exist twice, from the same code
(:mod:`pipeline.dynamics.numerics.specialise`): numba-compiled over the compiled generated
functions (``FAST``), and plain Python over the Python ones (``PY``, for the scipy
reference engine), where :func:`constrained` is replaced by numpy's solve of the same
system (:func:`py_constrained`). Their scratch arrays are stack buffers
(:mod:`pipeline.dynamics.numerics.stack`) in ``FAST`` and numpy arrays in ``PY``.

State y (15,) = [q (6), q̇ (6), I_flight, I_slip, I_knee], q = [xH, yH, θ1U, θ1K, θ2U,
θ2K] (slot 1 = stance leg). The last three integrate the contact violations of the
bilateral constraints: ∫ max(0, −N1) dt [N s] (stance foot pulled), ∫ Σ max(0, |F_t| −
mu max(N, 0)) dt over the feet in contact [N s] (friction cone left), ∫ max(0, λ_K1) dt
[N m s] (stance-knee stop pulled). ``flight``/``slip``/``knee_buckle`` fire when they exceed
``kp[KP_TOLF]``/``kp[KP_TOLF]``/``kp[KP_TOLK]``: violations that brief (e.g. the ~0.1 ms
force spike of a knee strike) are micro-hops that the bilateral model cannot resolve.
mode (5,) int: [foot 1 contact, foot 2 contact, knee 1 locked, knee 2 locked,
knee-2 compliant stop on]. kp (KP_N,) float: see the KP_* indices.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import carray, njit

from pipeline.dynamics import _kneed_generated as _gen
from pipeline.dynamics._kneed_generated import (bias, contact1, contact2, geom1, geom2,
                                                mass_matrix)
from pipeline.dynamics.numerics import bdf, dopri5
from pipeline.dynamics.numerics.lu import LU_OK, LU_SINGULAR, lu_factor, lu_solve
from pipeline.dynamics.numerics.specialise import bind_globals, source_digest, specialise
from pipeline.dynamics.numerics.stack import (py_carray, py_stack_f8, py_stack_i8, stack_f8,
                                              stack_i8)

# mode indices
M_C1, M_C2, M_K1, M_K2, M_SPRING = range(5)
# kp indices
(KP_K, KP_D, KP_STOP2, KP_MU, KP_HIPMIN, KP_ARC1B, KP_ARC1F, KP_ARC2B, KP_ARC2F, KP_WIN,
 KP_TOLF, KP_TOLK, KP_NMIN, KP_FLOOR2) = range(14)
KP_N = 14
# extra integrated states: contact-violation impulses
Y_QD2K = 11    # θ̇2K, the swing knee's rate (y = [q (6), q̇ (6), impulses (3)])
Y_IFLIGHT, Y_ISLIP, Y_IKNEE = 12, 13, 14
NY = 15
# lam (6,) layout
L_F1, L_N1, L_F2, L_N2, L_T1, L_T2 = range(6)
# events
(E_FLIGHT1, E_SLIP1, E_BUCKLE1, E_HIP, E_ARC1B, E_ARC1F, E_GROUND2, E_KNEE2HIT,
 E_KNEE2REL, E_KNEE2LEAVE, E_LIFTOFF2, E_SLIP2, E_ARC2B, E_ARC2F, E_PASS, E_GROUND2UP) = range(16)
N_EV = 16
EVENT_NAMES = ("flight1", "slip1", "buckle1", "hip_low", "arc1_back", "arc1_front", "ground2",
               "knee2_hit", "knee2_release", "knee2_leave", "liftoff2", "slip2", "arc2_back",
               "arc2_front", "pass", "ground2_up")
# accumulators (max is kept): -clearance in the passing window, |tau1|, |tau2|, ratio1, ratio2
A_NEGCLEAR, A_TAU1, A_TAU2, A_RATIO1, A_RATIO2 = range(5)
N_ACC = 5

# the generated functions (pipeline.dynamics._kneed_generated)
GENERATED_NAMES = ("mass_matrix", "bias", "contact1", "contact2", "geom1", "geom2", "energy",
                   "angular_momentum", "com")


def constrained(M, f, q, qd, p, c1, c2, k1, k2, accel, x, out):
    """Solve M x − Γᵀ ι = f, Γ x = γ for the active constraints: feet 1, 2 rolling (``c1``,
    ``c2``), knees 1, 2 locked (``k1``, ``k2``); γ = −Γ̇ q̇ with ``accel``, else 0. Fills x
    (6,) and the active entries of ``out`` (6,) [foot 1 x, n, foot 2 x, n, knee 1, knee 2]
    (the others are left alone). A locked knee's x is 0: the system is solved for the free
    coordinates and the feet's forces only (7 unknowns instead of 9 in single stance), and
    the lock's torque follows from its own row. A singular system raises
    ``ZeroDivisionError``; a non-finite one (from a non-finite state) gives NaN in x and
    ``out`` (:mod:`pipeline.dynamics.numerics.lu`)."""
    # contact rows (foot 1 x, y; foot 2 x, y)
    Jc = carray(stack_f8(24), (4, 6))
    gam = carray(stack_f8(4), (4,))
    J = carray(stack_f8(12), (2, 6))
    c = carray(stack_f8(2), (2,))
    m = 0
    for foot in range(2):
        if (c1 if foot == 0 else c2) == 1:
            if foot == 0:
                contact1(q, qd, p, J, c)
            else:
                contact2(q, qd, p, J, c)
            for r in range(2):
                for j in range(6):
                    Jc[m + r, j] = J[r, j]
                gam[m + r] = -c[r] if accel else 0.0
            m += 2
    # free coordinates (not a locked knee)
    free = carray(stack_i8(6), (6,))
    nf = 0
    for i in range(6):
        if not ((i == 3 and k1 == 1) or (i == 5 and k2 == 1)):
            free[nf] = i
            nf += 1
    n = nf + m
    A = carray(stack_f8(100), (10, 10))     # the leading n × n block is used
    b = carray(stack_f8(10), (10,))
    for a in range(nf):
        ia = free[a]
        for bb in range(nf):
            A[a, bb] = M[ia, free[bb]]
        for r in range(m):
            A[a, nf + r] = -Jc[r, ia]
            A[nf + r, a] = Jc[r, ia]
        b[a] = f[ia]
    for r in range(m):
        for r2 in range(m):
            A[nf + r, nf + r2] = 0.0
        b[nf + r] = gam[r]
    piv = carray(stack_i8(10), (10,))
    status = lu_factor(A, piv, n, True)
    if status == LU_SINGULAR:
        raise ZeroDivisionError("singular KKT matrix")
    if status == LU_OK:
        lu_solve(A, piv, b, n)
    else:
        for i in range(n):
            b[i] = np.nan
    for i in range(6):
        x[i] = 0.0
    for a in range(nf):
        x[free[a]] = b[a]
    r = nf
    for foot in range(2):
        if (c1 if foot == 0 else c2) == 1:
            out[2 * foot] = b[r]
            out[2 * foot + 1] = b[r + 1]
            r += 2
    for k in range(2):
        if (k1 if k == 0 else k2) == 1:
            L = 3 + 2 * k
            t = -f[L]
            for j in range(6):
                t += M[L, j] * x[j]
            for r2 in range(m):
                t -= Jc[r2, L] * b[nf + r2]
            out[4 + k] = t


def kkt(y, p, mode, kp, qdd, lam):
    """Solve the phase dynamics: fills q̈ (6,) and lam (6,) (inactive entries 0), from
    M q̈ + h = Q + Γᵀλ, Γ q̈ = −Γ̇ q̇ (:func:`constrained`)."""
    q = y[:6]
    qd = y[6:]
    M = carray(stack_f8(36), (6, 6))
    mass_matrix(q, p, M)
    h = carray(stack_f8(6), (6,))
    bias(q, qd, p, h)
    f = carray(stack_f8(6), (6,))      # Q − h
    for i in range(6):
        lam[i] = 0.0
        f[i] = -h[i]
    if mode[M_SPRING] == 1 and mode[M_K2] == 0:
        # engaged (the phase logic switches it at the stop): smooth across delta = 0
        delta = q[5] - kp[KP_STOP2]
        tau = -kp[KP_K] * delta - kp[KP_D] * qd[5]
        if tau > 0.0:
            tau = 0.0
        f[5] = tau - h[5]
        lam[L_T2] = tau
    constrained(M, f, q, qd, p, mode[M_C1], mode[M_C2], mode[M_K1], mode[M_K2], True, qdd,
                lam)


def impulse(q, qd, p, rows, qd_out, imp):
    """Impulsive velocity jump with the constraints ``rows`` (4,) int [foot 1, foot 2,
    knee 1, knee 2] active: M (q̇⁺ − q̇) = Γᵀ ι, Γ q̇⁺ = 0. Fills q̇⁺ (6,) and the
    impulses ``imp`` (6,) [f1x, f1n, f2x, f2n, k1, k2] (N s, N m s; inactive 0)
    (:func:`constrained`)."""
    M = carray(stack_f8(36), (6, 6))
    mass_matrix(q, p, M)
    f = carray(stack_f8(6), (6,))      # M q̇
    for i in range(6):
        imp[i] = 0.0
        acc = 0.0
        for j in range(6):
            acc += M[i, j] * qd[j]
        f[i] = acc
    constrained(M, f, q, qd, p, rows[0], rows[1], rows[2], rows[3], False, qd_out, imp)


def violations(lam, mode, kp, out):
    """Rates of the contact-violation impulses (3,) from lam."""
    mu = kp[KP_MU]
    out[0] = max(0.0, -lam[L_N1]) if mode[M_C1] == 1 else 0.0
    s = 0.0
    if mode[M_C1] == 1:
        s += max(0.0, abs(lam[L_F1]) - mu * max(lam[L_N1], 0.0))
    if mode[M_C2] == 1:
        s += max(0.0, abs(lam[L_F2]) - mu * max(lam[L_N2], 0.0))
    out[1] = s
    out[2] = max(0.0, lam[L_T1]) if mode[M_K1] == 1 else 0.0


def rhs(t, y, p, mode, kp, out):
    """y' (NY,) into out."""
    qdd = carray(stack_f8(6), (6,))
    lam = carray(stack_f8(6), (6,))
    kkt(y, p, mode, kp, qdd, lam)
    for i in range(6):
        out[i] = y[6 + i]
        out[6 + i] = qdd[i]
    v = carray(stack_f8(3), (3,))
    violations(lam, mode, kp, v)
    out[12] = v[0]
    out[13] = v[1]
    out[14] = v[2]


def arc_clearance(yC, phi, R, arc_b, arc_f):
    """Height [m] above the ground of the lowest point of the printed arc [arc_b, arc_f]
    (foot-frame angles from the foot's lowest point, forward positive)."""
    beta = -phi
    if beta < arc_b:
        beta = arc_b
    elif beta > arc_f:
        beta = arc_f
    return yC - R * np.cos(phi + beta)


def monitor(y, p, mode, kp, g, a):
    """Event values g (N_EV,) and accumulator samples a (N_ACC,)."""
    qdd = carray(stack_f8(6), (6,))
    lam = carray(stack_f8(6), (6,))
    kkt(y, p, mode, kp, qdd, lam)
    q = y[:6]
    g1 = carray(stack_f8(5), (5,))
    g2 = carray(stack_f8(5), (5,))
    geom1(q, p, g1)
    geom2(q, p, g2)
    R2 = p[3 + 12 + 10]
    N1 = lam[L_N1]
    N2 = lam[L_N2]
    g[E_FLIGHT1] = kp[KP_TOLF] - y[Y_IFLIGHT]
    g[E_SLIP1] = kp[KP_TOLF] - y[Y_ISLIP]
    g[E_BUCKLE1] = kp[KP_TOLK] - y[Y_IKNEE]
    g[E_HIP] = q[1] - kp[KP_HIPMIN]
    g[E_ARC1B] = -g1[2] - kp[KP_ARC1B]
    g[E_ARC1F] = kp[KP_ARC1F] + g1[2]
    # the swing foot's height above its floor (KP_FLOOR2: that floor's height above the
    # stance foot's, pipeline.dynamics.disturbance)
    c2 = arc_clearance(g2[1], g2[2], R2, kp[KP_ARC2B], kp[KP_ARC2F]) - kp[KP_FLOOR2]
    g[E_GROUND2] = c2
    g[E_KNEE2HIT] = kp[KP_STOP2] - q[5]
    g[E_KNEE2REL] = -lam[L_T2]
    g[E_KNEE2LEAVE] = q[5] - kp[KP_STOP2]
    g[E_LIFTOFF2] = N2
    g[E_SLIP2] = 1.0  # merged into E_SLIP1
    g[E_ARC2B] = -g2[2] - kp[KP_ARC2B]
    g[E_ARC2F] = kp[KP_ARC2F] + g2[2]
    g[E_PASS] = g1[0] - g2[0]
    g[E_GROUND2UP] = -c2
    if mode[M_C2] == 0 and abs(g2[0] - g1[0]) <= kp[KP_WIN]:
        a[A_NEGCLEAR] = -c2
    else:
        a[A_NEGCLEAR] = -np.inf
    a[A_TAU1] = abs(lam[L_T1])
    a[A_TAU2] = abs(lam[L_T2])
    nmin = kp[KP_NMIN]
    a[A_RATIO1] = abs(lam[L_F1]) / N1 if (mode[M_C1] == 1 and N1 > nmin) else 0.0
    a[A_RATIO2] = abs(lam[L_F2]) / N2 if (mode[M_C2] == 1 and N2 > nmin) else 0.0


_PY_FREE = {(k1, k2): np.array([i for i in range(6)
                                 if not ((i == 3 and k1) or (i == 5 and k2))])
            for k1 in (0, 1) for k2 in (0, 1)}


def py_constrained(M, f, q, qd, p, c1, c2, k1, k2, accel, x, out):
    """:func:`constrained` for the Python engine, with numpy's array operations and solve
    in place of its loops and LU (the same system, the same elimination of locked knees;
    ``numpy.linalg.LinAlgError`` for a singular system)."""
    feet = [leg for leg, on in ((0, c1), (1, c2)) if on == 1]
    m = 2 * len(feet)
    Jc, gam = np.zeros((m, 6)), np.zeros(m)
    c = np.empty(2)
    for r, leg in enumerate(feet):
        (_gen.contact1 if leg == 0 else _gen.contact2)(q, qd, p, Jc[2 * r:2 * r + 2], c)
        if accel:
            gam[2 * r:2 * r + 2] = -c
    free = _PY_FREE[(int(k1), int(k2))]
    nf = free.size
    Jf = Jc[:, free]
    A = np.zeros((nf + m, nf + m))
    A[:nf, :nf] = M[free][:, free]
    A[:nf, nf:] = -Jf.T
    A[nf:, :nf] = Jf
    sol = np.linalg.solve(A, np.concatenate((f[free], gam)))
    x[:] = 0.0
    x[free] = sol[:nf]
    for r, leg in enumerate(feet):
        out[2 * leg:2 * leg + 2] = sol[nf + 2 * r:nf + 2 * r + 2]
    for k, (on, L) in enumerate(((k1, 3), (k2, 5))):
        if on == 1:
            out[4 + k] = M[L] @ x - f[L] - Jc[:, L] @ sol[nf:]


def _build(compile, generated, constrained):
    """The kernels, each compiled by ``compile(template, **callees)`` over the generated
    functions ``generated`` (name → function) and ``constrained``."""
    ns = SimpleNamespace(**generated, constrained=constrained)
    ns.kkt = compile(kkt, mass_matrix=ns.mass_matrix, bias=ns.bias, constrained=constrained)
    ns.impulse = compile(impulse, mass_matrix=ns.mass_matrix, constrained=constrained)
    ns.violations = compile(violations)
    ns.arc_clearance = compile(arc_clearance)
    ns.rhs = compile(rhs, kkt=ns.kkt, violations=ns.violations)
    ns.monitor = compile(monitor, kkt=ns.kkt, geom1=ns.geom1, geom2=ns.geom2,
                         arc_clearance=ns.arc_clearance)
    return ns


SOURCE_DIGEST = source_digest([__file__, _gen.__file__])
"""Digest of this file and the generated one: part of the compiled kernels' and
integrators' cache names (:mod:`pipeline.dynamics.numerics.specialise`)."""
TAG = f"kneed_{SOURCE_DIGEST}"


def _compile_fast(template, **callees):
    return specialise(template, TAG, **callees)


_GENERATED_PY = {n: getattr(_gen, n) for n in GENERATED_NAMES}
_GENERATED_FAST = {n: njit(cache=True)(f) for n, f in _GENERATED_PY.items()}


def _bind_python(template, **callees):
    return bind_globals(template, stack_f8=py_stack_f8, stack_i8=py_stack_i8,
                        carray=py_carray, **callees)


PY = _build(_bind_python, _GENERATED_PY, py_constrained)
"""The kernels as plain Python/numpy (the reference engine)."""
FAST = _build(_compile_fast, _GENERATED_FAST,
              _compile_fast(constrained, contact1=_GENERATED_FAST["contact1"],
                            contact2=_GENERATED_FAST["contact2"]))
"""The kernels numba-compiled."""

_INTEGRATE, _REPLAY = dopri5.bind(FAST.rhs, FAST.monitor, TAG)
_INTEGRATE_STIFF, _REPLAY_STIFF = bdf.bind(FAST.rhs, FAST.monitor, TAG)
_NO_TAPE = dopri5.no_tape()
_NO_TAPE_STIFF = bdf.no_tape(NY)


def integrate_fast(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                   err_weight=None, tape=None):
    """Run the numba integrator (:mod:`pipeline.dynamics.numerics.dopri5`) on the kneed RHS;
    ``err_weight`` (NY,): its per-component tolerance factors (default ones); ``tape``:
    buffers from :func:`pipeline.dynamics.numerics.dopri5.new_tape` to record the step sizes
    into (for :func:`replay_fast`)."""
    if err_weight is None:
        err_weight = np.ones(NY)
    return _INTEGRATE(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed,
                      record, N_EV, N_ACC, err_weight, *(_NO_TAPE if tape is None else tape))


def integrate_stiff(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                    tape=None):
    """:func:`integrate_fast` with the numba BDF (:mod:`pipeline.dynamics.numerics.bdf`): for the
    stiff engaged-knee-stop phase (a knee-damping mode of ≈ −d/I ≈ −6000 1/s limits
    DOPRI5 to h ≈ 3e-4 s there). ``h_fixed`` is ignored; ``tape``: buffers from
    :func:`pipeline.dynamics.numerics.bdf.new_tape` (for :func:`replay_stiff`)."""
    return _INTEGRATE_STIFF(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed,
                            record, N_EV, N_ACC, *(_NO_TAPE_STIFF if tape is None else tape))


def replay_fast(y0, t0, hs, ev, tau0, p, mode, kp):
    """:func:`pipeline.dynamics.numerics.dopri5.replay` on the kneed RHS: ``(ok, t, y)``."""
    return _REPLAY(y0, t0, hs, ev, tau0, p, mode, kp, N_EV, N_ACC)


def replay_stiff(y0, t0, ops, lus, pivs, ev, tau0, p, mode, kp):
    """:func:`pipeline.dynamics.numerics.bdf.replay` on the kneed RHS: ``(ok, t, y)``."""
    return _REPLAY_STIFF(y0, t0, ops, ops.shape[0], lus, pivs, ev, tau0, p, mode, kp,
                         N_EV, N_ACC)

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

Every function exists twice, with the same code: numba-compiled (``FAST``) and plain
Python/numpy (``PY``, used by the scipy reference engine). Their scratch arrays are
``carray(stack_f8(size), shape)``: in ``FAST`` on the stack (no heap allocation: the RHS
took 0.6 µs instead of 1.0 µs with bit-identical results; 0.5 µs with the locked knees
eliminated, :func:`constrained`), in ``PY`` numpy arrays; ``PY`` replaces
:func:`constrained`'s loops by numpy's array operations (``_py_constrained``).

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

import types

import numpy as np
from numba import carray, njit
from numba import types as nbt
from numba.core import cgutils
from numba.extending import intrinsic

from pipeline.dynamics import _kneed_generated as _gen
from pipeline.dynamics.numerics import bdf as _bdf
from pipeline.dynamics.numerics import dopri5 as _integ

# mode indices
M_C1, M_C2, M_K1, M_K2, M_SPRING = range(5)
# kp indices
(KP_K, KP_D, KP_STOP2, KP_MU, KP_HIPMIN, KP_ARC1B, KP_ARC1F, KP_ARC2B, KP_ARC2F, KP_WIN,
 KP_TOLF, KP_TOLK, KP_NMIN) = range(13)
KP_N = 13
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

# generated names used by the core functions below
_GEN_NAMES = ("mass_matrix", "bias", "contact1", "contact2", "geom1", "geom2", "energy",
              "angular_momentum", "com")


def constrained(M, f, q, qd, p, c1, c2, k1, k2, accel, x, out):
    """Solve M x − Γᵀ ι = f, Γ x = γ for the active constraints: feet 1, 2 rolling (``c1``,
    ``c2``), knees 1, 2 locked (``k1``, ``k2``); γ = −Γ̇ q̇ with ``accel``, else 0. Fills x
    (6,) and the active entries of ``out`` (6,) [foot 1 x, n, foot 2 x, n, knee 1, knee 2]
    (the others are left alone). A locked knee's x is 0: the system is solved for the free
    coordinates and the feet's forces only (7 unknowns instead of 9 in single stance), and
    the lock's torque follows from its own row."""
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
    free = carray(stack_f8(6), (6,))
    nf = 0
    for i in range(6):
        if not ((i == 3 and k1 == 1) or (i == 5 and k2 == 1)):
            free[nf] = i
            nf += 1
    n = nf + m
    A = carray(stack_f8(100), (10, 10))     # the leading n × n block is used
    b = carray(stack_f8(10), (10,))
    for a in range(nf):
        ia = int(free[a])
        for bb in range(nf):
            A[a, bb] = M[ia, int(free[bb])]
        for r in range(m):
            A[a, nf + r] = -Jc[r, ia]
            A[nf + r, a] = Jc[r, ia]
        b[a] = f[ia]
    for r in range(m):
        for r2 in range(m):
            A[nf + r, nf + r2] = 0.0
        b[nf + r] = gam[r]
    solve_in_place(A, b, n)
    for i in range(6):
        x[i] = 0.0
    for a in range(nf):
        x[int(free[a])] = b[a]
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
    c2 = arc_clearance(g2[1], g2[2], R2, kp[KP_ARC2B], kp[KP_ARC2F])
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


def solve_in_place(a, x, n):
    """Solve a[:n, :n] x = b in place (``x[:n]`` holds b on entry; ``a`` is overwritten) by
    Gaussian elimination with partial pivoting."""
    for k in range(n):
        piv = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                piv = i
        if big == 0.0:
            raise ZeroDivisionError("singular KKT matrix")
        if piv != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[piv, j]
                a[piv, j] = tmp
            tmp = x[k]
            x[k] = x[piv]
            x[piv] = tmp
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


_PY_FREE = {(k1, k2): np.array([i for i in range(6)
                                 if not ((i == 3 and k1) or (i == 5 and k2))])
            for k1 in (0, 1) for k2 in (0, 1)}


def _py_constrained(M, f, q, qd, p, c1, c2, k1, k2, accel, x, out):
    """:func:`constrained` for the Python engine, with numpy's array operations in place of
    its loops (the same system and the same elimination of locked knees)."""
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


def _py_stack_f8(size):
    return None


def _py_carray(buffer, shape):
    return np.empty(shape)


@intrinsic
def _stack_f8(typingctx, size):
    """A pointer to ``size`` (a literal int) float64 in the stack frame of the compiled
    function that calls it (scratch arrays without heap allocation: ``carray`` views of
    it; numba issue #5084)."""
    if not isinstance(size, nbt.IntegerLiteral):
        return None
    n = size.literal_value

    def codegen(context, builder, sig, args):
        ty = context.get_value_type(nbt.float64)
        return cgutils.alloca_once(builder, ty, size=context.get_constant(nbt.intp, n))
    return nbt.CPointer(nbt.float64)(size), codegen


_CORE = (constrained, kkt, impulse, violations, rhs, arc_clearance, monitor)


def _build_py():
    g = {"np": np, "__name__": __name__, "stack_f8": _py_stack_f8, "carray": _py_carray,
         **{n: getattr(_gen, n) for n in _GEN_NAMES},
         **{k: v for k, v in globals().items() if k.isupper()}}
    ns = types.SimpleNamespace(**{n: getattr(_gen, n) for n in _GEN_NAMES})
    for f in _CORE:
        nf = types.FunctionType(f.__code__, g, f.__name__)
        g[f.__name__] = nf
        setattr(ns, f.__name__, nf)
    g["constrained"] = ns.constrained = _py_constrained
    return ns


def _source_digest() -> str:
    """Digest of this file and the generated one. Numba's disk cache checks only the file
    that defines a function, so the compiled functions (and the integrators bound to
    them, which inline them) carry it in their names to be recompiled when either
    file changes."""
    import hashlib
    from pathlib import Path

    h = hashlib.sha1()
    for f in (__file__, _gen.__file__):
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:12]


SOURCE_DIGEST = _source_digest()


def _build_fast():
    g = {"np": np, "__name__": __name__,
         **{k: v for k, v in globals().items() if k.isupper()}}
    ns = types.SimpleNamespace()
    g["solve_in_place"] = njit(cache=True)(solve_in_place)
    g["stack_f8"] = _stack_f8
    g["carray"] = carray
    for n in _GEN_NAMES:
        f = njit(cache=True)(getattr(_gen, n))
        g[n] = f
        setattr(ns, n, f)
    for f in _CORE:
        nf = types.FunctionType(f.__code__, g, f.__name__)
        nf.__qualname__ = f"{f.__name__}_{SOURCE_DIGEST}"
        nf = njit(cache=True)(nf)
        g[f.__name__] = nf
        setattr(ns, f.__name__, nf)
    return ns


PY = _build_py()
FAST = _build_fast()


_INTEGRATE, _REPLAY = _integ.bind(FAST.rhs, FAST.monitor, f"kneed_{SOURCE_DIGEST}")
_INTEGRATE_STIFF, _REPLAY_STIFF = _bdf.bind(FAST.rhs, FAST.monitor, f"kneed_{SOURCE_DIGEST}")
_NO_TAPE = _integ.no_tape()
_NO_TAPE_STIFF = _bdf.no_tape(NY)


def integrate_fast(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                   err_weight=None, tape=None):
    """Run the numba integrator (:mod:`pipeline.dynamics.numerics.dopri5`) on the kneed RHS;
    ``err_weight`` (NY,): its per-component tolerance factors (default ones); ``tape``:
    buffers from :func:`pipeline.dynamics.numerics.dopri5.new_tape` to record the step sizes
    into (for :func:`replay_fast`)."""
    if err_weight is None:
        err_weight = np.ones(NY)
    return _INTEGRATE(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                      N_EV, N_ACC, err_weight, *(_NO_TAPE if tape is None else tape))


def integrate_stiff(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                    tape=None):
    """:func:`integrate_fast` with the numba BDF (:mod:`pipeline.dynamics.numerics.bdf`): for the
    stiff engaged-knee-stop phase (a knee-damping mode of ≈ −d/I ≈ −6000 1/s limits
    DOPRI5 to h ≈ 3e-4 s there). ``h_fixed`` is ignored; ``tape``: buffers from
    :func:`pipeline.dynamics.numerics.bdf.new_tape` (for :func:`replay_stiff`)."""
    return _INTEGRATE_STIFF(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record,
                            N_EV, N_ACC, *(_NO_TAPE_STIFF if tape is None else tape))


def replay_fast(y0, t0, hs, ev, tau0, p, mode, kp):
    """:func:`pipeline.dynamics.numerics.dopri5.replay` on the kneed RHS: ``(ok, t, y)``."""
    return _REPLAY(y0, t0, hs, ev, tau0, p, mode, kp, N_EV, N_ACC)


def replay_stiff(y0, t0, ops, lus, pivs, ev, tau0, p, mode, kp):
    """:func:`pipeline.dynamics.numerics.bdf.replay` on the kneed RHS: ``(ok, t, y)``."""
    return _REPLAY_STIFF(y0, t0, ops, ops.shape[0], lus, pivs, ev, tau0, p, mode, kp,
                         N_EV, N_ACC)

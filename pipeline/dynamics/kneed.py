"""Planar kneed passive walker on circular or point feet: phases, events, impacts and outcomes.

The walker (:class:`KneedWalker`, a ``StepModel``) and its step's phase logic are here;
its options and parameter vectors in :mod:`pipeline.dynamics.kneed_model`, the starting
states in :mod:`pipeline.dynamics.kneed_guesses`, the integration of a phase in
:mod:`pipeline.dynamics.kneed_phase`, the step's recording and replay in
:mod:`pipeline.dynamics.kneed_replay`, the equations of motion in
:mod:`pipeline.dynamics.kneed_eom` (the names other modules use are importable from
here).

Conventions (all SI; every one is ours where the thesis is silent)
--------------------------------------------------------------------
* ``slope`` [rad] is the incline angle α of thesis eq. 3-4 (V = Σ m g (y cos α + x sin α)
  in the slope frame): **negative = downhill** in the walking direction; the thesis's
  −0.9° … −4.7° are ``slope = math.radians(-0.9)`` … ``math.radians(-4.7)``.
* Slope frame: x along the incline in the walking direction, y along the slope normal,
  ground y = 0. q = [xH, yH, θ1U, θ1K, θ2U, θ2K] (thesis [xH, yH, θU, θK, ψU, ψK]); slot 1
  is always the stance leg (``stance`` names the PlanarLeg in it), slot 2 the swing leg.
* Thigh angles are absolute, from the slope normal, positive when the distal end (knee)
  is downhill/forward of the hip; knee angles are relative, shank φ = θU + θK; knee > 0 is
  hyperextension; the stop is at θK = +``knee_stop``.
* Foot: the shank end at L_B from the knee lies on the foot circle ε behind its lowest
  point, so the circle centre is L_B − R cos ε along the shank and R sin ε forward of it.
  The printed arc spans foot-frame angles ±``PlanarLeg.foot_arc`` (measured from the
  lowest point, forward positive; from the foot part's ``arc_half_angle_rad`` for a built
  design, ±ε for the thesis nominal), or ``KneedOptions.foot_arc`` (back, front) when
  given. Feet roll without slip; a contact point beyond the arc is a ``fall``.
* Point feet: ``R = 0`` (then ``eps = 0``, :class:`pipeline.model.PlanarLeg`): the foot is
  the shank end, rolling without slip is a pivot there, and the foot has no arc (no
  contact-past-the-arc or arc-edge ``fall``; ``foot_arc`` is unused). The sampled
  clearance window ``clearance_window``·R is then empty (``min_clearance_sampled`` None).
  Each leg may be round or pointed on its own.
* Stance knee: held rigid at its section angle (must be on/past its stop at the start).
  ``StanceKnee.COMPLIANT`` (default): held by its stop, so the hold torque λ1 must stay
  ≤ 0 (the stop can only push towards flexion), else ``knee_buckle``.
  ``StanceKnee.LOCKED``: held by a latch for the whole stance whatever the sign of λ1
  (no hold-torque ``knee_buckle``, no stance-knee hold-impulse violation counted; Hsu
  Chen 2007's rigid stance knee).
* Swing knee: free until it reaches its stop. ``KneeModel.COMPLIANT``: one-sided
  spring–damper torque τ = min(0, −k δ − d δ̇) for δ = θK − knee_stop > 0 (thesis);
  ``PLASTIC``: an inelastic impulsive knee strike locks it (it unlocks when its hold torque
  would have to pull, λ2 > 0); ``LOCKED``: both knees rigid at their stops throughout
  (a compass gait on round feet; a step puts both knee angles on their stops, so the
  section state's knee angles and rates are not inputs of the map). The swing knee counts as locked when engaged on its stop (δ > 0) or locked.
* Heel strike: the swing foot's arc reaches the ground (with ``ignore_early_scuff``, if the
  swing foot passes the stance foot below the ground, when it emerges) after the swing foot
  circle centre has passed the stance foot's (x_C2 ≥ x_C1) and with its knee locked.
  Impact: inelastic and impulsive, no slip, no bounce; the new stance knee is locked
  impulsively. ``HeelStrike.UNILATERAL`` (default; physical, as in MuJoCo and on the
  robot): the trailing foot and knee take the first consistent choice of {leaves / stays
  (normal impulse ≥ 0)} × {free (not hyperextending) / locked (impulse ≤ 0)}; total angular
  momentum about the new contact point is conserved when the trailing foot leaves.
  With ``TrailingKnee.LOCKED`` (McGeer 1990, Hsu Chen 2007) the trailing knee is rigid
  through the impact whatever the sign of its impulse (the trailing leg hit as one body)
  and leaves it with zero relative rate; only the trailing foot's choice remains.
  ``HeelStrike.BILATERAL`` (the thesis's DAE reading, for reproducing it): the trailing
  foot's rolling constraint stays active through the impact (its normal impulse may be
  negative: the 4-multiplier double-stance system of thesis eq. 3-11 is applied as is), the
  trailing knee is free unless it would hyperextend past its stop (then locked); the
  post-impact velocity is the one-degree-of-freedom double-stance motion (trailing knee
  folding), and double stance lasts while the trailing foot's normal force is > 0 (often
  it is ≤ 0 at once: lift-off at the impact). This reproduces Table 3-1, which is such a
  state (trailing foot on the ground at rest, its knee folding at −5 rad/s). The two
  conventions have different gaits with different basins: the unilateral gait has a
  longer step and a slow trailing-knee fold (≈ −1.6 … −2 rad/s); a bilateral state does
  not start it (docs/kneed_model.md). ``LOCKED`` knees always use the unilateral impact
  (double stance with both knees rigid has no degree of freedom).
* Section (Poincaré) state, just after heel strike, legs relabelled (new stance leg in
  slot 1): ``x = [θsU, θsK, θwU, θwK, θ̇sU, θ̇sK, θ̇wU, θ̇wK]`` (s stance, w swing).
  ``step`` places the stance foot's contact at x = 0, takes the hip velocity from
  rolling, and ignores θ̇sK (the stance knee is held: it is 0 in every ``x_next``), and
  θ̇wK and both knee angles too with ``LOCKED`` knees. A stance knee up to ``knee_tol`` [rad] below its stop
  counts as on the stop (held at that angle), so the map is smooth at x[1] = stop.
  ``n_trivial_multipliers`` = 8 − dim(image of the map): 4 for compliant knees with the
  bilateral impact (configuration 3 = 4 angles − swing foot on the ground, velocity 1),
  5 plastic (θsK on the stop), 2/3 with the unilateral impact, 5 for locked knees.
  ``default_guess(slope)`` interpolates the nominal fixed points of the walker's
  convention (unilateral, printed arc: −0.8° … −4.5°; bilateral: −1.3° … −2.6°).
* Start of a step (also for arbitrary x0): the trailing foot counts as on the ground if its
  arc is within ``contact_tol`` of it; if it is then moving into the ground it gets the
  impact treatment; if it is pressed (double-stance normal force > 0) the step starts in
  double stance, which ends when that force reaches 0 (``double_stance_time``).
* Bilateral contacts: the feet and the stance knee are held by Lagrange multipliers; the
  violations they would need (pulling feet, friction beyond mu, a pulling knee stop) are
  integrated as impulses, and ``flight``/``slip``/``knee_buckle`` are declared when they
  exceed ``contact_impulse_tol`` [N s] / ``knee_impulse_tol`` [N m s] (a knee strike's
  ~0.1 ms force spike is a micro-hop, not a flight). ``friction_ratio`` is sampled where
  the normal force exceeds ``ratio_min_load`` × the walker's weight.
* Outcomes: ``fall`` (hip below ``fall_hip_fraction``·(L_U + L_B) of the stance leg, or a
  contact past the arc, or touchdown on the arc edge), ``flight`` (stance foot pulled),
  ``slip`` (|F_t|/N > mu), ``scuff`` (swing foot reaches the ground before passing
  the stance foot; ignored with ``ignore_early_scuff``, McGeer), ``knee_buckle`` (stance
  hold torque on the wrong side, the stance knee is flexed at the start, or touchdown with
  the swing knee unlocked), ``timeout`` (``t_max``), ``nonfinite``.
* Integration (``Engine.FAST``, :mod:`pipeline.dynamics.kneed_phase`): numba DOPRI5
  (:mod:`pipeline.dynamics.numerics.dopri5`) at ``rtol``/``atol``. The engaged
  compliant-stop phase is stiff (a knee-damping mode near −d/I ≈ −6000 1/s holds DOPRI5
  to h ≈ 3e-4 s there); with ``stiff_bdf`` that phase uses the numba BDF
  (:mod:`pipeline.dynamics.numerics.bdf`). Its step map is smooth only to about its
  tolerance (Newton/order decisions), so finite differences of it are noise; those of a
  *replayed* step (:meth:`KneedWalker.replayer`, :mod:`pipeline.dynamics.kneed_replay`:
  the recorded step sizes, orders, Newton counts and LUs re-run from a nearby state) are
  exact for that discretisation, which is how the maps use the BDF
  (pipeline.stability.maps.MAP_ENGINE_OPTIONS). It is off by default. In that phase
  DOPRI5's error control weighs the swing knee's rate θ̇wK, the stop's strongly damped
  component whose local errors die out within a millisecond, with
  ``stop_rate_tol_factor`` (30) × the tolerances: h then nears the stability limit
  (5e-4 s) instead of the error estimate's, with an end-of-phase error ~1e-10. With
  ``stiff_bdf`` and ``stiff_start_decays`` n > 0 the phase's first n / rate seconds
  (``rate`` = :func:`stop_rate`, the stop's damping rate d/I_eff at the knee strike: the
  knee's deceleration) run on DOPRI5 and the rest on the BDF. The stop's torque is on
  only while the phase logic has it engaged (from the knee strike to the knee leaving
  the stop), so the RHS is smooth within every phase. ``Engine.REFERENCE``: scipy's
  DOP853 at ``ref_rtol``/``ref_atol`` on the same equations in Python.
* Disturbances (:class:`pipeline.dynamics.disturbance.Disturbance`, ``step(...,
  disturbance=)``; its edges convention): the swing foot's floor is ``min(floor_behind, 0)``
  until it passes the stance foot (a trailing foot on a higher floor leaves it from its
  edge; a lower one is below a step up that rises just behind the stance foot) and
  ``floor_ahead`` after (a step down drops just ahead of the stance foot); the start's
  contact checks take the trailing foot on ``floor_behind``. A swing foot that passes the
  stance foot below the stance floor after a step up, or below a step up ahead, trips on
  its riser (``scuff``; conservative for the one ahead, whose riser may be further on). A
  push adds the hip impulse's constrained response (stance foot rolling, stance knee
  held, a locked swing knee or a trailing foot in double stance kept). The push is an
  idealised impulse, so its own contact impulses are not held to the unilateral contact
  and the friction cone (a real push lasts tens of milliseconds, over which the weight
  keeps the foot loaded; an impulse would lift it for any pull at all); the stance foot's
  normal impulse is the metric ``push_contact_impulse_n`` [N s], and the motion after the
  push is checked as every step's is.
* Metrics: ``step_length`` x_contact(new) − x_contact(old) at heel strike [m] (the
  feet's distance; on round feet it is less than the hip's advance by the stance foot's
  roll); ``hip_advance`` x_H(heel strike) − x_H(start) [m] (for a period-one gait, the
  distance between successive steps' start contacts); ``interleg_angle`` [rad] at heel
  strike (before the impact) between the hip→stance-contact and hip→swing-contact lines
  (:func:`interleg_angle`);
  ``min_clearance`` height of the swing arc's lowest point at the instant the swing
  foot circle centre passes the stance foot's (x_C2 = x_C1, located as an event) [m]
  (None if it never passes); ``min_clearance_sampled`` the minimum over integrator
  samples in the window |x_C2 − x_C1| ≤ ``clearance_window``·R_swing (approximate);
  ``peak_knee_torque`` max |stop/hold torque| on either knee [N m]; ``friction_ratio``
  max |F_t|/N over integrator samples with N ≥ ``ratio_min_load``·weight (both feet);
  ``slip_impulse`` [N s] the integrated friction-cone violation; ``double_stance_time``
  [s]; ``knee_strike_time`` [s]; ``detail`` text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from pipeline.model import LEG_NAMES, PlanarWalker
from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.disturbance import Disturbance, active
from pipeline.dynamics.kneed_guesses import default_guess, table_3_1_state
from pipeline.dynamics.kneed_model import (LEG_FIELDS, Q_NAMES, STATE_NAMES, Engine, HeelStrike,
                                           KneedOptions, KneeModel, StanceKnee, TrailingKnee,
                                           leg_vector, n_trivial_multipliers, param_vector)
from pipeline.dynamics.kneed_phase import (integrate_phase_fast, integrate_phase_reference,
                                           stop_rate)
from pipeline.dynamics.kneed_replay import StepTape
from pipeline.dynamics.numerics.dopri5 import MASK_GRAZE, STATUS_EVENT, STATUS_TEND, all_finite
from pipeline.dynamics.outcomes import Outcome, StepResult, Trajectory

# Behaviour version of a step (both engines): keys the maps' cache; tests/test_engine_version.py
ENGINE_VERSION = 5

__all__ = ["ENGINE_VERSION", "Engine", "HeelStrike", "KneeModel", "KneedOptions",
           "KneedWalker", "LEG_FIELDS", "Q_NAMES", "STATE_NAMES", "StanceKnee", "StepTape", "TrailingKnee",
           "interleg_angle", "leg_vector", "param_vector", "stop_rate", "table_3_1_state"]


# impact constraint names -> kneed_eom.impulse's rows
_IMPULSE_ROWS = {"f1": 0, "f2": 1, "k1": 2, "k2": 3}
# events that end a step as a failure (when they fire, or are below 0 at a phase start)
_FAILURE_EVENTS = (E.E_FLIGHT1, E.E_SLIP1, E.E_BUCKLE1, E.E_HIP, E.E_ARC1B, E.E_ARC1F,
                   E.E_SLIP2, E.E_ARC2B, E.E_ARC2F)


@dataclass
class _Run:
    """Mutable bookkeeping of one step."""

    t: float = 0.0
    acc: np.ndarray = field(default_factory=lambda: np.full(E.N_ACC, -np.inf))
    ts: list = field(default_factory=list)
    ys: list = field(default_factory=list)
    double_stance_time: float = 0.0
    knee_strike_time: float | None = None
    clearance_at_pass: float | None = None
    detail: str = ""
    y_end: np.ndarray | None = None
    n_phases: int = 0
    integrator_steps: int = 0
    tape: StepTape | None = None
    hip_x0: float = 0.0     # hip position along the slope at the step's start [m]
    push_impulse_n: float | None = None   # stance foot's normal impulse of a push [N s]


def interleg_angle(q: np.ndarray, p: np.ndarray, g1: np.ndarray, g2: np.ndarray) -> float:
    """Angle [rad] at the hip between the lines from the hip to the two feet's ground
    contact points (the lowest points of the foot circles; the shank ends for point
    feet): a convention-free interleg angle (for straight legs on point feet, the angle
    between the legs).

    Parameters
    ----------
    q : configuration (6,) [m, rad], slope frame
    p : parameter vector (27,)
    g1, g2 : the legs' ``geom`` rows [xC, yC, φ, xK, yK] [m, rad]
    """
    hx, hy = q[0], q[1]
    ax, ay = g1[0] - hx, g1[1] - p[3 + 10] - hy
    bx, by = g2[0] - hx, g2[1] - p[15 + 10] - hy
    return float(math.atan2(abs(ax * by - ay * bx), ax * bx + ay * by))


class KneedWalker:
    """Planar kneed walker implementing ``StepModel`` (see the module docstring).

    Parameters
    ----------
    params : PlanarWalker
    engine : "fast" (numba) or "reference" (scipy solve_ivp, DOP853)
    options : KneedOptions, or keyword overrides of it
    """

    state_names = STATE_NAMES

    def __init__(self, params: PlanarWalker, engine: str | Engine = Engine.FAST,
                 options: KneedOptions | None = None, **kw):
        self.params = params
        self.engine = Engine(engine)
        self.options = options if options is not None else KneedOptions(**kw)
        if options is not None and kw:
            self.options = replace(options, **kw)
        self.symmetric = params.symmetric
        self.ns = E.FAST if self.engine is Engine.FAST else E.PY
        self._integ = (integrate_phase_fast if self.engine is Engine.FAST
                       else integrate_phase_reference)
        self._setups: dict = {}     # (slope, stance) -> (p, kp), see setup

    def __reduce__(self):
        # for worker processes: rebuilt from its parameters (the compiled kernels are
        # module-level, not part of the walker)
        return (KneedWalker, (self.params, self.engine, self.options))

    @property
    def map_noise(self) -> float:
        """Level to which the stride map is smooth in x (its integration's rtol): Newton
        in the maps converges there (pipeline.stability.maps.NEWTON)."""
        o = self.options
        return o.rtol if self.engine is Engine.FAST else o.ref_rtol

    @property
    def can_replay(self) -> bool:
        """Steps can be recorded and replayed (:meth:`replayer`): the fast engine."""
        return self.engine is Engine.FAST

    @property
    def ignored_inputs(self) -> tuple[int, ...]:
        """Section-state indices the step overrides (:meth:`initial_full_state`): θ̇sK, and
        with locked knees both knee angles (put on their stops) and rates."""
        return (1, 3, 5, 7) if self.options.knee is KneeModel.LOCKED else (5,)

    @property
    def n_trivial_multipliers(self) -> int:
        """Structurally zero Floquet multipliers of the 8-dim section map (see the module
        docstring): the image of P has dimension 8 − n."""
        return n_trivial_multipliers(self.options)

    def default_guess(self, slope: float) -> np.ndarray:
        """A starting state (8,) for ``find_gait`` at ``slope`` [rad]: the nominal walker's
        period-one fixed points under this walker's heel-strike convention (compliant knee;
        unilateral: with the printed ±0.5 rad foot arc), interpolated in slope and clamped
        to the slope range they were computed on. (The two conventions' gaits have
        different basins: a bilateral state does not start a unilateral gait.)"""
        return default_guess(self.options.heel_strike, slope)

    def setup(self, slope: float, stance: str = "outer"):
        """(p (27,), kp (KP_N,)) for a step with ``stance`` in slot 1 (kept per (slope,
        stance): params and options are frozen; the engines only read them)."""
        other = "inner" if stance == "outer" else "outer"
        st_leg, sw_leg = self.params.leg(stance), self.params.leg(other)
        self._swing_leg_k, self._swing_leg_d = sw_leg.k, sw_leg.d
        self._swing_leg_stop, self._stance_leg_stop = sw_leg.knee_stop, st_leg.knee_stop
        self._foot_arcs = (st_leg.foot_arc, sw_leg.foot_arc)
        self._point_feet = (st_leg.point_foot, sw_leg.point_foot)
        key = (slope, stance)
        hit = self._setups.get(key)
        if hit is None:
            p = param_vector(self.params, slope, stance)
            if len(self._setups) > 64:
                self._setups.clear()
            hit = self._setups[key] = (p, self._kp(p))
        return hit

    # -- small kinematic helpers ---------------------------------------------------------
    def _kp(self, p: np.ndarray) -> np.ndarray:
        o = self.options
        kp = np.zeros(E.KP_N)
        sw = p[15:27]
        kp[E.KP_K] = self._swing_leg_k
        kp[E.KP_D] = self._swing_leg_d
        kp[E.KP_STOP2] = self._swing_leg_stop
        kp[E.KP_MU] = o.mu
        kp[E.KP_HIPMIN] = o.fall_hip_fraction * (p[3 + 2] + p[3 + 7])
        for i, (ib, jf) in enumerate(((E.KP_ARC1B, E.KP_ARC1F), (E.KP_ARC2B, E.KP_ARC2F))):
            a = self._foot_arcs[i]
            kp[ib], kp[jf] = o.foot_arc if o.foot_arc is not None else (-a, a)
        kp[E.KP_WIN] = o.clearance_window * sw[10]
        kp[E.KP_TOLF] = o.contact_impulse_tol
        kp[E.KP_TOLK] = o.knee_impulse_tol
        kp[E.KP_NMIN] = o.ratio_min_load * self.params.total_mass_kg * self.params.g
        return kp

    def _geom(self, q, p, leg):
        out = np.empty(5)
        (self.ns.geom1 if leg == 1 else self.ns.geom2)(q, p, out)
        return out

    def _contact(self, q, qd, p, leg):
        J = np.empty((2, 6))
        c = np.empty(2)
        (self.ns.contact1 if leg == 1 else self.ns.contact2)(q, qd, p, J, c)
        return J, c

    def clearance(self, q, p, kp, leg=2) -> float:
        """Height [m] of the leg's printed arc above the stance foot's floor (y = 0)."""
        g = self._geom(q, p, leg)
        R = p[3 + 12 * (leg - 1) + 10]
        b, f = ((kp[E.KP_ARC1B], kp[E.KP_ARC1F]) if leg == 1
                else (kp[E.KP_ARC2B], kp[E.KP_ARC2F]))
        return float(E.PY.arc_clearance(g[1], g[2], R, b, f))

    def push(self, y, p, impulse: float, rows) -> tuple[np.ndarray, dict]:
        """Velocities (6,) just after a horizontal hip impulse ``impulse`` [N s] (world
        horizontal, forward positive) with the constraints ``rows`` held, and the
        constraint impulses (:meth:`impact`): M (q̇⁺ − q̇) = Qᵖ + Γᵀ ι, Γ q̇⁺ = 0, where the
        hip is (q[0], q[1]) in the slope frame, so Qᵖ = P (cos α, −sin α, 0, 0, 0, 0)."""
        q = y[:6]
        M = np.empty((6, 6))
        self.ns.mass_matrix(q, p, M)
        alpha = p[2]
        gen = np.zeros(6)
        gen[0], gen[1] = impulse * math.cos(alpha), -impulse * math.sin(alpha)
        free = np.concatenate([q, y[6:12] + np.linalg.solve(M, gen), y[12:]])
        return self.impact(free, p, rows)

    def initial_full_state(self, x0: np.ndarray, p: np.ndarray) -> np.ndarray:
        """y (15,) from a section state: stance contact at x = 0, hip velocity from rolling."""
        q = np.zeros(6)
        q[2:] = x0[:4]
        qd = np.zeros(6)
        qd[2:] = x0[4:]
        qd[3] = 0.0
        if self.options.knee is KneeModel.LOCKED:
            # rigid knees sit on their stops: the knee angles are no free state (else
            # the map would carry them, swapped between the legs, as a ±1 multiplier pair)
            q[3], q[5] = self._stance_leg_stop, self._swing_leg_stop
            qd[5] = 0.0
        g = self._geom(q, p, 1)
        q[0] = -g[0]
        q[1] = p[3 + 10] - g[1]
        J, _ = self._contact(q, qd, p, 1)
        qd[:2] = -J[:, 2:] @ qd[2:]
        return np.concatenate([q, qd, np.zeros(3)])

    def _forces(self, y, p, mode, kp):
        qdd = np.empty(6)
        lam = np.empty(6)
        self.ns.kkt(y, p, mode, kp, qdd, lam)
        return lam

    def impact(self, y, p, rows):
        """Impulsive velocity jump with the constraint set ``rows`` (subset of
        "f1", "f2", "k1", "k2"): returns (qd⁺ (6,), impulses dict [N s] / [N m s])
        (:func:`pipeline.dynamics.kneed_eom.impulse`)."""
        active = np.zeros(4, dtype=np.int64)
        for r in rows:
            active[_IMPULSE_ROWS[r]] = 1
        qd_p, imp = np.empty(6), np.empty(6)
        try:
            self.ns.impulse(y[:6], y[6:12], p, active, qd_p, imp)
        except ZeroDivisionError as exc:
            raise np.linalg.LinAlgError(str(exc)) from None
        il = imp.tolist()
        out = {}
        for r in rows:
            if r in ("f1", "f2"):
                k = 2 * (int(r[1]) - 1)
                out[r + "x"], out[r + "n"] = il[k], il[k + 1]
            else:
                out[r] = il[4 if r == "k1" else 5]
        return qd_p, out

    def _impact_lcp(self, y, p, fixed, foot, knee, knee_free_ok=True):
        """Impact with constraints ``fixed`` plus the first consistent choice for the
        (foot, knee) pair, e.g. foot="f1", knee="k1". Returns (qd⁺, impulses, foot_on,
        knee_locked).

        The pair is a 2-contact LCP with a positive definite Delassus matrix, so exactly one
        choice is consistent; when rounding leaves none within 1e-12, the choice with the
        smallest complementarity violation is taken (never an arbitrary one)."""
        q = y[:6]
        leg = int(foot[1])
        kidx = 3 if knee == "k1" else 5
        choices = [(False, False), (False, True), (True, False), (True, True)]
        if not knee_free_ok:
            choices = [c for c in choices if c[1]]
        best = None
        for foot_on, knee_lock in choices:
            rows = list(fixed) + ([foot] if foot_on else []) + ([knee] if knee_lock else [])
            qd_p, imp = self.impact(y, p, rows)
            if foot_on:
                viol = max(0.0, -imp[foot + "n"])
            else:
                J, _ = self._contact(q, qd_p, p, leg)
                viol = max(0.0, -(J @ qd_p)[1])
            if knee_lock and knee_free_ok:
                viol += max(0.0, imp[knee])
            elif not q[kidx] < self._stop_of(knee, p) - 1e-9:
                viol += max(0.0, qd_p[kidx])
            if viol <= 1e-12:
                return qd_p, imp, foot_on, knee_lock
            if best is None or viol < best[0]:
                best = (viol, (qd_p, imp, foot_on, knee_lock))
        return best[1]

    def _impact_knee(self, y, p, fixed, knee, knee_free_ok=True):
        """Impact with the constraints ``fixed`` and the first consistent choice for
        ``knee``: free if it does not hyperextend past its stop, else locked. Returns
        (qd⁺, impulses, knee_locked)."""
        kidx = 3 if knee == "k1" else 5
        if knee_free_ok:
            qd_p, imp = self.impact(y, p, list(fixed))
            if qd_p[kidx] <= 1e-12 or y[kidx] < self._stop_of(knee, p) - 1e-9:
                return qd_p, imp, False
        qd_p, imp = self.impact(y, p, list(fixed) + [knee])
        return qd_p, imp, True

    def _stop_of(self, knee, p):
        return self._stance_leg_stop if knee == "k1" else self._swing_leg_stop

    # -- the step ---------------------------------------------------------------------
    def phase_calls(self, x0, slope: float, *, stance: str = "outer") -> list[list]:
        """Arguments (copies) of each DOPRI5 phase integration of one fast-engine step from
        ``x0``, ``(y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record)``, and for
        the engaged-stop phase a 12th, its error weights (NY,): for tests and benchmarks of
        the integrators on the walker's own phases."""
        if self.engine is not Engine.FAST:
            raise ValueError("phase_calls needs the fast engine")
        calls = []
        orig = E.integrate_fast

        def capture(*a, **k):
            calls.append([np.array(v, copy=True) if isinstance(v, np.ndarray) else v
                          for v in a])
            return orig(*a, **k)

        E.integrate_fast = capture
        try:
            self.step(x0, slope, stance=stance)
        finally:
            E.integrate_fast = orig
        return calls

    def replayer(self, x0, slope: float, *, stance: str = "outer",
                 disturbance: Disturbance | None = None
                 ) -> tuple[StepResult, Callable[..., StepResult | None] | None]:
        """The step from ``x0`` and a smooth stand-in for it near ``x0``.

        Returns ``(result, replay)``: ``replay(x)`` (8,) → the step's
        :class:`StepResult` re-runs the step from a nearby section state ``x`` with the
        decisions the step from ``x0`` took (:class:`StepTape`): the same phases, step
        sizes, BDF orders, Newton iteration counts and LUs, each phase ending on its own
        event's root. It is a
        smooth function of ``x`` (one fixed discretisation), so finite differences of it
        are accurate at any step size where the step's are noise; it equals the step at
        ``x0`` to ~1e-15; its metrics are the replayed step's, except the maxima over the
        integrator's samples (``friction_ratio``, ``peak_knee_torque``, clearances),
        which are the recorded step's. ``replay`` returns None where the step's phase
        logic takes another path (another mode, a failure at a phase start, more or
        fewer phases) or an event root is not found; within a phase the recorded event
        ends it, so it is meant for states within ~1e-4 of ``x0``
        (:data:`pipeline.dynamics.gait.REPLAY_RADIUS`). ``replay`` is None when the step
        failed or the fast engine is not in use. ``disturbance``: the step's, and the
        default of ``replay(x, disturbance=...)`` (a nearby floor height replays smoothly
        too: the strike is its phase's event root).
        """
        if not self.can_replay:
            return self.step(x0, slope, stance=stance, disturbance=disturbance), None
        tape = StepTape()
        res = self.step(x0, slope, stance=stance, tape=tape, disturbance=disturbance)
        if res.outcome is not Outcome.STEP or not tape.complete:
            return res, None

        def replay(x: np.ndarray, disturbance: Disturbance | None = disturbance
                   ) -> StepResult | None:
            tape.replaying, tape.cursor = True, 0
            r = self.step(x, slope, stance=stance, tape=tape, disturbance=disturbance)
            if r.outcome is not Outcome.STEP or tape.cursor != len(tape.phases):
                return None
            return r

        return res, replay

    def step(self, x0, slope: float, *, stance: str = "outer", record: bool = False,
             tape: StepTape | None = None, disturbance: Disturbance | None = None
             ) -> StepResult:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (8,):
            raise ValueError(f"x0 must have shape (8,) ({', '.join(STATE_NAMES)}), got {x0.shape}")
        if stance not in LEG_NAMES:
            raise ValueError(f"stance must be one of {LEG_NAMES}, got {stance!r}")
        if not math.isfinite(slope):
            raise ValueError(f"slope must be finite, got {slope!r}")
        if not all_finite(x0):
            return StepResult(Outcome.NONFINITE, None, 0.0, {"detail": "x0 not finite"})
        p, kp = self.setup(slope, stance)
        o = self.options
        run = _Run(tape=tape)
        res = self._run_step(x0, p, kp, run, record, active(disturbance))
        outcome, x_next, metrics = res
        metrics.setdefault("double_stance_time", run.double_stance_time)
        metrics["friction_ratio"] = float(max(run.acc[E.A_RATIO1], run.acc[E.A_RATIO2], 0.0))
        metrics["peak_knee_torque"] = float(max(run.acc[E.A_TAU1], run.acc[E.A_TAU2], 0.0))
        mc = -run.acc[E.A_NEGCLEAR]
        metrics["min_clearance"] = run.clearance_at_pass
        metrics["min_clearance_sampled"] = float(mc) if np.isfinite(mc) else None
        metrics["slip_impulse"] = float(run.y_end[E.Y_ISLIP]) if run.y_end is not None else 0.0
        metrics["knee_strike_time"] = run.knee_strike_time
        metrics["integrator_steps"] = run.integrator_steps
        metrics["detail"] = run.detail
        if run.push_impulse_n is not None:
            metrics["push_contact_impulse_n"] = run.push_impulse_n
        traj = None
        if record and run.ts:
            t = np.concatenate(run.ts)
            yy = np.vstack(run.ys)
            traj = Trajectory(t=t, q=yy[:, :6], qd=yy[:, 6:12], names=Q_NAMES)
        if x_next is not None and not all_finite(x_next):
            outcome, x_next = Outcome.NONFINITE, None
        if outcome is Outcome.STEP and o.t_max < run.t:
            outcome = Outcome.TIMEOUT
        return StepResult(outcome, x_next, float(run.t), metrics, traj)

    def _run_step(self, x0, p, kp, run: _Run, record, dist: Disturbance | None = None):
        o = self.options
        # the swing foot's floor before and after it passes the stance foot
        behind = ahead = 0.0
        kp_pre = kp_post = kp
        if dist is not None and (dist.floor_ahead != 0.0 or dist.floor_behind != 0.0):
            behind, ahead = dist.floor_behind, dist.floor_ahead
            kp_pre, kp_post = kp.copy(), kp.copy()
            kp_pre[E.KP_FLOOR2] = min(behind, 0.0)
            kp_post[E.KP_FLOOR2] = ahead
        push_at = dist.push_time if dist is not None and dist.has_push else None
        locked = o.knee is KneeModel.LOCKED
        plastic = o.knee is KneeModel.PLASTIC
        latched = o.stance_knee is StanceKnee.LOCKED   # no hold-torque sign check
        point1, point2 = self._point_feet
        if not locked and x0[1] < self._stance_leg_stop - o.knee_tol:
            run.detail = "stance knee flexed off its stop at the start"
            return Outcome.KNEE_BUCKLE, None, {}
        y = self.initial_full_state(x0, p)
        run.hip_x0 = float(y[0])
        q = y[:6]
        c2 = self.clearance(q, p, kp) - behind    # above the trailing foot's own floor
        if c2 < -o.contact_tol:
            run.detail = "swing foot starts below the ground"
            return Outcome.SCUFF, None, {}
        # swing-knee state
        stop2 = self._swing_leg_stop
        k2_locked = locked
        engaged = False
        if plastic and y[5] >= stop2 - 1e-9 and y[11] >= -1e-12:
            k2_locked = True
        if o.knee is KneeModel.COMPLIANT:
            engaged = y[5] > stop2 or (y[5] == stop2 and y[11] > 0)
        # trailing foot: on the ground?
        ds = False
        if c2 <= o.contact_tol:
            J, _ = self._contact(q, y[6:12], p, 2)
            vn = (J @ y[6:12])[1]
            if vn < -1e-9:
                try:
                    qd_p, imp, foot_on, k_lock = self._impact_lcp(
                            y, p, ["f1", "k1"], "f2", "k2", knee_free_ok=not locked)
                except np.linalg.LinAlgError:
                    run.detail = "singular start projection"
                    return Outcome.NONFINITE, None, {}
                y = np.concatenate([q, qd_p, y[12:]])
                self._add_impulse_violations(y, imp, p)
                ds = foot_on
                k2_locked = k2_locked or k_lock
            else:
                mode = np.array([1, 1, 1, int(k2_locked), int(engaged)])
                lam = self._forces(y, p, mode, kp)
                if abs(vn) <= 1e-9 and lam[E.L_N2] > 0:
                    ds = True
        if plastic and k2_locked:
            mode = np.array([1, int(ds), 1, 1, 0])
            if self._forces(y, p, mode, kp)[E.L_T2] > 0:
                k2_locked = False
        passed = False
        ground_up = False  # after passing below the ground (ignore_early_scuff): wait to emerge
        ground_armed = not ds and not o.ignore_early_scuff
        t = 0.0
        for _phase in range(o.max_phases):
            kp = kp_post if passed else kp_pre
            if push_at is not None and push_at <= t:
                rows = ["f1", "k1"] + (["f2"] if ds else []) + (["k2"] if k2_locked else [])
                try:
                    qd_p, imp = self.push(y, p, dist.push_impulse, rows)
                except np.linalg.LinAlgError:
                    run.detail = "singular push response"
                    return Outcome.NONFINITE, None, {}
                y = np.concatenate([y[:6], qd_p, y[12:]])
                run.push_impulse_n = float(imp["f1n"])
                push_at = None
            mode = np.array([1, int(ds), 1, int(k2_locked), int(engaged)], dtype=np.int64)
            ml = [0] * E.N_EV
            for k in (E.E_FLIGHT1, E.E_SLIP1, E.E_HIP):
                ml[k] = 1
            if not point1:   # a point foot has no arc to leave
                ml[E.E_ARC1B] = ml[E.E_ARC1F] = 1
            if not locked and not latched:
                ml[E.E_BUCKLE1] = 1
            if ds:
                for k in (E.E_LIFTOFF2, E.E_SLIP2):
                    ml[k] = 1
                if not point2:
                    ml[E.E_ARC2B] = ml[E.E_ARC2F] = 1
            else:
                # the swing foot's clearance can graze: look inside steps for it
                ml[E.E_GROUND2] = MASK_GRAZE if ground_armed and not ground_up else 0
                ml[E.E_GROUND2UP] = int(ground_armed and ground_up)
                ml[E.E_PASS] = int(not passed)
            if plastic:
                ml[E.E_KNEE2REL if k2_locked else E.E_KNEE2HIT] = 1
            elif o.knee is KneeModel.COMPLIANT:
                ml[E.E_KNEE2LEAVE if engaged else E.E_KNEE2HIT] = 1
            mask = np.array(ml, dtype=np.int64)
            # failures already present at the start of the phase
            gv = np.empty(E.N_EV)
            av = np.empty(E.N_ACC)
            try:
                self.ns.monitor(y, p, mode, kp, gv, av)
            except Exception as exc:  # singular KKT matrix
                run.detail = f"constraint system failed: {exc}"
                return Outcome.NONFINITE, None, {}
            gl = gv.tolist()
            if ds and gl[E.E_LIFTOFF2] <= 0:  # trailing foot not pressed: lift off now
                ds = False
                ground_armed = passed or not o.ignore_early_scuff
                continue
            if plastic and k2_locked and gl[E.E_KNEE2REL] < 0:
                k2_locked = False
                continue
            for k in _FAILURE_EVENTS:
                if ml[k] and gl[k] < 0:
                    run.t = t
                    return self._fail(k, run, at_start=True)
            t_end = o.t_max if push_at is None else min(o.t_max, push_at)
            st, ev, t1, y1, acc, tt, ty, n_rk = self._integ(y.copy(), t, t_end, p, mode, kp,
                                                            mask, o, record, stiff=engaged,
                                                            tape=run.tape)
            run.integrator_steps += n_rk
            run.acc = np.maximum(run.acc, acc)
            if record and tt is not None:
                run.ts.append(np.asarray(tt))
                run.ys.append(np.asarray(ty))
            if ds:
                run.double_stance_time = t1   # double stance only starts a step (t = 0)
            run.t = t = float(t1)
            y = np.asarray(y1, dtype=float).copy()
            run.y_end = y
            run.n_phases += 1
            if st == STATUS_TEND and t_end < o.t_max:
                continue                   # the push's time: it is applied above
            if st == STATUS_TEND:
                run.detail = f"no heel strike within t_max = {o.t_max} s"
                return Outcome.TIMEOUT, None, {}
            if st != STATUS_EVENT or not all_finite(y):
                run.detail = "integration produced a non-finite state"
                return Outcome.NONFINITE, None, {}
            if ev in _FAILURE_EVENTS:
                return self._fail(ev, run)
            if ev == E.E_LIFTOFF2:
                ds = False
                ground_armed = passed or not o.ignore_early_scuff
            elif ev == E.E_PASS:
                passed = True
                ground_armed = True
                run.clearance_at_pass = self.clearance(y[:6], p, kp)
                J2, _ = self._contact(y[:6], y[6:12], p, 2)
                vy = (J2 @ y[6:12])[1]
                cp = run.clearance_at_pass - ahead
                ground_up = o.ignore_early_scuff and (cp < -1e-9 or (abs(cp) <= 1e-9 and vy < 0))
                if not o.ignore_early_scuff and ((behind < 0.0 and run.clearance_at_pass < 0.0)
                                                 or (ahead > 0.0 and cp < 0.0)):
                    run.detail = ("swing foot below a step up when it passed the stance foot "
                                  "(it trips on its riser)")
                    return Outcome.SCUFF, None, {}
            elif ev == E.E_KNEE2HIT:
                if run.knee_strike_time is None:
                    run.knee_strike_time = t
                if plastic:
                    rows = ["f1", "k1", "k2"] + (["f2"] if ds else [])
                    try:
                        qd_p, imp = self.impact(y, p, rows)
                    except np.linalg.LinAlgError:
                        run.detail = "singular knee-strike impact"
                        return Outcome.NONFINITE, None, {}
                    y[6:12] = qd_p
                    self._add_impulse_violations(y, imp, p)
                    k2_locked = True
                else:
                    engaged = True
            elif ev == E.E_KNEE2REL:
                k2_locked = False
            elif ev == E.E_KNEE2LEAVE:
                engaged = False
            elif ev in (E.E_GROUND2, E.E_GROUND2UP):
                g1, g2 = self._geom(y, p, 1), self._geom(y, p, 2)
                passed = g2[0] >= g1[0]
                if not passed:
                    if o.ignore_early_scuff:
                        ground_armed = False
                        continue
                    run.detail = "swing foot touched the ground before passing the stance foot"
                    return Outcome.SCUFF, None, {}
                if not (k2_locked or engaged):
                    run.detail = "touchdown with the swing knee unlocked"
                    return Outcome.KNEE_BUCKLE, None, {}
                beta = -g2[2]
                if not point2 and not (kp[E.KP_ARC2B] <= beta <= kp[E.KP_ARC2F]):
                    run.detail = "touchdown on the edge of the foot arc"
                    return Outcome.FALL, None, {}
                try:
                    return self._heel_strike(y, p, run, g1, g2)
                except np.linalg.LinAlgError:
                    run.detail = "singular heel-strike impact"
                    return Outcome.NONFINITE, None, {}
        run.detail = f"more than {o.max_phases} phases in one step"
        return Outcome.TIMEOUT, None, {}

    def _add_impulse_violations(self, y, imp, p):
        """Add an impact's contact-violation impulses to y[12:15] (see kneed_eom)."""
        mu = self.options.mu
        y[E.Y_IFLIGHT] += max(0.0, -imp.get("f1n", 0.0))
        for f in ("f1", "f2"):
            if f + "n" in imp:
                y[E.Y_ISLIP] += max(0.0, abs(imp[f + "x"]) - mu * max(imp[f + "n"], 0.0))
        y[E.Y_IKNEE] += max(0.0, imp.get("k1", 0.0))

    def _fail(self, ev, run: _Run, at_start=False):
        outcome, text = {
            E.E_FLIGHT1: (Outcome.FLIGHT, "stance foot unloaded"),
            E.E_SLIP1: (Outcome.SLIP, "friction beyond mu at a foot on the ground (stance or "
                                      "trailing: the violations are integrated together)"),
            E.E_SLIP2: (Outcome.SLIP, "trailing foot friction ratio above mu"),
            E.E_BUCKLE1: (Outcome.KNEE_BUCKLE, "stance knee hold torque left the stop's side"),
            E.E_HIP: (Outcome.FALL, "hip too low"),
            E.E_ARC1B: (Outcome.FALL, "stance contact past the back of the foot arc"),
            E.E_ARC1F: (Outcome.FALL, "stance contact past the front of the foot arc"),
            E.E_ARC2B: (Outcome.FALL, "trailing contact past the back of the foot arc"),
            E.E_ARC2F: (Outcome.FALL, "trailing contact past the front of the foot arc"),
        }[ev]
        run.detail = text + (" (at the start)" if at_start else "")
        return outcome, None, {}

    def _heel_strike(self, y, p, run: _Run, g1, g2):
        locked = self.options.knee is KneeModel.LOCKED
        rigid_trailing = self.options.trailing_knee is TrailingKnee.LOCKED
        if self.options.heel_strike is HeelStrike.BILATERAL and not locked:
            qd_p, imp, k_lock = self._impact_knee(y, p, ["f2", "k2", "f1"], "k1",
                                                  knee_free_ok=not locked)
            foot_on = True
        else:
            qd_p, imp, foot_on, k_lock = self._impact_lcp(
                y, p, ["f2", "k2"], "f1", "k1", knee_free_ok=not (locked or rigid_trailing))
        o = self.options
        physical = o.heel_strike is HeelStrike.UNILATERAL or locked
        feet = ["f2"] + (["f1"] if foot_on and physical else [])
        excess = sum(max(0.0, abs(imp[f + "x"]) - o.mu * max(imp[f + "n"], 0.0)) for f in feet)
        if excess > o.contact_impulse_tol:
            run.detail = (f"heel-strike impulse outside the friction cone (mu = {o.mu:g}) by "
                          f"{excess:.3g} N s")
            return Outcome.SLIP, None, {}
        q = y[:6]
        qn = np.array([q[0], q[1], q[4], q[5], q[2], q[3]])
        qdn = np.array([qd_p[0], qd_p[1], qd_p[4], qd_p[5], qd_p[2], qd_p[3]])
        x_next = np.concatenate([qn[2:], qdn[2:]])
        x_next[5] = 0.0
        metrics = {
            "step_length": float(g2[0] - g1[0]),
            "hip_advance": float(q[0] - run.hip_x0),
            "interleg_angle": interleg_angle(q, p, g1, g2),
            "impact_impulse_n": float(imp["f2n"]),
            "strike_knee_impulse": float(imp["k2"]),
            "trailing_foot_stays": bool(foot_on),
            "trailing_impulse_n": float(imp.get("f1n", 0.0)),
            "trailing_knee_locked": bool(k_lock),
            "pre_impact_state": y.copy(),
            "post_impact_qd": qd_p.copy(),
        }
        return Outcome.STEP, x_next, metrics

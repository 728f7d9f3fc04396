"""3D (MuJoCo) walks on the thesis's ramps and on constant slopes.

Conventions
-----------
* Slopes [rad] as in :mod:`pipeline.dynamics.kneed`: negative = downhill in +X.
* Ground: a chain of straight pieces (:class:`pipeline.sim3d.mjcf.GroundPiece`, boxes); arc
  length ``s`` [m] along the surface, s = 0 at the start of the first plateau, with a 1 m
  run-in at the first plateau's incline before it and a 2 m run-out after the last.
* The thesis's ramps (its Adams simulations): 1: −1° … −5° by −0.1°, 5 m plateaus;
  2: −1° … 0° by +0.1°, 5 m; 3: −2° … −5° by −0.5°, 10 m.
* Start: the planar period-one fixed point (``find_gait``) at the first plateau's incline
  (if the planar walker has none there, the nearest incline towards −3° that has one, by
  0.1°); outer leg in stance, its foot contact at s = 0.3 m. Planar → 3D: hip (X, Z) =
  contact point + xH t + yH n (t, n: surface tangent and normal), thigh joint = planar
  thigh angle + incline (the joint is measured from the vertical), knee joint = planar knee.
* Knee stops: τ = min(0, −k δ − d δ̇) for δ = knee − stop > 0 (else 0), switched every time
  step: the spring −k δ as ``qfrc_applied`` (explicit), the damper as the joint's
  ``dof_damping`` = d (integrated implicitly by ``implicitfast``: an explicit damper of
  d = 26 N m s/rad on the light swing shank is unstable at dt = 0.5 ms and bounces the knee
  off its stop).
* Events (checked every ``MONITOR_EVERY`` time steps): a leg touches down when one of its
  feet gets a contact after ≥ ``MIN_AIR_S`` in the air; ahead of the stance contact it is a
  heel strike (a step: the leg becomes the stance leg), behind it a scuff (counted).
* Outcomes: ``walked`` (the hip passed the end of the last plateau), ``steps_done`` (N steps
  on a constant slope), ``fall_knee_buckle`` (hip below half the leg length with the stance
  knee flexed > 0.1 rad off its stop), ``fall_hip_drop`` (hip below half the leg length
  otherwise), ``fall_off_foot_front`` / ``fall_off_foot_back`` (a ground contact beyond the
  printed arc of a foot, ±``Foot.arc_half_rad``), ``fall_backwards`` (the hip moved back 5 cm from its
  furthest point), ``stall`` (no heel strike for ``STALL_S``), ``nonfinite``, ``timeout``.
* Settling after an incline change: the first step k on the plateau from which
  ``SETTLE_RUN`` consecutive |L_j − L_{j−2}| are ≤ ``SETTLE_TOL_M`` (same-leg strides,
  since the two planar legs differ): the end of the transient. "Stays within" is not
  used: the contacts' steady 0.2–3 mm jitter crosses a 2 mm band now and then, which
  made the count jump by 10+ steps with 1e-9 changes of the start state. ``None`` if
  the transient never ends on the plateau.
"""

from __future__ import annotations

import enum
import io
import math
import time
from dataclasses import dataclass, field

import matplotlib
import numpy as np

from pipeline.core.atomic import write_bytes
from pipeline.core.errors import PdwError
from pipeline.dynamics.gait import continue_in_slope, find_gait
from pipeline.dynamics.kneed import KneedWalker
from pipeline.sim3d.mjcf import GroundPiece, WalkerSpec, mjcf_xml

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MONITOR_EVERY = 4
MIN_AIR_S = 0.05
STALL_S = 2.5
SETTLE_TOL_M = 0.002
SETTLE_RUN = 3
RUN_IN_M = 1.0
RUN_OUT_M = 2.0
START_S_M = 0.3
ARC_TOL_RAD = 1e-3


class RampOutcome(str, enum.Enum):
    WALKED = "walked"
    STEPS_DONE = "steps_done"
    FALL_KNEE_BUCKLE = "fall_knee_buckle"
    FALL_HIP_DROP = "fall_hip_drop"
    FALL_OFF_FOOT_FRONT = "fall_off_foot_front"
    FALL_OFF_FOOT_BACK = "fall_off_foot_back"
    FALL_BACKWARDS = "fall_backwards"
    STALL = "stall"
    NONFINITE = "nonfinite"
    TIMEOUT = "timeout"

    @property
    def walks(self) -> bool:
        return self in (RampOutcome.WALKED, RampOutcome.STEPS_DONE)


@dataclass(frozen=True)
class Ramp:
    """Plateau inclines [deg] and plateau length [m]."""

    name: str
    slopes_deg: tuple[float, ...]
    plateau_m: float


def _series(a: float, b: float, step: float) -> tuple[float, ...]:
    n = int(round((b - a) / step))
    return tuple(round(a + i * step, 10) for i in range(n + 1))


RAMPS = {
    1: Ramp("ramp 1: -1 to -5 deg by -0.1, 5 m", _series(-1.0, -5.0, -0.1), 5.0),
    2: Ramp("ramp 2: -1 to 0 deg by +0.1, 5 m", _series(-1.0, 0.0, 0.1), 5.0),
    3: Ramp("ramp 3: -2 to -5 deg by -0.5, 10 m", _series(-2.0, -5.0, -0.5), 10.0),
}


# -- the surface ----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Surface:
    """Pieces with their start arc length s0 [m]; plateau i spans [i L, (i+1) L]."""

    pieces: tuple[GroundPiece, ...]
    s0: tuple[float, ...]
    plateau_slopes_rad: tuple[float, ...]
    plateau_m: float

    @property
    def end_s(self) -> float:
        """s at the end of the last plateau [m]."""
        return len(self.plateau_slopes_rad) * self.plateau_m

    def _piece_at_x(self, x: float) -> int:
        i = 0
        for j, p in enumerate(self.pieces):
            if x >= p.start_xz[0]:
                i = j
        return i

    def point(self, s: float) -> np.ndarray:
        """(X, Z) of arc length s [m]."""
        i = max(j for j in range(len(self.s0)) if j == 0 or s >= self.s0[j])
        p = self.pieces[i]
        return np.array(p.start_xz) + (s - self.s0[i]) * _t(p.slope_rad)

    def slope_at_s(self, s: float) -> float:
        i = max(j for j in range(len(self.s0)) if j == 0 or s >= self.s0[j])
        return self.pieces[i].slope_rad

    def s_and_height(self, x: float, z: float) -> tuple[float, float, float]:
        """(s of the foot of the normal, height above the surface, local incline) of a
        world point (X, Z)."""
        i = self._piece_at_x(x)
        p = self.pieces[i]
        d = np.array([x, z]) - np.array(p.start_xz)
        return (self.s0[i] + float(d @ _t(p.slope_rad)), float(d @ _n(p.slope_rad)),
                p.slope_rad)

    def plateau_of(self, s: float) -> int:
        return int(min(max(math.floor(s / self.plateau_m), 0), len(self.plateau_slopes_rad) - 1))


def _t(a: float) -> np.ndarray:
    return np.array([math.cos(a), math.sin(a)])


def _n(a: float) -> np.ndarray:
    return np.array([-math.sin(a), math.cos(a)])


def surface(slopes_rad: tuple[float, ...], plateau_m: float) -> Surface:
    """Run-in, plateaus, run-out; s = 0 at the start of the first plateau."""
    lengths = [RUN_IN_M + plateau_m] + [plateau_m] * (len(slopes_rad) - 1) + [RUN_OUT_M]
    slopes = list(slopes_rad) + [slopes_rad[-1]]
    start = -RUN_IN_M * _t(slopes[0])
    pieces, s0 = [], []
    s = -RUN_IN_M
    for L, a in zip(lengths, slopes):
        pieces.append(GroundPiece((float(start[0]), float(start[1])), L, a))
        s0.append(s)
        start = start + L * _t(a)
        s += L
    return Surface(tuple(pieces), tuple(s0), tuple(slopes_rad), plateau_m)


def ramp_surface(ramp: Ramp) -> Surface:
    return surface(tuple(math.radians(a) for a in ramp.slopes_deg), ramp.plateau_m)


# -- the start state ------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Start:
    slope_rad: float          # incline of the planar fixed point used
    x0: np.ndarray            # (8,) planar section state (outer leg in stance)
    note: str


def planar_start(params, slope: float, toward: float = math.radians(-3.0)) -> Start:
    """The planar fixed point at ``slope``. If the default guess does not converge there,
    the nearest incline towards ``toward`` (0.1° steps) that has one is found and the gait
    is continued back to ``slope`` in slope; if the branch ends first, the last incline it
    reached is used (and said in ``note``)."""
    w = KneedWalker(params)
    step = math.radians(0.1) * (1 if toward > slope else -1)
    n = int(abs(toward - slope) / abs(step)) + 1 if abs(toward - slope) > 1e-12 else 1
    for i in range(max(n, 1) + 1):
        s = slope + i * step
        g = find_gait(w, s, w.default_guess(s), try_period_two=False, settle_steps=10)
        if g.state is None or not g.outcome.walks:
            continue
        if i == 0:
            return Start(s, np.asarray(g.state, dtype=float),
                         "planar fixed point at the first incline")
        back = [slope + j * step for j in range(i, -1, -1)]
        c = continue_in_slope(w, back, g.state)
        reached = [(v, gg) for v, gg in zip(c.values, c.gaits)
                   if gg is not None and gg.state is not None and gg.outcome.walks and gg.stable]
        v, gg = reached[-1] if reached else (s, g)
        note = ("planar fixed point at the first incline (continued in slope from "
                f"{math.degrees(s):.2f} deg)" if abs(v - slope) < 1e-12 else
                f"no planar fixed point at {math.degrees(slope):.2f} deg; used the one at "
                f"{math.degrees(v):.2f} deg")
        return Start(v, np.asarray(gg.state, dtype=float), note)
    raise PdwError(f"the planar walker has no fixed point between {math.degrees(slope):.2f} "
                   f"and {math.degrees(toward):.2f} deg to start from")


def state_3d(params, start: Start, surf: Surface, s_contact: float = START_S_M):
    """(joint name → qpos, joint name → qvel) of the 3D model from a planar section state
    with the stance (outer) foot touching at arc length ``s_contact``."""
    w = KneedWalker(params)
    a = surf.slope_at_s(s_contact)
    p, _ = w.setup(a, "outer")
    y = w.initial_full_state(start.x0, p)
    q, qd = y[:6], y[6:12]
    t, n = _t(a), _n(a)
    hip = surf.point(s_contact) + q[0] * t + q[1] * n
    vhip = qd[0] * t + qd[1] * n
    qpos = {"hip_x": hip[0], "hip_z": hip[1], "hip_pitch": 0.0, "outer_hip": q[2] + a,
            "outer_knee_left": q[3], "outer_knee_right": q[3], "inner_hip": q[4] + a,
            "inner_knee": q[5]}
    qvel = {"hip_x": vhip[0], "hip_z": vhip[1], "hip_pitch": 0.0, "outer_hip": qd[2],
            "outer_knee_left": qd[3], "outer_knee_right": qd[3], "inner_hip": qd[4],
            "inner_knee": qd[5]}
    return qpos, qvel


# -- the simulation -------------------------------------------------------------------------
@dataclass
class StepEvent:
    index: int
    t_s: float
    stance: str          # leg that touched down (new stance leg)
    s_m: float           # its contact point [m]
    length_m: float      # s_new − s(stance contact) at the strike [m]
    period_s: float      # time since the previous heel strike [s]
    plateau: int

    @property
    def speed_m_s(self) -> float:
        return self.length_m / self.period_s if self.period_s > 0 else float("nan")


@dataclass
class Trace:
    """Sampled every MONITOR_EVERY time steps: time [s]; outer thigh / outer shank angle
    from the local slope normal, positive distal end forward [rad]; hip velocity along the
    surface [m/s]; hip arc length [m]."""

    t: list = field(default_factory=list)
    outer_thigh: list = field(default_factory=list)
    outer_shank: list = field(default_factory=list)
    hip_speed: list = field(default_factory=list)
    hip_s: list = field(default_factory=list)


@dataclass
class SimResult:
    outcome: RampOutcome
    detail: str
    t_end_s: float
    steps: list
    scuffs: int
    trace: Trace
    start: Start
    wall_s: float = 0.0
    fall_s_m: float | None = None

    @property
    def n_steps(self) -> int:
        return len(self.steps)


def knee_stop_torque(q: float, qd: float, k: float, d: float, stop: float) -> float:
    """One-sided spring–damper [N m]: min(0, −k δ − d δ̇) for δ = q − stop > 0, else 0."""
    delta = q - stop
    if delta <= 0.0:
        return 0.0
    tau = -k * delta - d * qd
    return tau if tau < 0.0 else 0.0


def simulate(spec: WalkerSpec, params, surf: Surface, start: Start, *, max_steps: int | None = None,
             t_max: float = 1e9, record: bool = True, timestep_s: float | None = None
             ) -> SimResult:
    """Walk the 3D model on ``surf`` from ``start`` (see the module docstring)."""
    import mujoco

    kw = {} if timestep_s is None else {"timestep_s": timestep_s}
    m = mujoco.MjModel.from_xml_string(mjcf_xml(spec, surf.pieces, **kw))
    d = mujoco.MjData(m)
    qpos0, qvel0 = state_3d(params, start, surf)
    jid = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i): i for i in range(m.njnt)}
    for name, v in qpos0.items():
        d.qpos[m.jnt_qposadr[jid[name]]] = v
        d.qvel[m.jnt_dofadr[jid[name]]] = qvel0[name]
    mujoco.mj_forward(m, d)
    knees = [(int(m.jnt_qposadr[jid[s.joint]]), int(m.jnt_dofadr[jid[s.joint]]), s.k, s.d,
              s.stop_rad) for s in spec.knee_stops]
    qa = {n: int(m.jnt_qposadr[jid[n]]) for n in jid}
    va = {n: int(m.jnt_dofadr[jid[n]]) for n in jid}
    # feet: geom id → (leg, body id, centre (3,), eps)
    feet = {}
    for b in spec.bodies:
        for f in b.feet:
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f.name)
            feet[gid] = ("outer" if b.name.startswith("outer") else "inner",
                         mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b.name),
                         np.array(f.centre_m), f.arc_half_rad)
    leg_len = {"outer": spec.body("outer_thigh").length_m + spec.body("outer_shank_left").length_m,
               "inner": spec.body("inner_thigh").length_m + spec.body("inner_shank").length_m}
    knee_stop = {s.joint: s.stop_rad for s in spec.knee_stops}
    stance, swing = "outer", "inner"
    air_since = {"outer": None, "inner": 0.0}
    s_contact = {"outer": START_S_M, "inner": None}
    last_strike_t = 0.0
    steps: list[StepEvent] = []
    scuffs = 0
    trace = Trace()
    s_max = -1e9
    outcome, detail = RampOutcome.TIMEOUT, f"t_max {t_max} s reached"
    qp, qv, qf, damp = d.qpos, d.qvel, d.qfrc_applied, m.dof_damping
    dt = m.opt.timestep
    n_iter = 0
    wall0 = time.perf_counter()
    fall_s = None
    while True:
        for qadr, vadr, k, dd, stop in knees:
            delta = qp[qadr] - stop
            if delta > 0.0 and -k * delta - dd * qv[vadr] < 0.0:
                qf[vadr] = -k * delta      # spring: explicit
                damp[vadr] = dd            # damper: implicit (integrator implicitfast)
            else:
                qf[vadr] = 0.0
                damp[vadr] = 0.0
        mujoco.mj_step(m, d)
        n_iter += 1
        if n_iter % MONITOR_EVERY:
            continue
        t = d.time
        if not np.all(np.isfinite(qp)):
            outcome, detail = RampOutcome.NONFINITE, "state not finite"
            break
        hs, hh, a = surf.s_and_height(qp[qa["hip_x"]], qp[qa["hip_z"]])
        vs = float(qv[va["hip_x"]] * math.cos(a) + qv[va["hip_z"]] * math.sin(a))
        pitch = qp[qa["hip_pitch"]]
        if record:
            th = pitch + qp[qa["outer_hip"]] - a
            trace.t.append(t)
            trace.outer_thigh.append(th)
            trace.outer_shank.append(th + qp[qa["outer_knee_left"]])
            trace.hip_speed.append(vs)
            trace.hip_s.append(hs)
        # contacts
        touching = {"outer": [], "inner": []}
        off_arc = None
        for i in range(d.ncon):
            c = d.contact[i]
            for gid in (c.geom1, c.geom2):
                if gid in feet:
                    leg, bid, ctr, eps = feet[gid]
                    pos = np.array(c.pos)
                    local = d.xmat[bid].reshape(3, 3).T @ (pos - d.xpos[bid]) - ctr
                    ang = math.atan2(local[0], local[1])
                    if ang > eps + ARC_TOL_RAD:
                        off_arc = (RampOutcome.FALL_OFF_FOOT_FRONT, leg, ang)
                    elif ang < -eps - ARC_TOL_RAD:
                        off_arc = (RampOutcome.FALL_OFF_FOOT_BACK, leg, ang)
                    touching[leg].append(surf.s_and_height(pos[0], pos[2])[0])
        if off_arc is not None:
            outcome, detail = off_arc[0], (f"{off_arc[1]} foot touches the ground "
                                           f"{math.degrees(off_arc[2]):.1f} deg from its lowest "
                                           f"point (arc ends at ±{math.degrees(eps):.1f})")
            fall_s = hs
            break
        for leg in ("outer", "inner"):
            if touching[leg]:
                s_c = float(np.mean(touching[leg]))
                if leg == swing and air_since[leg] is not None and t - air_since[leg] >= MIN_AIR_S:
                    if s_contact[stance] is not None and s_c > s_contact[stance]:
                        steps.append(StepEvent(len(steps), t, leg, s_c, s_c - s_contact[stance],
                                               t - last_strike_t, surf.plateau_of(s_c)))
                        last_strike_t = t
                        stance, swing = leg, stance
                    else:
                        scuffs += 1
                air_since[leg] = None
                s_contact[leg] = s_c
            elif air_since[leg] is None:
                air_since[leg] = t
        # failures
        st_knee = "outer_knee_left" if stance == "outer" else "inner_knee"
        if hh < 0.5 * leg_len[stance]:
            flexed = qp[qa[st_knee]] < knee_stop[st_knee] - 0.1
            outcome = RampOutcome.FALL_KNEE_BUCKLE if flexed else RampOutcome.FALL_HIP_DROP
            detail = (f"hip {hh:.3f} m above the ground, stance ({stance}) knee "
                      f"{math.degrees(qp[qa[st_knee]]):.1f} deg")
            fall_s = hs
            break
        s_max = max(s_max, hs)
        if hs < s_max - 0.05:
            outcome, detail = RampOutcome.FALL_BACKWARDS, "hip moved back 5 cm"
            fall_s = hs
            break
        if t - last_strike_t > STALL_S:
            outcome, detail = RampOutcome.STALL, f"no heel strike for {STALL_S} s"
            fall_s = hs
            break
        if max_steps is not None and len(steps) >= max_steps:
            outcome, detail = RampOutcome.STEPS_DONE, f"{len(steps)} steps"
            break
        if hs > surf.end_s:
            outcome, detail = RampOutcome.WALKED, "reached the end of the last plateau"
            break
        if t >= t_max:
            break
    return SimResult(outcome, detail, float(d.time), steps, scuffs, trace, start,
                     time.perf_counter() - wall0, fall_s)


# -- per plateau ----------------------------------------------------------------------------
def settle_steps(lengths: list[float], tol: float = SETTLE_TOL_M,
                 run: int = SETTLE_RUN) -> int | None:
    """Steps (from the plateau's first) until ``run`` consecutive |L_j − L_{j−2}| are all
    ≤ tol, i.e. the transient of the incline change is over. (Whether it stays: the 3D
    contacts leave a steady jitter of 0.2–3 mm, so a later single stride past a 2 mm
    band is not the transient; the plateau's walked/fell status says the rest.)"""
    d = [abs(lengths[j] - lengths[j - 2]) for j in range(2, len(lengths))]
    for k in range(len(d) - run + 1):
        if all(x <= tol for x in d[k:k + run]):
            return k + 2
    return None


def plateau_summary(res: SimResult, surf: Surface) -> list[dict]:
    """Per plateau: incline, reached, walked or fell (outcome), steps, settle steps, mean
    step length [m], mean speed [m/s] (over the plateau's last half of steps)."""
    fall_p = surf.plateau_of(res.fall_s_m) if res.fall_s_m is not None else None
    last_p = (surf.plateau_of(res.trace.hip_s[-1]) if res.trace.hip_s else 0)
    out = []
    for i, a in enumerate(surf.plateau_slopes_rad):
        st = [s for s in res.steps if s.plateau == i]
        if fall_p is not None:
            status = ("walked" if i < fall_p else res.outcome.value if i == fall_p
                      else "not reached")
        elif res.outcome is RampOutcome.WALKED:
            status = "walked"
        else:
            status = ("walked" if i < last_p else res.outcome.value if i == last_p
                      else "not reached")
        half = st[len(st) // 2:]
        out.append({
            "plateau": i + 1, "slope_deg": round(math.degrees(a), 6), "status": status,
            "steps": len(st),
            "settle_steps": settle_steps([s.length_m for s in st]),
            "step_length_m": float(np.mean([s.length_m for s in half])) if half else None,
            "speed_m_s": (float(sum(s.length_m for s in half) / sum(s.period_s for s in half))
                          if half else None),
        })
    return out


def result_dict(res: SimResult, surf: Surface) -> dict:
    return {
        "outcome": res.outcome.value, "walks": res.outcome.walks, "detail": res.detail,
        "steps": res.n_steps, "scuffs": res.scuffs, "t_end_s": res.t_end_s,
        "wall_s": res.wall_s, "real_time_factor": res.t_end_s / res.wall_s if res.wall_s else None,
        "start": {"planar_slope_deg": math.degrees(res.start.slope_rad), "note": res.start.note,
                  "state": [float(v) for v in res.start.x0]},
        "plateaus": plateau_summary(res, surf),
        "step_list": [{"t_s": s.t_s, "stance": s.stance, "s_m": s.s_m, "length_m": s.length_m,
                       "period_s": s.period_s, "plateau": s.plateau + 1} for s in res.steps],
    }


def plot(res: SimResult, surf: Surface, path, title: str = "") -> None:
    """Outer thigh and shank angles and the hip velocity vs time (PNG)."""
    tr = res.trace
    t = np.array(tr.t)
    fig, ax = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    ax[0].plot(t, np.degrees(tr.outer_thigh), lw=0.7, label="outer thigh")
    ax[0].plot(t, np.degrees(tr.outer_shank), lw=0.7, label="outer shank")
    ax[0].set_ylabel("angle from slope normal [deg]")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, tr.hip_speed, lw=0.7, color="k")
    ax[1].set_ylabel("hip velocity along ground [m/s]")
    ax[1].set_xlabel("time [s]")
    for s in res.steps:
        if s.index and res.steps[s.index - 1].plateau != s.plateau:
            for a in ax:
                a.axvline(s.t_s, color="0.8", lw=0.5)
    fig.suptitle(f"{title} — {res.outcome.value}: {res.detail}", fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())


__all__ = ["RAMPS", "Ramp", "RampOutcome", "SimResult", "Start", "StepEvent", "Surface",
           "knee_stop_torque", "planar_start", "plateau_summary", "ramp_surface",
           "result_dict", "settle_steps", "simulate", "state_3d", "surface"]

"""The passive compass-gait biped (Goswami, Thuilot, Espiau 1998, Int. J. Robot. Res. 17(12)).

Two rigid straight legs of length l = a + b with point feet, each with a point mass m at
a from the foot (b from the hip), and a point hip mass m_H, on a slope φ (``slope`` [rad],
positive downhill). SI units.

Coordinates follow Goswami et al.: θ_ns (swing, "non-support" leg) and θ_s (stance,
"support" leg) are leg angles from the *vertical*, positive when the leg's foot is ahead
of the hip (downhill, in the walking direction). With the stance foot at the origin, x
downhill-horizontal and y up, the hip is at l(−sin θ_s, cos θ_s) and the swing foot at the
hip + l(sin θ_ns, −cos θ_ns). The swing foot touches the slope when
cos(θ_s + φ) = cos(θ_ns + φ): legs together (θ_ns = θ_s: the scuffing of point feet at
mid-stance, ignored as in the paper) or heel strike, θ_ns + θ_s = −2φ.

Swing phase (Lagrange, derived in ``mass_matrix``/``bias``):
    M(q) q̈ + C(q, q̇) q̇ + G(q) = 0,  q = (θ_ns, θ_s)
Heel strike: perfectly inelastic, no slip, no rebound; the post-impact velocities conserve
(i) the whole walker's angular momentum about the striking foot and (ii) the angular
momentum of the trailing leg about the hip (it leaves the ground unimpeded). Legs are
relabelled after the strike.

Poincaré section: just after heel strike, state ``(theta_ns, theta_s, theta_ns_dot,
theta_s_dot)`` [rad, rad/s]. Every output of the map satisfies θ_ns + θ_s = −2φ, so the
4×4 Jacobian has one eigenvalue that is identically 0 (left eigenvector (1, 1, 0, 0));
``n_trivial_multipliers = 1`` tells the gait layer to set it aside.

Disturbances (:class:`pipeline.dynamics.disturbance.Disturbance`): with a floor
``floor_ahead`` [m] above the stance foot's (along the slope normal) the heel strike is
where the swing foot, after the legs have crossed, comes down to it:
l (cos(θ_s + φ) − cos(θ_ns + φ)) = floor_ahead (the impact is the same momentum balance at
any configuration). The floor behind does not matter (mid-stance scuffing is ignored). A
horizontal hip push P [N s] (forward positive) changes the rates by M⁻¹ Jᵀ P, J the hip's
Jacobian (the stance foot takes the rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.integrate import solve_ivp

from pipeline.dynamics.disturbance import Disturbance, active
from pipeline.dynamics.ivp import sample_dense, two_angle_trajectory
from pipeline.dynamics.outcomes import Outcome, StepResult, Trajectory

STATE_NAMES = ("theta_ns", "theta_s", "theta_ns_dot", "theta_s_dot")

# Goswami et al. 1998 nominal walker and a fixed-point guess at φ = 3° in these coordinates.
GOSWAMI_SLOPE = math.radians(3.0)
GOSWAMI_GUESS = (-0.3234, 0.2187, -0.3772, -1.0918)


class CompassParameterError(ValueError):
    """A compass-gait parameter name or value is not acceptable."""


@dataclass(frozen=True)
class CompassParams:
    """m leg point mass [kg]; m_H hip mass [kg]; a foot→leg mass, b leg mass→hip [m]; g [m/s²]."""

    m: float = 5.0
    m_H: float = 10.0
    a: float = 0.5
    b: float = 0.5
    g: float = 9.81

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v > 0):
                raise CompassParameterError(f"{f.name} must be a finite positive number, got {v!r}")

    @property
    def l(self) -> float:
        return self.a + self.b

    def with_overrides(self, assignments) -> "CompassParams":
        """Apply ``NAME=VALUE`` strings (``--set``); names are the field names."""
        names = [f.name for f in fields(self)]
        values = {}
        for item in assignments:
            name, sep, raw = item.partition("=")
            name = name.strip()
            if not sep:
                raise CompassParameterError(f"--set expects NAME=VALUE, got {item!r}")
            if name not in names:
                raise CompassParameterError(
                    f"unknown compass parameter {name!r}; allowed: {', '.join(names)}")
            try:
                values[name] = float(raw)
            except ValueError:
                raise CompassParameterError(f"--set {name}: {raw!r} is not a number") from None
        return replace(self, **values)


def mass_matrix(p: CompassParams, q: np.ndarray) -> np.ndarray:
    """M(q), (2, 2), for q = (θ_ns, θ_s) [kg m²]."""
    l, a, b, m = p.l, p.a, p.b, p.m
    c = math.cos(q[1] - q[0])
    return np.array([[m * b * b, -m * l * b * c],
                     [-m * l * b * c, p.m_H * l * l + m * (l * l + a * a)]])


def bias(p: CompassParams, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """C(q, q̇) q̇ + G(q), (2,) [N m]."""
    l, a, b, m, g = p.l, p.a, p.b, p.m, p.g
    s = math.sin(q[1] - q[0])
    return np.array([
        m * l * b * s * qd[1] ** 2 + m * b * g * math.sin(q[0]),
        -m * l * b * s * qd[0] ** 2 - g * (p.m_H * l + m * (a + l)) * math.sin(q[1]),
    ])


def rhs(p: CompassParams, y: np.ndarray) -> np.ndarray:
    """d/dt of ``y = [θ_ns, θ_s, θ̇_ns, θ̇_s]``, (4,)."""
    q, qd = y[:2], y[2:]
    qdd = np.linalg.solve(mass_matrix(p, q), -bias(p, q, qd))
    return np.concatenate([qd, qdd])


def kinetic_energy(p: CompassParams, y: np.ndarray) -> float:
    """Kinetic energy [J] of ``y = [θ_ns, θ_s, θ̇_ns, θ̇_s]``."""
    return float(0.5 * y[2:] @ mass_matrix(p, y[:2]) @ y[2:])


def energy(p: CompassParams, y: np.ndarray) -> float:
    """Kinetic + potential energy [J] with the stance foot as height datum (vertical y)."""
    q, qd = y[:2], y[2:]
    T = 0.5 * qd @ mass_matrix(p, q) @ qd
    V = p.g * ((p.m * p.a + (p.m_H + p.m) * p.l) * math.cos(q[1]) - p.m * p.b * math.cos(q[0]))
    return float(T + V)


def _points(p: CompassParams, y: np.ndarray):
    """Positions and velocities (stance foot at origin) of the point masses and the swing foot.

    Returns dict name → (mass, r (2,), v (2,)); masses: stance-leg mass, hip, swing-leg mass;
    ``foot`` has mass 0.
    """
    th_ns, th_s, w_ns, w_s = y
    l, a, b = p.l, p.a, p.b
    e_s = np.array([-math.sin(th_s), math.cos(th_s)])      # foot → hip, stance leg
    de_s = np.array([-math.cos(th_s), -math.sin(th_s)]) * w_s
    e_ns = np.array([math.sin(th_ns), -math.cos(th_ns)])   # hip → foot, swing leg
    de_ns = np.array([math.cos(th_ns), math.sin(th_ns)]) * w_ns
    hip, vhip = l * e_s, l * de_s
    return {
        "stance_mass": (p.m, a * e_s, a * de_s),
        "hip": (p.m_H, hip, vhip),
        "swing_mass": (p.m, hip + b * e_ns, vhip + b * de_ns),
        "foot": (0.0, hip + l * e_ns, vhip + l * de_ns),
    }


def _cross(r: np.ndarray, v: np.ndarray) -> float:
    return float(r[0] * v[1] - r[1] * v[0])


def angular_momenta(p: CompassParams, y: np.ndarray) -> tuple[float, float]:
    """(H of the whole walker about the swing foot, H of the stance leg about the hip) [kg m²/s].

    Absolute velocities, moments about the (momentarily fixed) points. These are the two
    quantities a heel strike conserves: the impulse acts at the striking foot, and the
    trailing leg feels impulses only at the hip and at its own (lifting, unloaded) foot.
    """
    pts = _points(p, y)
    foot = pts["foot"][1]
    h_total = sum(mm * _cross(r - foot, v) for mm, r, v in (pts[k] for k in
                  ("stance_mass", "hip", "swing_mass")))
    mm, r, v = pts["stance_mass"]
    h_trail = mm * _cross(r - pts["hip"][1], v)
    return h_total, h_trail


def impact(p: CompassParams, y_minus: np.ndarray) -> np.ndarray:
    """Heel strike: state after impact with the legs relabelled, (4,).

    Solves the two conservation laws of ``angular_momenta`` (linear in the post-impact
    velocities) for the new (θ̇_ns⁺, θ̇_s⁺), with θ_ns⁺ = θ_s⁻, θ_s⁺ = θ_ns⁻.
    """
    h_minus = np.array(angular_momenta(p, y_minus))
    q_plus = np.array([y_minus[1], y_minus[0]])
    # Post-impact momenta, with the relabelled configuration: the new stance foot is the
    # origin, the old stance foot is the new swing foot. H is linear in velocities.
    cols = []
    for e in (np.array([1.0, 0.0]), np.array([0.0, 1.0])):
        cols.append(_post_momenta(p, np.concatenate([q_plus, e])))
    A = np.column_stack(cols)
    w_plus = np.linalg.solve(A, h_minus)
    return np.concatenate([q_plus, w_plus])


def _post_momenta(p: CompassParams, y: np.ndarray) -> np.ndarray:
    """Post-impact counterparts of ``angular_momenta``: (H about the new stance foot, H of the
    new swing leg about the hip), (2,)."""
    pts = _points(p, y)
    h_total = sum(mm * _cross(r, v) for mm, r, v in (pts[k] for k in
                  ("stance_mass", "hip", "swing_mass")))
    mm, r, v = pts["swing_mass"]
    h_swing = mm * _cross(r - pts["hip"][1], v)
    return np.array([h_total, h_swing])


def push_response(p: CompassParams, y: np.ndarray, impulse: float) -> np.ndarray:
    """State ``[θ_ns, θ_s, θ̇_ns, θ̇_s]`` just after a horizontal impulse ``impulse`` [N s]
    (forward, downhill positive) on the hip: Δq̇ = M⁻¹ Jᵀ P with the hip at
    l(−sin θ_s, cos θ_s), so Jᵀ P = (0, −l cos θ_s P)."""
    q = y[:2]
    gen = np.array([0.0, -p.l * math.cos(q[1]) * impulse])
    return np.concatenate([q, y[2:] + np.linalg.solve(mass_matrix(p, q), gen)])


def ground_force(p: CompassParams, y: np.ndarray, slope: float) -> tuple[float, float]:
    """(tangential downhill, normal) force of the ground on the stance foot [N], slope axes."""
    acc = rhs(p, y)
    # Mass accelerations: derivative of their velocities along the flow (forward difference).
    eps = 1e-7
    F = np.zeros(2)
    pts0 = _points(p, y)
    pts1 = _points(p, y + eps * acc)
    for k in ("stance_mass", "hip", "swing_mass"):
        mm, _r, v0 = pts0[k]
        v1 = pts1[k][2]
        F += mm * ((v1 - v0) / eps - np.array([0.0, -p.g]))
    t_dir = np.array([math.cos(slope), -math.sin(slope)])
    n_dir = np.array([math.sin(slope), math.cos(slope)])
    return float(F @ t_dir), float(F @ n_dir)


def hip_velocity(p: CompassParams, q: np.ndarray, qd: np.ndarray, slope: float) -> np.ndarray:
    """Hip velocity in slope axes (downhill along the slope, along the normal) [m/s], (n, 2)."""
    th_s, w_s = q[:, 1], qd[:, 1]
    vx, vy = -p.l * np.cos(th_s) * w_s, -p.l * np.sin(th_s) * w_s
    c, s = math.cos(slope), math.sin(slope)
    return np.column_stack([vx * c - vy * s, vx * s + vy * c])


@dataclass(frozen=True)
class CompassWalker:
    """Goswami's compass gait as a ``StepModel`` (see the module docstring)."""

    params: CompassParams = CompassParams()
    rtol: float = 1e-11
    atol: float = 1e-12
    t_max: float = 10.0

    state_names = STATE_NAMES
    symmetric = True
    n_trivial_multipliers = 1
    time_unit = "s"
    length_unit = "m"
    min_step_length = 1e-4   # [m]; shorter fixed points are the trivial standing solution
    param_names = tuple(f.name for f in fields(CompassParams))

    def step(self, x0: np.ndarray, slope: float, *, stance: str = "outer",
             record: bool = False, disturbance: Disturbance | None = None) -> StepResult:
        """One step from the section state ``x0`` on slope φ = ``slope`` [rad], meeting
        ``disturbance`` (module docstring; None: the level floor, no push)."""
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (4,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"compass state must be 4 finite numbers, got {x0!r}")
        p, phi = self.params, float(slope)
        d = active(disturbance)
        floor = 0.0 if d is None else d.floor_ahead
        push_pending = d is not None and d.has_push
        f = lambda t, y: rhs(p, y)  # noqa: E731

        def legs_cross(t, y):       # swing leg passes the stance leg (mid-stance scuff)
            return y[0] - y[1]
        legs_cross.terminal = True
        legs_cross.direction = 1

        if floor == 0.0:
            def strike(t, y):       # swing foot reaches the slope ahead of the stance foot
                return y[0] + y[1] + 2.0 * phi
        else:
            def strike(t, y):       # swing foot comes down to the floor ahead
                return p.l * (math.cos(y[1] + phi) - math.cos(y[0] + phi)) - floor
        strike.terminal = True
        strike.direction = -1

        def fall(t, y):             # hip reaches the slope
            return math.cos(y[1] + phi)
        fall.terminal = True

        ts, ys = [], []
        t0, y = 0.0, x0.copy()
        phases = [(strike, fall)]
        if y[0] < y[1]:
            phases.insert(0, (legs_cross, fall))
        pi = 0
        while pi < len(phases):
            events = phases[pi]
            t_end = min(self.t_max, d.push_time) if push_pending else self.t_max
            if push_pending and t_end <= t0:
                y, push_pending = push_response(p, y, d.push_impulse), False
                continue
            sol = solve_ivp(f, (t0, t_end), y, method="DOP853", rtol=self.rtol,
                            atol=self.atol, events=events, dense_output=record)
            if record:
                _sample(sol, ts, ys)
            failure = None
            if not np.all(np.isfinite(sol.y)):
                failure = (Outcome.NONFINITE, "integration produced non-finite values")
            elif sol.t_events[1].size:
                failure = (Outcome.FALL, "hip reached the slope")
            elif sol.status != 1 and not (push_pending and t_end < self.t_max):
                failure = (Outcome.TIMEOUT, f"no heel strike before t = {self.t_max} s")
            if failure is not None:
                return StepResult(failure[0], None, float(sol.t[-1]), {"detail": failure[1]},
                                  _traj(ts, ys) if record else None)
            if sol.status != 1:         # reached the push time within this phase
                t0 = float(sol.t[-1])
                y, push_pending = push_response(p, sol.y[:, -1], d.push_impulse), False
                continue
            t0 = float(sol.t_events[0][0])
            y = sol.y_events[0][0]
            pi += 1

        y_plus = impact(p, y)
        alpha = 0.5 * (y[0] - y[1])           # half inter-leg angle at strike
        ratio, n_min = 0.0, math.inf
        for yy in (x0, y):
            ft, fn = ground_force(p, yy, phi)
            n_min = min(n_min, fn)
            ratio = max(ratio, abs(ft) / fn if fn > 0 else math.inf)
        pts = _points(p, y)
        metrics = {
            # the feet's distance along the slope at heel strike
            "step_length": (2.0 * p.l * math.sin(alpha) if floor == 0.0 else
                            float(pts["foot"][1] @ np.array([math.cos(phi), -math.sin(phi)]))),
            "friction_ratio": ratio,
            "min_normal_force": n_min,
            "double_stance_time": 0.0,
            "impact_energy_loss": kinetic_energy(p, y) - kinetic_energy(p, y_plus),
        }
        return StepResult(Outcome.STEP, y_plus, t0, metrics, _traj(ts, ys) if record else None)

    def hip_velocity(self, traj: Trajectory, slope: float = 0.0) -> np.ndarray:
        return hip_velocity(self.params, traj.q, traj.qd, slope)

    def leg_angles(self, traj: Trajectory) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Leg angles from the vertical [rad] and rates, by slot."""
        return {"stance leg": (traj.q[:, 1], traj.qd[:, 1]),
                "swing leg": (traj.q[:, 0], traj.qd[:, 0])}

    def default_guess(self, slope: float) -> np.ndarray:
        """Goswami's 3° gait, with the inter-leg angle kept, the legs tilted to the slope and
        the rates scaled by √((g/9.81)/(l/1 m)) (the pendulum time scale)."""
        x = np.array(GOSWAMI_GUESS, dtype=float)
        shift = -(x[0] + x[1] + 2.0 * float(slope)) / 2.0
        rate = math.sqrt((self.params.g / 9.81) / self.params.l)
        return np.array([x[0] + shift, x[1] + shift, x[2] * rate, x[3] * rate])


def _sample(sol, ts: list, ys: list, n: int = 120) -> None:
    sample_dense(sol, ts, ys, n)


def _traj(ts: list, ys: list) -> Trajectory:
    return two_angle_trajectory(ts, ys, ("theta_ns", "theta_s"))


__all__ = ["CompassParams", "CompassParameterError", "CompassWalker", "GOSWAMI_GUESS",
           "GOSWAMI_SLOPE", "STATE_NAMES", "angular_momenta", "bias", "energy",
           "ground_force", "hip_velocity", "impact", "kinetic_energy", "mass_matrix",
           "push_response", "rhs"]

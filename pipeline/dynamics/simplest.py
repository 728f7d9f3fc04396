"""The simplest walking model (Garcia, Chatterjee, Ruina, Coleman 1998, J. Biomech. Eng. 120).

A point hip mass on two massless rigid legs of length 1 with infinitesimal point feet,
walking down a slope γ under gravity 1: everything is dimensionless (length unit = leg
length, time unit = sqrt(leg length / g)).

Coordinates (Garcia's): θ is the stance-leg angle from the slope normal, positive when the
stance foot is ahead of (downhill of) the hip, so a step runs from θ ≈ +0.2 to −0.2 with
θ̇ < 0; φ is the angle from the stance leg to the swing leg (swing-leg angle θ − φ).
Swing equations (Garcia eq. 4, small foot-mass limit):

    θ̈ = sin(θ − γ)
    φ̈ = θ̈ + θ̇² sin φ − cos(θ − γ) sin φ

Heel strike when φ = 2θ (scuffing at φ ≈ 0 near mid-stance is ignored, as in the paper);
the transition (Garcia eq. 5) is θ⁺ = −θ⁻, φ⁺ = −φ⁻, θ̇⁺ = cos(2θ⁻) θ̇⁻,
φ̇⁺ = cos(2θ⁻)(1 − cos 2θ⁻) θ̇⁻.

Poincaré section: just after heel strike. On the section φ = 2θ and
φ̇ = (1 − cos 2θ) θ̇, so the section state is the pair ``(theta, theta_dot)``; the 4×4
Jacobian of the paper has two extra, trivially zero, eigenvalues that this 2-state map does
not carry. Slope: ``slope`` = γ [rad], positive downhill.

Disturbances (:class:`pipeline.dynamics.disturbance.Disturbance`): a heel strike on a
floor ``floor_ahead`` above the stance foot's (along the slope normal, leg lengths) ends
the step when the swing foot, once it has passed the stance leg (φ < 0) after mid-stance,
comes down to that height: cos θ − cos(θ − φ) = floor_ahead. Its impact is Garcia's with
the inter-leg angle φ⁻ in place of 2θ⁻ (an impact sees only the legs' relative geometry):
θ⁺ = θ⁻ − φ⁻, φ⁺ = −φ⁻, θ̇⁺ = cos φ⁻ θ̇⁻, φ̇⁺ = cos φ⁻ (1 − cos φ⁻) θ̇⁻. Its result is off
the section (φ⁺ ≠ 2θ⁺), so a disturbed walk uses the walker with ``full_state=True``,
whose section state is the full ``(theta, phi, theta_dot, phi_dot)`` after heel strike (two
more, identically zero, multipliers). The floor behind the stance foot does not matter: the
model ignores the swing foot's scuffing near mid-stance. A push P (horizontal, forward
positive, in units of hip mass × √(g l)) at time t changes θ̇ by −P cos(θ − γ) (the stance
leg takes the impulse's axial part) and φ̇ by that × (1 − cos φ) (the infinitesimal swing
foot keeps its velocity across the massless swing leg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from pipeline.dynamics.disturbance import Disturbance, active
from pipeline.dynamics.ivp import sample_dense, two_angle_trajectory
from pipeline.dynamics.outcomes import Outcome, StepResult, Trajectory

# Behaviour version of a step (as pipeline.dynamics.kneed.ENGINE_VERSION)
ENGINE_VERSION = 1

STATE_NAMES = ("theta", "theta_dot")
FULL_STATE_NAMES = ("theta", "phi", "theta_dot", "phi_dot")

# Garcia et al. 1998 at γ = 0.009 (long-period stable gait; short-period unstable gait).
GARCIA_GAMMA = 0.009
GARCIA_LONG = (0.20031090049483, -0.19983247291764)
GARCIA_SHORT = (0.19393736960624, -0.20386692731962)


def swing_rhs(y: np.ndarray, gamma: float) -> np.ndarray:
    """Time derivative of ``y = [θ, φ, θ̇, φ̇]`` (Garcia eq. 4). Returns shape (4,)."""
    th, ph, thd, phd = y
    thdd = math.sin(th - gamma)
    phdd = thdd + thd * thd * math.sin(ph) - math.cos(th - gamma) * math.sin(ph)
    return np.array([thd, phd, thdd, phdd])


def heel_strike(y_minus: np.ndarray) -> np.ndarray:
    """Garcia eq. 5: state ``[θ, φ, θ̇, φ̇]`` just after heel strike, legs relabelled."""
    th, _ph, thd, _phd = y_minus
    c = math.cos(2.0 * th)
    return np.array([-th, -2.0 * th, c * thd, c * (1.0 - c) * thd])


def impact(y_minus: np.ndarray) -> np.ndarray:
    """Heel strike at any inter-leg angle φ⁻ (a floor step): state ``[θ, φ, θ̇, φ̇]`` after
    it, legs relabelled (module docstring; equal to :func:`heel_strike` when φ⁻ = 2θ⁻)."""
    th, ph, thd, _phd = y_minus
    c = math.cos(ph)
    return np.array([th - ph, -ph, c * thd, c * (1.0 - c) * thd])


def push_response(y: np.ndarray, gamma: float, impulse: float) -> np.ndarray:
    """State ``[θ, φ, θ̇, φ̇]`` just after a horizontal hip push ``impulse`` (forward
    positive, hip mass × √(g l)) on slope γ (module docstring)."""
    th, ph, thd, phd = y
    dthd = -impulse * math.cos(th - gamma)
    return np.array([th, ph, thd + dthd, phd + dthd * (1.0 - math.cos(ph))])


def section_to_full(x: np.ndarray) -> np.ndarray:
    """Section state ``(θ, θ̇)`` → full state ``[θ, φ, θ̇, φ̇]`` with φ = 2θ, φ̇ = (1 − cos 2θ) θ̇."""
    th, thd = float(x[0]), float(x[1])
    return np.array([th, 2.0 * th, thd, (1.0 - math.cos(2.0 * th)) * thd])


def hip_velocity(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Hip velocity in the slope frame (along the slope downhill, along the normal) [leg/time].

    ``q``, ``qd`` are (n, 2) arrays of (θ, φ); the hip is at (−sin θ, cos θ) from the stance
    foot with x downhill. Returns (n, 2).
    """
    th, thd = q[:, 0], qd[:, 0]
    return np.column_stack([-np.cos(th) * thd, -np.sin(th) * thd])


# the events every step watches (scipy solve_ivp events: terminal, with a direction)
def _fall_back(t, y):        # the hip reaches the ground behind the stance foot
    return y[0] - 0.5 * math.pi


def _fall_forward(t, y):     # ... or ahead of it
    return y[0] + 0.5 * math.pi


def _mid_stance(t, y):       # the stance leg passes the slope normal
    return y[0]


_fall_back.terminal = _fall_forward.terminal = _mid_stance.terminal = True
_mid_stance.direction = -1


@dataclass(frozen=True)
class SimplestWalker:
    """Garcia's simplest walker as a ``StepModel``.

    Parameters
    ----------
    rtol, atol : float
        Integration tolerances (scipy ``solve_ivp``, DOP853).
    t_max : float
        Dimensionless time after which a step without heel strike ends as TIMEOUT.
    full_state : bool
        Section state ``(theta, phi, theta_dot, phi_dot)`` instead of ``(theta,
        theta_dot)``: what a walk over floor steps needs (module docstring).
    """

    rtol: float = 1e-11
    atol: float = 1e-12
    t_max: float = 20.0
    full_state: bool = False

    symmetric = True
    time_unit = "1"          # dimensionless: sqrt(l/g)
    length_unit = "1"        # leg lengths
    min_step_length = 1e-3   # shorter fixed points are the trivial standing solution (γ ≈ 0)
    param_names: tuple[str, ...] = ()

    @property
    def state_names(self) -> tuple[str, ...]:
        return FULL_STATE_NAMES if self.full_state else STATE_NAMES

    @property
    def n_trivial_multipliers(self) -> int:
        """The full state's map has rank 2: φ⁺ and φ̇⁺ are functions of θ⁻, θ̇⁻."""
        return 2 if self.full_state else 0

    def step(self, x0: np.ndarray, slope: float, *, stance: str = "outer",
             record: bool = False, disturbance: Disturbance | None = None) -> StepResult:
        """One step from the section state ``x0`` (``(θ, θ̇)``, or the full state with
        ``full_state``) on slope γ = ``slope`` [rad].

        The step runs in two phases: until the stance leg passes the slope normal (θ = 0),
        then until heel strike (φ − 2θ crosses zero upwards with θ < 0); the crossings of
        φ = 2θ near mid-stance are the ignored foot scuffing. With a floor offset
        (``disturbance``) a phase until the swing leg has passed the stance leg (φ = 0)
        comes before the strike on that floor; a push splits the phase it falls in.
        """
        x0 = np.asarray(x0, dtype=float)
        n = 4 if self.full_state else 2
        if x0.shape != (n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"simplest walker state must be {n} finite numbers "
                             f"({', '.join(self.state_names)}), got {x0!r}")
        d = active(disturbance)
        if d is not None and d.floor_ahead != 0.0 and not self.full_state:
            raise ValueError("a floor step leaves the simplest walker off its 2-state "
                             "section: use SimplestWalker(full_state=True)")
        gamma = float(slope)
        y0 = x0.copy() if self.full_state else section_to_full(x0)
        if d is not None:
            return self._step_disturbed(y0, gamma, d, record)
        rhs = lambda t, y: swing_rhs(y, gamma)  # noqa: E731
        fall_back, fall_forward, mid_stance = _fall_back, _fall_forward, _mid_stance

        def strike(t, y):
            return y[1] - 2.0 * y[0]
        strike.terminal = True
        strike.direction = 1

        ts, ys = [], []
        t0, y = 0.0, y0
        phases = [(strike, fall_back, fall_forward)]
        if y0[0] > 0.0:
            phases.insert(0, (mid_stance, fall_back, fall_forward))
        for events in phases:
            sol = solve_ivp(rhs, (t0, self.t_max), y, method="DOP853", rtol=self.rtol,
                            atol=self.atol, events=events, dense_output=record)
            if record:
                _sample(sol, ts, ys)
            failure = None
            if not np.all(np.isfinite(sol.y)):
                failure = (Outcome.NONFINITE, "integration produced non-finite values")
            elif sol.status != 1:
                failure = (Outcome.TIMEOUT, f"no heel strike before t = {self.t_max}")
            elif sol.t_events[1].size or sol.t_events[2].size:
                failure = (Outcome.FALL, "hip reached the ground (|theta| = pi/2)")
            if failure is not None:
                return StepResult(failure[0], None, float(sol.t[-1]), {"detail": failure[1]},
                                  _traj(ts, ys) if record else None)
            t0 = float(sol.t_events[0][0])
            y = sol.y_events[0][0]

        y_minus = y
        y_plus = heel_strike(y_minus)
        x_next = y_plus if self.full_state else np.array([y_plus[0], y_plus[2]])
        th_m = float(y_minus[0])
        metrics = {
            "step_length": 2.0 * abs(math.sin(th_m)),
            "theta_minus": th_m,
            "theta_dot_minus": float(y_minus[2]),
            "friction_ratio": _friction_ratio(y0, y_minus, gamma),
            "double_stance_time": 0.0,
        }
        return StepResult(Outcome.STEP, x_next, t0, metrics, _traj(ts, ys) if record else None)

    def _step_disturbed(self, y0: np.ndarray, gamma: float, d: Disturbance,
                        record: bool) -> StepResult:
        """:meth:`step` from the full state ``y0`` with a floor offset and/or a push."""
        rhs = lambda t, y: swing_rhs(y, gamma)  # noqa: E731
        floor = d.floor_ahead
        fall_back, fall_forward, mid_stance = _fall_back, _fall_forward, _mid_stance

        def legs_pass(t, y):        # the swing leg passes the stance leg
            return y[1]
        legs_pass.terminal = True
        legs_pass.direction = -1

        def strike(t, y):           # the swing foot comes down to the floor ahead
            return floor - (math.cos(y[0]) - math.cos(y[0] - y[1]))
        strike.terminal = True
        strike.direction = 1

        ts, ys = [], []
        t0, y = 0.0, y0.copy()
        phases = ([mid_stance] if y[0] > 0.0 else []) + [legs_pass, strike]
        push_pending = d.has_push
        pi = 0
        while pi < len(phases):
            event = phases[pi]
            if event is legs_pass and y[1] <= 0.0:
                pi += 1
                continue
            t_end = min(self.t_max, d.push_time) if push_pending else self.t_max
            if push_pending and t_end <= t0:
                y = push_response(y, gamma, d.push_impulse)
                push_pending = False
                continue
            sol = solve_ivp(rhs, (t0, t_end), y, method="DOP853", rtol=self.rtol,
                            atol=self.atol, events=(event, fall_back, fall_forward),
                            dense_output=record)
            if record:
                _sample(sol, ts, ys)
            failure = None
            if not np.all(np.isfinite(sol.y)):
                failure = (Outcome.NONFINITE, "integration produced non-finite values")
            elif sol.t_events[1].size or sol.t_events[2].size:
                failure = (Outcome.FALL, "hip reached the ground (|theta| = pi/2)")
            elif sol.status != 1 and not (push_pending and t_end < self.t_max):
                failure = (Outcome.TIMEOUT, f"no heel strike before t = {self.t_max}")
            if failure is not None:
                return StepResult(failure[0], None, float(sol.t[-1]), {"detail": failure[1]},
                                  _traj(ts, ys) if record else None)
            if sol.status != 1:         # reached the push time within this phase
                t0, y = float(sol.t[-1]), sol.y[:, -1].copy()
                y = push_response(y, gamma, d.push_impulse)
                push_pending = False
                continue
            t0 = float(sol.t_events[0][0])
            y = sol.y_events[0][0]
            pi += 1
        y_minus = y
        y_plus = impact(y_minus)
        x_next = y_plus if self.full_state else np.array([y_plus[0], y_plus[2]])
        th_m, ph_m = float(y_minus[0]), float(y_minus[1])
        metrics = {
            # the feet's distance along the slope at heel strike
            "step_length": abs(math.sin(th_m - ph_m) - math.sin(th_m)),
            "theta_minus": th_m,
            "theta_dot_minus": float(y_minus[2]),
            "friction_ratio": _friction_ratio(y0, y_minus, gamma),
            "double_stance_time": 0.0,
        }
        return StepResult(Outcome.STEP, x_next, t0, metrics, _traj(ts, ys) if record else None)

    def hip_velocity(self, traj: Trajectory) -> np.ndarray:
        return hip_velocity(traj.q, traj.qd)

    def leg_angles(self, traj: Trajectory) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Leg angles from the slope normal [rad] and rates: stance θ, swing θ − φ."""
        th, ph, thd, phd = traj.q[:, 0], traj.q[:, 1], traj.qd[:, 0], traj.qd[:, 1]
        return {"stance leg": (th, thd), "swing leg": (th - ph, thd - phd)}

    def default_guess(self, slope: float) -> np.ndarray:
        """Long-period gait guess: Garcia's γ = 0.009 point scaled by (γ/0.009)^(1/3)
        (on the section, as a full state with ``full_state``)."""
        s = (max(float(slope), 1e-6) / GARCIA_GAMMA) ** (1.0 / 3.0)
        x = np.array([GARCIA_LONG[0] * s, GARCIA_LONG[1] * s])
        return section_to_full(x) if self.full_state else x


def _friction_ratio(y_start: np.ndarray, y_end: np.ndarray, gamma: float) -> float:
    """Required |tangential/normal| ratio of the stance-foot force over a step.

    The massless stance leg carries only an axial force, N = cos(θ − γ) − θ̇² (unit hip
    mass, g = l = 1), so the ratio in slope axes is |tan θ|, largest at the step's ends
    (|θ| is largest there). Returns inf if the leg is in tension (the foot would lift).
    """
    r = 0.0
    for y in (y_start, y_end):
        th, thd = y[0], y[2]
        axial = math.cos(th - gamma) - thd * thd   # compression of the leg (m = g = l = 1)
        if axial <= 0:
            return math.inf
        r = max(r, abs(math.tan(th)))
    return r


def _sample(sol, ts: list, ys: list, n: int = 120) -> None:
    sample_dense(sol, ts, ys, n)


def _traj(ts: list, ys: list) -> Trajectory:
    return two_angle_trajectory(ts, ys, ("theta", "phi"))


__all__ = ["FULL_STATE_NAMES", "GARCIA_GAMMA", "GARCIA_LONG", "GARCIA_SHORT", "STATE_NAMES",
           "SimplestWalker", "heel_strike", "hip_velocity", "impact", "push_response",
           "section_to_full", "swing_rhs"]

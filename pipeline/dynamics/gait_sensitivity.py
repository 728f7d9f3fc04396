"""The gait sensitivity norm (Hobbelen and Wisse, "A disturbance rejection measure for limit
cycle walkers: the gait sensitivity norm", IEEE Trans. Robotics 23(6), 2007).

The disturbance is the floor height: a step down of d_k (model length units, positive
down) at the heel strike ending step k, so step k meets ``floor_ahead = −d_k`` and step
k + 1 ``floor_behind = +d_k`` (:mod:`pipeline.dynamics.disturbance`). The gait indicators
are the step time [s] and the step length [m] of each step (Hobbelen and Wisse's choice).
Linearised about the gait, step k (stance leg j = k mod the period) is

    δx_{k+1} = A_j δx_k − Ba_j d_k + Bb_j d_{k−1},
    δy_k     = C_j δx_k − Da_j d_k + Db_j d_{k−1},

with A = ∂x⁺/∂x, Ba, Bb = ∂x⁺/∂(floor_ahead, floor_behind), C, Da, Db the indicators'
derivatives, all by central differences of the step (:func:`linearise_step`; of its
*replay* for a model that records its steps, the kneed walker's fast engine, whose
differences are then exact for one discretisation). The norm is the 2-norm of the
indicators' response to a unit step down:

    GSN = ( Σ_k ‖δy_k‖² )^½   [indicator units per length unit]

summed until the response has decayed (:func:`linear_norm`). For unequal legs the
response depends on which leg the step down meets; the reported norm is the root mean
square over the period's legs (the H2 norm per step of the periodic system; for equal legs
it is Hobbelen and Wisse's). The same sum over the outputs of a simulated walk after a
small step down, divided by its size (:func:`simulated_norm`), checks it: the two agree
to O(size).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.dynamics.disturbance import Disturbance
from pipeline.dynamics.gait_disturb import (DisturbanceKind, Reference, disturbed_walk,
                                            kind_disturbances, step_outputs)
from pipeline.dynamics.gait_map import REPLAY_REL_STEP_CENTRAL, can_replay, stances
from pipeline.dynamics.outcomes import Outcome, StepModel

# central-difference steps: of the state (relative, as the stride map's Jacobian on a
# replayed map or a tightly integrated one), and of the floor height [model length units]
STATE_REL_STEP = REPLAY_REL_STEP_CENTRAL
FLOOR_STEP = 1e-6
# the response is summed until its state deviation is below this fraction of its largest
DECAY = 1e-12
MAX_RESPONSE_STEPS = 5000
# the size of the simulated check's step down [model length units]: about 1e-3 of the
# largest step down survived (kneed ~1 cm, simplest ~1e-3 leg lengths), where the O(size)
# nonlinear part is ~0.1 % and the integration's noise (rtol 1e-9 or 1e-11) negligible
SIMULATED_STEP = 1e-5
SIMULATED_STEP_DIMENSIONLESS = 1e-6


@dataclass
class StepLinearisation:
    """One step's linearisation at the gait (module docstring): A (n, n), Ba, Bb (n,),
    C (2, n), Da, Db (2,); ``leg`` the stance leg."""

    leg: str
    A: np.ndarray
    Ba: np.ndarray
    Bb: np.ndarray
    C: np.ndarray
    Da: np.ndarray
    Db: np.ndarray


def _step_function(model: StepModel, x: np.ndarray, slope: float, leg: str):
    """(x, floor_ahead, floor_behind) → (x⁺ (n,), indicators (2,)) or None, on the replayed
    step where the model records its steps, else on the step itself."""
    replay = None
    if can_replay(model):
        _res, replay = model.replayer(x, slope, stance=leg)

    def f(xp, fa, fb):
        d = Disturbance(floor_ahead=fa, floor_behind=fb)
        r = replay(xp, disturbance=d) if replay is not None else None
        if r is None:
            r = model.step(xp, slope, stance=leg, disturbance=d)
        if r.outcome is not Outcome.STEP:
            return None
        return np.asarray(r.x_next, dtype=float), step_outputs(r)
    return f


def linearise_step(model: StepModel, x: np.ndarray, slope: float, leg: str, *,
                   rel_step: float = STATE_REL_STEP, floor_step: float = FLOOR_STEP
                   ) -> StepLinearisation | None:
    """Central-difference linearisation of one step at section state ``x`` (n,) in the
    state and the two floor heights; None if a perturbed step fails."""
    x = np.asarray(x, dtype=float)
    f = _step_function(model, x, slope, leg)
    n = x.size
    ignored = set(getattr(model, "ignored_inputs", ()))
    A, C = np.zeros((n, n)), np.zeros((2, n))
    for j in range(n):
        if j in ignored:
            continue
        h = rel_step * max(1.0, abs(x[j]))
        e = np.zeros(n)
        e[j] = h
        p, m = f(x + e, 0.0, 0.0), f(x - e, 0.0, 0.0)
        if p is None or m is None:
            return None
        A[:, j] = (p[0] - m[0]) / (2 * h)
        C[:, j] = (p[1] - m[1]) / (2 * h)
    cols = []
    for fa, fb in ((floor_step, 0.0), (0.0, floor_step)):
        p, m = f(x, fa, fb), f(x, -fa, -fb)
        if p is None or m is None:
            return None
        cols.append(((p[0] - m[0]) / (2 * floor_step), (p[1] - m[1]) / (2 * floor_step)))
    (Ba, Da), (Bb, Db) = cols
    return StepLinearisation(leg, A, Ba, Bb, C, Da, Db)


def linearise_gait(model: StepModel, ref: Reference, **kw) -> list[StepLinearisation] | None:
    """The linearisations of the period's steps (outer leg first), None if one fails."""
    out = []
    for leg in stances(model):
        lin = linearise_step(model, ref.fixed_points[leg], ref.slope, leg, **kw)
        if lin is None:
            return None
        out.append(lin)
    return out


def linear_response(lins: list[StepLinearisation], start: int = 0) -> np.ndarray:
    """The indicators' response δy_k (K, 2) to a unit step down met at step ``start`` of
    the period, from the linearisation, until it has decayed (module docstring); an
    unstable gait's response is cut at :data:`MAX_RESPONSE_STEPS`."""
    p = len(lins)
    L0, L1 = lins[start % p], lins[(start + 1) % p]
    ys = [-L0.Da]
    dx = -L0.Ba
    ys.append(L1.C @ dx + L1.Db)
    dx = L1.A @ dx + L1.Bb
    peak = max(float(np.max(np.abs(dx))), 1e-300)
    k = 2
    while k < MAX_RESPONSE_STEPS:
        L = lins[(start + k) % p]
        ys.append(L.C @ dx)
        dx = L.A @ dx
        dev = float(np.max(np.abs(dx)))
        peak = max(peak, dev)
        k += 1
        if dev <= DECAY * peak and k % p == 0:
            break
    return np.array(ys)


def linear_norm(lins: list[StepLinearisation]) -> tuple[float, np.ndarray, list[float]]:
    """(GSN, per-indicator norms (2,), per-start norms): root mean square over the legs a
    step down can meet (module docstring); inf when the gait is not stable."""
    stride = np.eye(lins[0].A.shape[0])
    for L in lins:
        stride = L.A @ stride
    if np.max(np.abs(np.linalg.eigvals(stride))) >= 1.0:
        return math.inf, np.array([math.inf, math.inf]), [math.inf] * len(lins)
    per_start, per_output = [], np.zeros(2)
    for j in range(len(lins)):
        y = linear_response(lins, j)
        per_output += np.sum(y * y, axis=0)
        per_start.append(float(math.sqrt(np.sum(y * y))))
    per_output = np.sqrt(per_output / len(lins))
    return float(math.sqrt(np.mean(np.square(per_start)))), per_output, per_start


def simulated_response(model: StepModel, ref: Reference, size: float, leg: str = "outer",
                       n_steps: int = 200) -> np.ndarray | None:
    """The indicators' deviations (K, 2) from the gait's after a step down of ``size``
    met at a step with ``leg`` in stance, divided by ``size``: the finite-disturbance
    counterpart of :func:`linear_response`; None if the walk fails."""
    dist = kind_disturbances(DisturbanceKind.STEP_DOWN, size, ref, leg, 0.0)
    w = disturbed_walk(model, ref, dist, first_stance=leg, n_steps=n_steps,
                       return_tol=math.inf, early_exit=False)
    if w.outcome is not Outcome.WALKS:
        return None
    k0 = ("outer", "inner").index(leg)
    legs = [("outer", "inner")[(k0 + i) % 2] for i in range(len(w.outputs))]
    dev = np.array([y - ref.outputs[lg] for y, lg in zip(w.outputs, legs)])
    return dev / size


def simulated_norm(model: StepModel, ref: Reference, size: float, n_steps: int = 200
                   ) -> float | None:
    """GSN from simulated walks after a step down of ``size`` on each leg of the period
    (root mean square over the legs, as :func:`linear_norm`); None if a walk fails."""
    norms = []
    for leg in stances(model):
        y = simulated_response(model, ref, size, leg, n_steps)
        if y is None:
            return None
        norms.append(float(math.sqrt(np.sum(y * y))))
    return float(math.sqrt(np.mean(np.square(norms))))


@dataclass
class GaitSensitivity:
    """The gait sensitivity norm computed both ways (module docstring): ``norm`` from the
    linearisation, ``simulated`` from walks after a step down of ``simulated_size``;
    ``step_time_norm`` [s per length unit] and ``step_length_norm`` [length per length]
    its two indicators' parts; ``per_leg`` by the leg the step down meets;
    ``response`` (K, 2) the linear response to a step down met with the outer leg in
    stance; ``stride_eigenvalues`` of the product of the steps' A (the stride map's
    Jacobian)."""

    norm: float
    simulated: float | None
    simulated_size: float
    step_time_norm: float
    step_length_norm: float
    per_leg: dict
    response: np.ndarray = field(repr=False)
    stride_eigenvalues: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        def f(v):
            return None if v is None or not math.isfinite(v) else float(v)
        return {"gait_sensitivity_norm": f(self.norm),
                "gait_sensitivity_norm_simulated": f(self.simulated),
                "simulated_step_down": self.simulated_size,
                "step_time_norm": f(self.step_time_norm),
                "step_length_norm": f(self.step_length_norm),
                "per_leg": {k: f(v) for k, v in self.per_leg.items()}}


def gait_sensitivity(model: StepModel, ref: Reference, *, simulated_size: float | None = None
                     ) -> GaitSensitivity | None:
    """The gait sensitivity norm of the gait ``ref`` for floor-height disturbances, and its
    simulated check (``simulated_size``: default :data:`SIMULATED_STEP` [m] for a model in SI
    length unit, :data:`SIMULATED_STEP_DIMENSIONLESS` for the simplest walker); None when
    the linearisation fails."""
    lins = linearise_gait(model, ref)
    if lins is None:
        return None
    norm, per_output, per_start = linear_norm(lins)
    if simulated_size is None:
        simulated_size = (SIMULATED_STEP_DIMENSIONLESS if getattr(model, "length_unit", "m")
                          == "1" else SIMULATED_STEP)
    size = simulated_size
    sim = simulated_norm(model, ref, size) if math.isfinite(norm) else None
    stride = np.eye(lins[0].A.shape[0])
    for L in lins:
        stride = L.A @ stride
    resp = linear_response(lins, 0) if math.isfinite(norm) else np.zeros((0, 2))
    return GaitSensitivity(norm, sim, size, float(per_output[0]), float(per_output[1]),
                           dict(zip(stances(model), per_start)), resp,
                           np.linalg.eigvals(stride))


__all__ = ["FLOOR_STEP", "GaitSensitivity", "SIMULATED_STEP", "SIMULATED_STEP_DIMENSIONLESS", "StepLinearisation",
           "gait_sensitivity", "linear_norm", "linear_response", "linearise_gait",
           "linearise_step", "simulated_norm", "simulated_response"]

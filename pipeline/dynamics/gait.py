"""The gait layer, generic over ``StepModel``: Poincaré maps, fixed points, Floquet
multipliers, continuation in slope or a parameter, and forward walks.

Poincaré section: just after heel strike (the model's section state). The *stride map*
``P`` is one step for a model with equal legs (``model.symmetric``), otherwise two steps,
``stance="outer"`` then ``stance="inner"``; a period-one gait is a fixed point x* = P(x*).
Fixed points are found by damped Newton iterations on F(x) = P(x) − x with a
finite-difference Jacobian; the Floquet multipliers are the eigenvalues of the central
finite-difference Jacobian ∂P/∂x at x*. Models whose section state carries a constraint
(e.g. the compass gait's θ_ns + θ_s = −2φ) declare ``n_trivial_multipliers``: that many
eigenvalues are identically 0 and are set aside (the smallest in modulus) before judging
stability; they are still reported as ``trivial_eigenvalues``.

Times and lengths are in the model's units (s and m, or dimensionless for the simplest
walker: ``model.time_unit``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from pipeline.dynamics.outcomes import Outcome, StepModel, StepResult, Trajectory


class NewtonStop(str, enum.Enum):
    """Why Newton's iterations stopped."""

    CONVERGED = "converged"                # ‖F‖∞ ≤ tol
    STEP_FAILED = "step_failed"            # the map failed at the current iterate
    LINE_SEARCH = "line_search_failed"     # no damped step reduced ‖F‖
    SINGULAR = "singular_jacobian"         # DF not invertible
    MAX_ITERATIONS = "max_iterations"


# ---------------------------------------------------------------------------------------
# Maps


@dataclass
class MapResult:
    """One application of the stride map (or of its ``n``-fold iterate)."""

    outcome: Outcome
    x: np.ndarray | None                  # section state after the stride(s); None on failure
    steps: list[StepResult]

    @property
    def time(self) -> float:
        return float(sum(s.t_step for s in self.steps))


def stances(model: StepModel, n_strides: int = 1) -> list[str]:
    """Stance legs of the steps in ``n_strides`` strides: ['outer'] or ['outer', 'inner']."""
    per = ["outer"] if model.symmetric else ["outer", "inner"]
    return per * n_strides


def _chain(step: Callable, x: np.ndarray, legs: Sequence) -> tuple[MapResult, list]:
    """Steps ``step(x, leg) -> (StepResult, extra)`` one after another along ``legs`` from
    ``x`` (n,), each from the last one's ``x_next``, up to the first failure (a None
    result, a step it refuses, counts as NONFINITE): the :class:`MapResult` and the extras
    of the steps taken."""
    steps: list[StepResult] = []
    extras: list = []
    xc = np.asarray(x, dtype=float)
    for leg in legs:
        r, extra = step(xc, leg)
        if r is None:
            return MapResult(Outcome.NONFINITE, None, steps), extras
        steps.append(r)
        extras.append(extra)
        if r.outcome is not Outcome.STEP:
            return MapResult(r.outcome, None, steps), extras
        if r.x_next is None or not np.all(np.isfinite(r.x_next)):
            return MapResult(Outcome.NONFINITE, None, steps), extras
        xc = np.asarray(r.x_next, dtype=float)
    return MapResult(Outcome.STEP, xc, steps), extras


def stride_map(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
               record: bool = False) -> MapResult:
    """Apply the stride map ``n_strides`` times from section state ``x`` (n,)."""
    def step(xc, stance):
        return model.step(xc, slope, stance=stance, record=record), None

    return _chain(step, x, stances(model, n_strides))[0]


LocalMap = Callable[[np.ndarray], "MapResult | None"]

# Relative finite-difference steps on a replayed (smooth) stride map: forward differences
# balance truncation (|∂²P| up to ~1e3 on the kneed walker) against ~1e-14 rounding at
# ~1e-8 (error ~1e-5); central ones at ~1e-6 (error ~1e-7).
REPLAY_REL_STEP = 1e-8
REPLAY_REL_STEP_CENTRAL = 1e-6
# A replay stands in for the map within this distance (‖x − x_recorded‖∞) of the state
# it was recorded at; Newton records afresh beyond it. Its residual floor (~1e-14 on the
# kneed walker) is the stall tolerance of Newton on replays.
REPLAY_RADIUS = 1e-4
REPLAY_STALL_TOL = 1e-12


def _near(x: np.ndarray, origin: np.ndarray | None) -> bool:
    """``x`` is within :data:`REPLAY_RADIUS` (∞-norm) of a replay's recorded ``origin``."""
    return origin is not None and \
        float(np.max(np.abs(np.asarray(x) - origin))) <= REPLAY_RADIUS


def can_replay(model: StepModel) -> bool:
    """Whether ``model`` can replay its steps (``model.can_replay`` and a ``replayer``,
    e.g. the kneed walker's fast engine)."""
    return bool(getattr(model, "can_replay", False)) and callable(getattr(model, "replayer", None))


def local_stride_map(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1
                     ) -> tuple[MapResult, LocalMap | None]:
    """The stride map at ``x`` (n,) and a smooth stand-in for it near ``x``: the
    composition of the model's step replays (``model.replayer``, e.g.
    :meth:`pipeline.dynamics.kneed.KneedWalker.replayer`), which re-run each step with the
    decisions (step sizes, orders, …) the step from ``x`` took. None when the model
    cannot replay its steps or the map fails."""
    if not can_replay(model):
        return stride_map(model, x, slope, n_strides=n_strides), None

    def record(xc, stance):
        return model.replayer(xc, slope, stance=stance)

    res, fns = _chain(record, x, stances(model, n_strides))
    if res.x is None or any(f is None for f in fns):
        return res, None

    def replay(xc, f):
        return f(xc), None

    def local(xp: np.ndarray) -> MapResult | None:
        r = _chain(replay, xp, fns)[0]
        return None if r.x is None else r

    return res, local


def fd_rel_step(model: StepModel, default: float = 1e-6) -> float:
    """Relative finite-difference step for ``model``'s stride map: 1e4 × its declared
    ``map_noise`` (the level to which the map is smooth), within [1e-6, 1e-4]; ``default``
    for a model that declares none. The noise then costs a forward difference about 1e-4:
    smaller steps lose to it, larger ones to truncation (the kneed walker's max |λ|
    against the reference engine's central differences: off by 1.4e-3 at 1e-6, 1.8e-4 at
    1e-5, 1.5e-3 at 1e-4)."""
    noise = float(getattr(model, "map_noise", 0.0))
    if noise <= 0.0:
        return default
    return min(1e-4, max(1e-6, 1e4 * noise))


def _fd_scale(x: np.ndarray, rel: float) -> np.ndarray:
    return rel * np.maximum(1.0, np.abs(x))


def map_jacobian(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
                 rel_step: float | None = None, central: bool = True,
                 px: np.ndarray | None = None, replay: bool = True,
                 local: LocalMap | None = None) -> np.ndarray | None:
    """Finite-difference Jacobian ∂P/∂x, (n, n); None if the map fails at a perturbed state.

    With ``replay`` (default) and a model that can replay its steps, the differences are
    taken on the smooth replayed map (:func:`local_stride_map`; ``local``: one already
    made at ``x``, with ``px`` its value there), default relative step
    :data:`REPLAY_REL_STEP` (forward) or :data:`REPLAY_REL_STEP_CENTRAL`; otherwise on
    the map itself, default :func:`fd_rel_step` (a replay that fails near ``x`` falls
    back to that). ``central`` uses 2n evaluations (error O(h²)); otherwise n forward
    differences from ``px`` = P(x) (computed if not given). Columns of the components a
    model declares in ``ignored_inputs`` (section-state indices its step overrides) are
    0 without evaluations.
    """
    x = np.asarray(x, dtype=float)
    if replay and local is None and can_replay(model):
        r, local = local_stride_map(model, x, slope, n_strides=n_strides)
        if r.x is None:
            return None
        px = r.x
    if local is not None:
        rel = rel_step or (REPLAY_REL_STEP_CENTRAL if central else REPLAY_REL_STEP)

        def L(xp):
            r = local(xp)
            return None if r is None else r.x

        J = _fd_jacobian(L, x, rel, central, px, model)
        if J is not None:
            return J
        px = None if central else px

    def P(xp):
        return stride_map(model, xp, slope, n_strides=n_strides).x

    return _fd_jacobian(P, x, fd_rel_step(model) if rel_step is None else rel_step, central,
                        px, model)


def _fd_jacobian(P: LocalMap, x: np.ndarray, rel: float, central: bool,
                 px: np.ndarray | None, model: StepModel) -> np.ndarray | None:
    n = x.size
    h = _fd_scale(x, rel)
    J = np.empty((n, n))
    ignored = set(getattr(model, "ignored_inputs", ()))
    if not central and px is None:
        px = P(x)
        if px is None:
            return None
    for j in range(n):
        if j in ignored:
            J[:, j] = 0.0
            continue
        e = np.zeros(n)
        e[j] = h[j]
        xp = P(x + e)
        if xp is None:
            return None
        if central:
            xm = P(x - e)
            if xm is None:
                return None
            J[:, j] = (xp - xm) / (2.0 * h[j])
        else:
            J[:, j] = (xp - px) / h[j]
    return J


# ---------------------------------------------------------------------------------------
# Newton


@dataclass
class NewtonResult:
    x: np.ndarray
    stop: NewtonStop
    iterations: int
    residual: float                        # ‖P(x) − x‖∞ at the returned x
    step_outcome: Outcome | None = None    # the map's failure when stop is STEP_FAILED
    history: list[float] = field(default_factory=list)
    jacobian: np.ndarray | None = None     # last estimate of ∂Pⁿ/∂x (n, n), Broyden-updated
    local_map: LocalMap | None = field(default=None, repr=False, compare=False)
    local_origin: np.ndarray | None = field(default=None, repr=False, compare=False)
    value: MapResult | None = field(default=None, repr=False, compare=False)  # P at x

    def local_at(self, x: np.ndarray) -> LocalMap | None:
        """The replayed map Newton ended on, if it stands in for the map at ``x``."""
        return self.local_map if _near(x, self.local_origin) else None

    @property
    def converged(self) -> bool:
        return self.stop is NewtonStop.CONVERGED


NOISE_STALL_FACTOR = 10.0   # default stall_tol: this × the model's map_noise


def newton_fixed_point(model: StepModel, x0: np.ndarray, slope: float, *, n_strides: int = 1,
                       tol: float = 1e-10, max_iter: int = 40, rel_step: float | None = None,
                       max_halvings: int = 10, max_step: float = 0.5,
                       broyden: bool = True, J0: np.ndarray | None = None,
                       stall_tol: float | None = None, replay: bool = True) -> NewtonResult:
    """Damped Newton on F(x) = Pⁿ(x) − x from ``x0`` (n,).

    Each iteration solves DF·dx = −F, limits ‖dx‖∞ to ``max_step``, and halves dx (up to
    ``max_halvings`` times) until the map succeeds and ‖F‖∞ decreases. DF = J − I with a
    forward-difference J (:func:`map_jacobian`; relative step ``rel_step``, default its
    own); with ``broyden`` (default) J is computed once and then updated by
    Broyden's rank-one formula (one map evaluation per iteration instead of n + 1); it is
    recomputed by finite differences when two iterations in a row fail to halve ‖F‖∞ or
    the line search fails with it. ``J0`` (n, n): an estimate of ∂Pⁿ/∂x to start from
    (e.g. a neighbouring fixed point's multiplier Jacobian in a continuation) instead of
    finite differences; it is replaced by them as soon as it misleads.
    The returned ``jacobian`` is the last estimate of ∂Pⁿ/∂x (Broyden-updated).

    With ``replay`` (default) and a model that can replay its steps, P is evaluated by
    the replayed map (:func:`local_stride_map`) recorded at the latest state farther than
    :data:`REPLAY_RADIUS` from the previous recording (or where a replay fails): smooth,
    so Newton converges to ``tol`` without a noise floor (``stall_tol`` defaults to
    :data:`REPLAY_STALL_TOL`), and cheaper than the map. The result carries that map
    (``local_map``, recorded at ``local_origin``) for the multipliers.
    Without: ``stall_tol`` is the map's noise floor (an integrated map is smooth only to
    about its integration tolerance; default: 10 × the model's ``map_noise``, 0 if it
    declares none): once ‖F‖∞ ≤ ``stall_tol``, the line search halves at most twice
    and, if ‖F‖∞ still does not decrease, Newton stops CONVERGED there.
    Stops: CONVERGED when ‖F‖∞ ≤ ``tol``; STEP_FAILED if the map fails at ``x0``;
    SINGULAR; LINE_SEARCH; MAX_ITERATIONS.
    """
    replay = replay and can_replay(model)
    if stall_tol is None:
        stall_tol = REPLAY_STALL_TOL if replay else \
            NOISE_STALL_FACTOR * float(getattr(model, "map_noise", 0.0))
    if rel_step is None and not replay:
        rel_step = fd_rel_step(model, default=1e-7)
    local: list = [None, None]      # the replayed map and the state it was recorded at

    def evaluate(xt: np.ndarray) -> MapResult:
        if local[0] is not None and _near(xt, local[1]):
            rr = local[0](xt)
            if rr is not None:
                return rr
        if not replay:
            return stride_map(model, xt, slope, n_strides=n_strides)
        rr, loc = local_stride_map(model, xt, slope, n_strides=n_strides)
        if loc is not None:
            local[:] = [loc, xt.copy()]
        return rr

    x = np.asarray(x0, dtype=float).copy()
    r = evaluate(x)
    if r.x is None:
        return NewtonResult(x, NewtonStop.STEP_FAILED, 0, math.inf, r.outcome)
    F = r.x - x
    res = float(np.max(np.abs(F)))
    hist = [res]
    eye = np.eye(x.size)
    DF: np.ndarray | None = None if J0 is None else np.asarray(J0, dtype=float) - eye
    from_fd = False    # DF is a finite-difference Jacobian, possibly Broyden-updated
    slow = 0           # iterations in a row that did not halve ‖F‖∞

    def done(stop, it):
        jac = None if DF is None else DF + eye
        return NewtonResult(x, stop, it, res, history=hist, jacobian=jac,
                            local_map=local[0], local_origin=local[1], value=r)

    for it in range(1, max_iter + 1):
        if res <= tol:
            return done(NewtonStop.CONVERGED, it - 1)
        fresh = DF is None
        if fresh:
            kw = dict(n_strides=n_strides, central=False, px=r.x, replay=replay,
                      local=local[0] if _near(x, local[1]) else None)
            J = map_jacobian(model, x, slope, rel_step=rel_step, **kw)
            if J is None:
                J = map_jacobian(model, x, slope,
                                 rel_step=(rel_step or REPLAY_REL_STEP) * 1e-2, **kw)
            if J is None:
                return NewtonResult(x, NewtonStop.STEP_FAILED, it, res, None, hist)
            DF = J - eye
            from_fd, slow = True, 0
        try:
            dx = np.linalg.solve(DF, -F)
        except np.linalg.LinAlgError:
            dx = None
        if dx is None or not np.all(np.isfinite(dx)):
            if not fresh:
                DF = None
                continue
            return done(NewtonStop.SINGULAR, it)
        big = float(np.max(np.abs(dx)))
        if big > max_step:
            dx *= max_step / big
        noisy = res <= stall_tol
        for _ in range((min(max_halvings, 2) if noisy else max_halvings) + 1):
            xt = x + dx
            rt = evaluate(xt)
            if rt.x is not None:
                Ft = rt.x - xt
                rest = float(np.max(np.abs(Ft)))
                if rest < res:
                    break
            dx *= 0.5
        else:
            if noisy:
                return done(NewtonStop.CONVERGED, it)
            if not fresh:
                DF = None          # the secant model misled the search: start afresh
                continue
            return done(NewtonStop.LINE_SEARCH, it)
        if broyden:
            good = rest <= 0.5 * res
            slow = 0 if good else slow + 1
            DF = DF + np.outer(Ft - F - DF @ dx, dx) / float(dx @ dx)
            # a slow iteration: the estimate is poor; from a given J0 drop it at once, from
            # finite differences after a second one in a row
            if slow and (not from_fd or slow >= 2):
                DF = None
        else:
            DF = None
        x, r, F, res = xt, rt, Ft, rest
        hist.append(res)
    return done(NewtonStop.CONVERGED if res <= max(tol, stall_tol) else
                NewtonStop.MAX_ITERATIONS, max_iter)


# ---------------------------------------------------------------------------------------
# Gaits


@dataclass
class Gait:
    """A gait search result at one slope (see the module docstring for units).

    ``state`` is the section state just after heel strike with the outer leg in stance;
    for PERIOD_TWO, ``state`` and ``state2`` are the two distinct section states.
    ``eigenvalues`` are the Floquet multipliers of the (period-one or period-two) stride
    map without the trivial ones; ``stable`` is max |λ| < 1.
    """

    outcome: Outcome
    slope: float
    state_names: tuple[str, ...]
    state: np.ndarray | None = None
    state2: np.ndarray | None = None
    step_period: float | None = None       # mean step duration
    stride_period: float | None = None     # duration of one stride map
    step_length: float | None = None       # mean step length
    speed: float | None = None             # mean speed along the slope
    eigenvalues: np.ndarray | None = None
    trivial_eigenvalues: np.ndarray | None = None
    max_abs_eigenvalue: float | None = None
    stable: bool = False
    metrics: dict = field(default_factory=dict)   # min_clearance, peak_knee_torque, ...
    steps: list[StepResult] = field(default_factory=list)
    newton: NewtonResult | None = None
    reason: str = ""
    jacobian: np.ndarray | None = None     # ∂P/∂x (n, n) the multipliers came from

    @property
    def walks(self) -> bool:
        return self.outcome.walks

    @property
    def fixed_point(self) -> dict[str, float] | None:
        if self.state is None:
            return None
        return {n: float(v) for n, v in zip(self.state_names, self.state)}

    def to_dict(self) -> dict:
        """JSON-ready summary (numbers are floats, eigenvalues as [re, im] pairs)."""
        def f(v):
            return None if v is None or not math.isfinite(v) else float(v)
        d = {
            "outcome": self.outcome.value,
            "slope_rad": float(self.slope),
            "slope_deg": math.degrees(self.slope),
            "fixed_point": self.fixed_point,
            "step_period": f(self.step_period),
            "stride_period": f(self.stride_period),
            "step_length": f(self.step_length),
            "speed": f(self.speed),
            "eigenvalues": None if self.eigenvalues is None else
            [[float(z.real), float(z.imag)] for z in self.eigenvalues],
            "trivial_eigenvalues": None if self.trivial_eigenvalues is None else
            [[float(z.real), float(z.imag)] for z in self.trivial_eigenvalues],
            "max_abs_eigenvalue": f(self.max_abs_eigenvalue),
            "stable": bool(self.stable),
            "reason": self.reason,
        }
        if self.state2 is not None:
            d["fixed_point_2"] = {n: float(v) for n, v in zip(self.state_names, self.state2)}
        for k, v in self.metrics.items():
            if isinstance(v, (int, float)):
                d[k] = f(float(v))
        if self.newton is not None:
            d["newton"] = {"stop": self.newton.stop.value, "iterations": self.newton.iterations,
                           "residual": f(self.newton.residual)}
        return d


def floquet(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
            rel_step: float | None = None, central: bool = True,
            px: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(nontrivial, trivial) eigenvalues of ∂Pⁿ/∂x at ``x``; None if the Jacobian fails.

    The ``model.n_trivial_multipliers`` eigenvalues of smallest modulus are the trivial
    ones (section constraints). Nontrivial ones are sorted by decreasing modulus.
    ``central``/``px`` as :func:`map_jacobian` (forward differences: half the map
    evaluations, error O(rel_step) instead of O(rel_step²)).
    """
    r = floquet_jacobian(model, x, slope, n_strides=n_strides, rel_step=rel_step,
                         central=central, px=px)
    return None if r is None else r[:2]


def floquet_jacobian(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
                     rel_step: float | None = None, central: bool = True,
                     px: np.ndarray | None = None, local: LocalMap | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`floquet` and the Jacobian ∂Pⁿ/∂x (n, n) it came from (``local``: see
    :func:`map_jacobian`)."""
    J = map_jacobian(model, x, slope, n_strides=n_strides, rel_step=rel_step, central=central,
                     px=px, local=local)
    if J is None:
        return None
    lam = np.linalg.eigvals(J)
    order = np.argsort(np.abs(lam))
    k = int(getattr(model, "n_trivial_multipliers", 0))
    trivial, rest = lam[order[:k]], lam[order[k:]]
    rest = rest[np.argsort(-np.abs(rest), kind="stable")]
    return rest, trivial, J


_METRIC_MAX = ("peak_knee_torque", "friction_ratio")
_METRIC_MIN = ("min_clearance", "min_normal_force")
_METRIC_MEAN = ("double_stance_time",)


def summarize_steps(steps: Sequence[StepResult]) -> dict:
    """Gait-level metrics from the steps of one cycle: worst case of the maxima/minima,
    mean of double-stance time. Only the metrics the model provides appear."""
    out: dict = {}
    for k in _METRIC_MAX:
        vals = [s.metrics[k] for s in steps if k in s.metrics]
        if vals:
            out[k] = max(vals)
    for k in _METRIC_MIN:
        vals = [s.metrics[k] for s in steps if k in s.metrics]
        if vals:
            out[k] = min(vals)
    for k in _METRIC_MEAN:
        vals = [s.metrics[k] for s in steps if k in s.metrics]
        if vals:
            out[k] = float(np.mean(vals))
    return out


def gait_at(model: StepModel, x: np.ndarray, slope: float, n_strides: int,
            outcome: Outcome, newton: NewtonResult, rel_step: float | None = None,
            central: bool = True) -> Gait:
    """The :class:`Gait` at a converged fixed point ``x`` of the ``n_strides`` stride map:
    multipliers (central, or with ``central`` False forward, differences of relative step
    ``rel_step``, default :func:`fd_rel_step`; their Jacobian is kept as
    ``Gait.jacobian``), step metrics."""
    names = tuple(model.state_names)
    local = None if newton is None else newton.local_at(x)
    r = None
    if local is not None:
        same = newton.value is not None and np.array_equal(newton.x, x)
        r = newton.value if same else local(x)
    if r is None or r.x is None:
        r, local = local_stride_map(model, x, slope, n_strides=n_strides)
    if r.x is None:   # cannot happen for a converged point, but never trust it silently
        return Gait(r.outcome, slope, names, state=x, newton=newton,
                    reason="the map failed at the converged point")
    lengths = [s.metrics.get("step_length") for s in r.steps]
    total_len = sum(lengths) if all(v is not None for v in lengths) else None
    min_len = getattr(model, "min_step_length", 0.0)
    if r.time <= 0.0 or (total_len is not None and total_len / len(r.steps) < min_len):
        # e.g. the simplest walker on a level slope: the residual of the trivial standing
        # solution is below any absolute tolerance; that is no gait
        return Gait(Outcome.NO_FIXED_POINT, slope, names, newton=newton,
                    reason=f"degenerate fixed point (step length below {min_len:g} "
                           f"{getattr(model, 'length_unit', 'm')} or zero step time)")
    fl = floquet_jacobian(model, x, slope, n_strides=n_strides, rel_step=rel_step,
                          central=central, px=r.x, local=local)
    g = Gait(outcome, slope, names, state=x.copy(), newton=newton, steps=r.steps)
    g.step_period = r.time / len(r.steps)
    g.stride_period = r.time / n_strides
    if total_len is not None:
        g.step_length = total_len / len(r.steps)
        g.speed = total_len / r.time
    if fl is None:
        g.reason = "Jacobian evaluation failed near the fixed point"
    else:
        g.eigenvalues, g.trivial_eigenvalues, g.jacobian = fl
        g.max_abs_eigenvalue = float(np.max(np.abs(g.eigenvalues))) if g.eigenvalues.size else 0.0
        g.stable = g.max_abs_eigenvalue < 1.0
    g.metrics = summarize_steps(r.steps)
    if n_strides == 2:
        g.state2 = r.steps[len(r.steps) // 2 - 1].x_next.copy()
    return g


def find_gait(model: StepModel, slope: float, x0: np.ndarray | None = None, *,
              tol: float = 1e-10, max_iter: int = 40, rel_step: float | None = None,
              jac_rel_step: float | None = None, settle_steps: int = 30,
              try_period_two: bool = True, central: bool = True) -> Gait:
    """Period-one gait near ``x0`` (default ``model.default_guess(slope)``).

    1. Newton from ``x0``. 2. If that fails, walk ``settle_steps`` strides forward from
    ``x0`` (the thesis's way: simulate from an initial state, e.g. Table 3-1) and polish
    the state reached with Newton. 3. If period one still fails, and the walk survived,
    look for a period-two gait (a fixed point of P² whose two states differ).
    The returned outcome is CONVERGED, PERIOD_TWO, the step failure of the walk from
    ``x0``, or NO_FIXED_POINT (``reason`` says why). ``central``: multipliers from central
    (default) or forward differences (:func:`gait_at`). ``rel_step`` (Newton's
    finite-difference Jacobian) and ``jac_rel_step`` (the multipliers'): default
    :func:`fd_rel_step`.
    """
    names = tuple(model.state_names)
    if x0 is None:
        guess = getattr(model, "default_guess", None)
        if guess is None:
            raise ValueError("no initial state given and the model has no default_guess")
        x0 = guess(slope)
    x0 = np.asarray(x0, dtype=float)
    kw = dict(tol=tol, max_iter=max_iter, rel_step=rel_step)
    nr = newton_fixed_point(model, x0, slope, **kw)
    if nr.converged:
        return gait_at(model, nr.x, slope, 1, Outcome.CONVERGED, nr, jac_rel_step,
                       central)
    first = nr
    # 2. settle by walking, then polish
    w = walks(model, x0, slope, settle_steps * len(stances(model)), record=False)
    if not w.survived:
        return Gait(w.outcome, slope, names, state=None, newton=first,
                    steps=w.steps[-1:],
                    reason=f"Newton from the guess: {first.stop.value}; walking from it: "
                           f"{w.outcome.value} at step {len(w.steps)}")
    xs = w.states[-1] if model.symmetric else w.states[-1 - (len(w.states) - 1) % 2]
    nr = newton_fixed_point(model, xs, slope, **kw)
    if nr.converged:
        return gait_at(model, nr.x, slope, 1, Outcome.CONVERGED, nr, jac_rel_step,
                       central)
    if try_period_two:
        g2 = find_period_two(model, slope, xs, tol=tol, max_iter=max_iter, rel_step=rel_step,
                             jac_rel_step=jac_rel_step)
        if g2.outcome is Outcome.PERIOD_TWO:
            return g2
    return Gait(Outcome.NO_FIXED_POINT, slope, names, newton=nr,
                reason=f"Newton from the guess: {first.stop.value} (|F| {first.residual:.3g}); "
                       f"after walking {len(w.steps)} steps: {nr.stop.value} "
                       f"(|F| {nr.residual:.3g})")


def find_period_two(model: StepModel, slope: float, x0: np.ndarray, *, tol: float = 1e-10,
                    max_iter: int = 40, rel_step: float | None = None,
                    jac_rel_step: float | None = None,
                    min_separation: float = 1e-6) -> Gait:
    """Period-two gait: a fixed point of the twice-applied stride map near ``x0`` whose two
    section states differ by more than ``min_separation`` (∞-norm). Outcome PERIOD_TWO, or
    NO_FIXED_POINT (a fixed point of P² that is one of P, or no convergence)."""
    names = tuple(model.state_names)
    nr = newton_fixed_point(model, x0, slope, n_strides=2, tol=tol, max_iter=max_iter,
                            rel_step=rel_step)
    if not nr.converged:
        return Gait(Outcome.NO_FIXED_POINT, slope, names, newton=nr,
                    reason=f"period-two Newton: {nr.stop.value} (|F| {nr.residual:.3g})")
    r1 = stride_map(model, nr.x, slope)
    if r1.x is None or float(np.max(np.abs(r1.x - nr.x))) <= min_separation:
        return Gait(Outcome.NO_FIXED_POINT, slope, names, state=nr.x, newton=nr,
                    reason="the period-two iteration converged to a period-one gait")
    return gait_at(model, nr.x, slope, 2, Outcome.PERIOD_TWO, nr, jac_rel_step)


# ---------------------------------------------------------------------------------------
# Continuation


@dataclass
class Continuation:
    """Gaits along a list of parameter values (``values[i]`` ↔ ``gaits[i]``, None = not reached)."""

    values: list[float]
    gaits: list[Gait | None]

    def walking(self) -> list[float]:
        return [v for v, g in zip(self.values, self.gaits) if g is not None and g.walks]

    def stable(self) -> list[float]:
        return [v for v, g in zip(self.values, self.gaits)
                if g is not None and g.walks and g.stable]


def continuation(solve: Callable[[float, np.ndarray], Gait], values: Sequence[float],
                 x0: np.ndarray, *, max_halvings: int = 3, progress: bool = False,
                 desc: str = "continuation") -> Continuation:
    """Natural-parameter continuation: ``solve(value, guess)`` at each value in order.

    The guess is extrapolated from the last converged states: the cubic through the last
    four (lower orders through fewer; after the first, the state itself; on a column of
    the kneed maps a cubic starts Newton 10× closer than a quadratic, a quartic further
    away). On failure the interval from the last converged value is bisected,
    recursively up to ``max_halvings`` levels (intermediate solutions are not reported);
    if it still fails, the branch has ended: that value gets the failed Gait and the
    remaining ones None. Only period-one gaits (CONVERGED) continue a branch; the first
    value must converge from ``x0`` or the continuation stops there.
    """
    vals = [float(v) for v in values]
    gaits: list[Gait | None] = [None] * len(vals)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(vals), desc=desc, unit="pt", leave=False)
    x_start = np.asarray(x0, dtype=float)
    hist: list[tuple[float, np.ndarray]] = []   # the last four converged (value, state)

    def predict(v: float) -> np.ndarray:
        """Lagrange extrapolation through the last (up to) four converged states."""
        if not hist:
            return x_start
        if len(hist) == 1:
            return hist[0][1]
        out = np.zeros_like(x_start)
        for i, (vi, xi) in enumerate(hist):
            w = 1.0
            for j, (vj, _) in enumerate(hist):
                if j != i:
                    w *= (v - vj) / (vi - vj)
            out += w * xi
        return out

    def accept(v: float, g: Gait) -> None:
        hist.append((v, np.asarray(g.state, dtype=float)))
        del hist[:-4]

    def reach(target: float, depth: int) -> Gait:
        g = solve(target, predict(target))
        if g.outcome is Outcome.CONVERGED:
            accept(target, g)
            return g
        if depth >= max_halvings or not hist:
            return g
        gm = reach(0.5 * (hist[-1][0] + target), depth + 1)
        if gm.outcome is not Outcome.CONVERGED:
            return g
        return reach(target, depth + 1)

    try:
        for i, v in enumerate(vals):
            g = reach(v, 0)
            gaits[i] = g
            if bar is not None:
                bar.update(1)
            if g.outcome is not Outcome.CONVERGED:
                break
    finally:
        if bar is not None:
            bar.close()
    return Continuation(vals, gaits)


def continue_in_slope(model: StepModel, slopes: Sequence[float], x0: np.ndarray, *,
                      progress: bool = False, settle_steps: int = 0, **kw) -> Continuation:
    """Continuation of a gait of ``model`` along ``slopes`` [rad] from the guess ``x0``.

    With ``settle_steps`` > 0, a value where Newton fails from the prediction is retried by
    walking that many strides from it and polishing (for maps that are non-smooth near the
    fixed point, e.g. a double-stance phase switching on and off)."""
    def solve(s: float, guess: np.ndarray) -> Gait:
        return find_gait(model, s, guess, settle_steps=settle_steps, try_period_two=False)
    return continuation(solve, slopes, x0, progress=progress, desc="slope", **kw)


def continue_in_parameter(model_factory: Callable[[float], StepModel], values: Sequence[float],
                          slope: float, x0: np.ndarray, *, progress: bool = False,
                          **kw) -> Continuation:
    """Continuation along a parameter: ``model_factory(value)`` builds the model at each value."""
    def solve(v: float, guess: np.ndarray) -> Gait:
        return find_gait(model_factory(v), slope, guess, settle_steps=0, try_period_two=False)
    return continuation(solve, values, x0, progress=progress, desc="parameter", **kw)


@dataclass
class SlopeRange:
    """Where a walker walks along a list of slopes (continuation both ways from a seed)."""

    slopes: list[float]
    gaits: list[Gait | None]
    seed_index: int | None

    def walking(self) -> list[float]:
        return [s for s, g in zip(self.slopes, self.gaits) if g is not None and g.walks]

    def stable(self) -> list[float]:
        return [s for s, g in zip(self.slopes, self.gaits)
                if g is not None and g.walks and g.stable]

    def interval(self, stable_only: bool = True) -> tuple[float, float] | None:
        """(min, max) slope of the contiguous run containing the seed; None if no seed."""
        if self.seed_index is None:
            return None
        ok = [g is not None and g.walks and (g.stable or not stable_only) for g in self.gaits]
        i = self.seed_index
        if not ok[i]:
            return None
        lo = hi = i
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < len(ok) - 1 and ok[hi + 1]:
            hi += 1
        a, b = self.slopes[lo], self.slopes[hi]
        return (min(a, b), max(a, b))


def find_slope_range(model_factory: Callable[[], StepModel] | StepModel, slopes: Sequence[float],
                     x0: np.ndarray | None = None, *, seed_order: Sequence[int] | None = None,
                     progress: bool = False, settle_steps: int = 0) -> SlopeRange:
    """Range of ``slopes`` (sorted list, rad) on which the walker has a period-one gait.

    A seed gait is searched with ``find_gait`` (guess ``x0`` or the model's default) at the
    slopes in ``seed_order`` (default: from the middle outwards) until one converges; the
    branch is then continued to both ends of the list (``settle_steps``: see
    ``continue_in_slope``).
    """
    model = model_factory() if callable(model_factory) and not hasattr(model_factory, "step") \
        else model_factory
    sl = [float(s) for s in slopes]
    n = len(sl)
    if seed_order is None:
        mid = n // 2
        seed_order = sorted(range(n), key=lambda i: (abs(i - mid), i))
    gaits: list[Gait | None] = [None] * n
    seed = None
    for i in seed_order:
        g = find_gait(model, sl[i], x0)
        if g.outcome is Outcome.CONVERGED:
            seed, gaits[i] = i, g
            break
    if seed is None:
        return SlopeRange(sl, gaits, None)
    up = continue_in_slope(model, sl[seed:], gaits[seed].state, progress=progress,
                           settle_steps=settle_steps)
    down = continue_in_slope(model, sl[seed::-1], gaits[seed].state, progress=progress,
                             settle_steps=settle_steps)
    for k, g in enumerate(up.gaits):
        gaits[seed + k] = g
    for k, g in enumerate(down.gaits):
        if k:
            gaits[seed - k] = g
    return SlopeRange(sl, gaits, seed)


# ---------------------------------------------------------------------------------------
# Forward walks


@dataclass
class Walk:
    """A forward walk: per-step results, section states (``states[0]`` = start), absolute
    step start times, and (if recorded) per-step trajectories with absolute times."""

    slope: float
    outcome: Outcome                       # STEP if all steps succeeded, else the failure
    steps: list[StepResult]
    states: list[np.ndarray]
    start_times: list[float]
    stance: list[str]
    trajectories: list[Trajectory] = field(default_factory=list)
    converged_at: int | None = None        # steps walked when it stopped early (``walks``)

    @property
    def survived(self) -> bool:
        return self.outcome is Outcome.STEP

    @property
    def n_steps(self) -> int:
        """Completed steps."""
        return sum(1 for s in self.steps if s.outcome is Outcome.STEP)

    def to_dict(self, state_names: Sequence[str]) -> dict:
        out = []
        for i, s in enumerate(self.steps):
            d = {"index": i, "stance": self.stance[i], "outcome": s.outcome.value,
                 "t_start": self.start_times[i], "t_step": float(s.t_step),
                 "state_before": {n: float(v) for n, v in zip(state_names, self.states[i])}}
            if s.x_next is not None:
                d["state_after"] = {n: float(v) for n, v in zip(state_names, s.x_next)}
            for k, v in s.metrics.items():
                if isinstance(v, (int, float)) and math.isfinite(v):
                    d[k] = float(v)
                elif isinstance(v, str):
                    d[k] = v
            out.append(d)
        return {"slope_rad": self.slope, "outcome": self.outcome.value,
                "completed_steps": self.n_steps, "steps": out}


def walks(model: StepModel, x0: np.ndarray, slope: float, n: int, *, record: bool = True,
          first_stance: str = "outer", fixed_point: np.ndarray | None = None,
          converged_tol: float = 1e-9) -> Walk:
    """Walk ``n`` steps from section state ``x0`` (stance legs alternate from ``first_stance``);
    stops at the first failed step.

    Early exit (``fixed_point`` (n,) given, a fixed point of the stride map with
    ``first_stance`` in stance): the walk stops, survived, after a whole number of strides
    once the state is within ``converged_tol`` (∞-norm) of ``fixed_point`` and closer to it
    than one stride before (contracting); ``converged_at`` is then the steps walked.
    """
    if n < 0:
        raise ValueError(f"number of steps must be >= 0, got {n}")
    per = len(stances(model))
    xf = None if fixed_point is None else np.asarray(fixed_point, dtype=float)
    last_dev = math.inf
    legs = ("outer", "inner")
    k = legs.index(first_stance)
    x = np.asarray(x0, dtype=float).copy()
    w = Walk(slope, Outcome.STEP, [], [x.copy()], [], [])
    t = 0.0
    for i in range(n):
        stance = legs[(k + i) % 2]
        r = model.step(x, slope, stance=stance, record=record)
        w.steps.append(r)
        w.start_times.append(t)
        w.stance.append(stance)
        if record and r.trajectory is not None:
            tr = r.trajectory
            w.trajectories.append(Trajectory(tr.t + t, tr.q, tr.qd, tr.names))
        if r.outcome is not Outcome.STEP:
            w.outcome = r.outcome
            break
        t += float(r.t_step)
        x = np.asarray(r.x_next, dtype=float).copy()
        w.states.append(x.copy())
        if xf is not None and (i + 1) % per == 0:
            dev = float(np.max(np.abs(x - xf)))
            if dev <= converged_tol and dev < last_dev:
                w.converged_at = i + 1
                break
            last_dev = dev
    return w


walk = walks

__all__ = ["Continuation", "Gait", "Outcome", "LocalMap", "MapResult", "NewtonResult",
           "NewtonStop", "REPLAY_RADIUS", "REPLAY_REL_STEP", "REPLAY_REL_STEP_CENTRAL",
           "REPLAY_STALL_TOL", "SlopeRange", "Walk", "can_replay", "continuation",
           "continue_in_parameter", "continue_in_slope", "fd_rel_step", "find_gait",
           "find_period_two", "find_slope_range", "floquet", "floquet_jacobian",
           "local_stride_map", "map_jacobian", "newton_fixed_point", "stances",
           "stride_map", "summarize_steps", "walk", "walks"]

"""The walking envelope: parameter margins and the design gate behind ``pdw check``.

Margin of a parameter: at the required inclines (``bom/targets.yaml``
``walk_incline_deg``), the distance from the design value to the nearest parameter value
where the walker does not walk (a stable, confirmed period-one gait, :mod:`pipeline.stability.maps`)
at one of those inclines, in the parameter's units and as a share of its Table 3-2 range
width. Below and above the design are searched; when no failing value is found within half
the range width the distance to the end of the search is a lower bound (``found`` False).

Two sources: a cached map (:func:`margin_from_mask` on the map's columns), or a search by
:func:`bisect_margin` (outwards in doubling steps from the required margin, then bisection
of the first bracket to ``tol``). The search can miss a failing pocket narrower than its
steps; the map cannot miss a pocket wider than its step.

The gate (:func:`check_design`) gives a :class:`CheckReport`: one :class:`Criterion` per
row, each belonging to a :class:`Gate` (walking envelope, stress, or the efficiency figures
reported only), and a :class:`Verdict` per gate. Its criterion names are written here once;
``pdw check`` prints the report and the design report renders the same one.
:func:`stored_maps` says which stored map of each swept parameter is fresh, stale or missing.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import time
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from pipeline.core.executors import InlineExecutor
from pipeline.design.ranges import range_violations
from pipeline.model import LEG_NAMES, PlanarLeg, PlanarWalker
from pipeline.stability.maps import (LOWER_BOUND, MAP_PARAMETERS, KneedSpec, MapCache, MapOptions,
                                     MapResult, SeedJob, classify_slopes, fixed_point,
                                     incline_slopes, jacobian_of, map_key, requests_from_targets,
                                     run_seed, seed_order)
from pipeline.stability.sweep import walking_range


# ======================================================================= margins
@dataclass(frozen=True)
class Margin:
    """Distances [parameter unit] from the design value to the nearest failing value below
    and above (``*_found`` False: no failure within the search, the distance is a lower
    bound); ``limit`` the required margin; ``reason`` what fails at the nearest one.
    ``below_at_bound``: the search below ended at the parameter's physical lower bound
    (e.g. I_H ≥ 0) without a failure: that side cannot fail and does not limit the margin.
    """

    parameter: str
    unit: str
    design: float
    width: float
    below: float
    above: float
    below_found: bool
    above_found: bool
    limit: float
    source: str
    reason: str = ""
    below_at_bound: bool = False

    @property
    def _below_counts(self) -> bool:
        return self.below_found or not self.below_at_bound

    @property
    def margin(self) -> float:
        return min(self.below, self.above) if self._below_counts else self.above

    @property
    def margin_found(self) -> bool:
        """The margin is the distance to a failing value (not a lower bound)."""
        if self._below_counts and self.below <= self.above:
            return self.below_found
        return self.above_found

    @property
    def share(self) -> float:
        return self.margin / self.width if self.width > 0 else math.nan

    @property
    def passed(self) -> bool:
        return self.margin >= self.limit * (1 - 1e-9)

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "unit": self.unit, "design": self.design,
                "width": self.width, "below": self.below, "above": self.above,
                "below_found": self.below_found, "above_found": self.above_found,
                "margin": self.margin, "share_of_range": self.share, "limit": self.limit,
                "limit_share": self.limit / self.width if self.width > 0 else None,
                "passed": self.passed, "source": self.source, "reason": self.reason,
                "below_at_bound": self.below_at_bound}


def required_columns_ok(mask: np.ndarray, slopes: Sequence[float],
                        interval: tuple[float, float]) -> np.ndarray:
    """(n_param,) bool: the column walks at every slope of ``slopes`` inside ``interval``
    [rad] (both ends included). ``mask`` (n_param, n_slope) bool."""
    s = np.asarray(slopes, dtype=float)
    lo, hi = min(interval), max(interval)
    sel = (s >= lo - 1e-12) & (s <= hi + 1e-12)
    if not sel.any():
        raise ValueError("no map incline lies inside the required interval")
    return np.all(np.asarray(mask, dtype=bool)[:, sel], axis=1)


def margin_from_mask(name: str, unit: str, values: Sequence[float], ok: Sequence[bool],
                     design: float, width: float, limit: float, source: str = "map",
                     reasons: Sequence[str] | None = None,
                     below_bounded: bool = False) -> Margin:
    """Margin from per-value pass flags ``ok`` (n,) on the sorted grid ``values`` (n,).

    The design value's own column (the nearest grid value) must pass, else the margin is 0.
    ``below_bounded``: the grid starts at the parameter's physical lower bound (then a
    lower side without failures does not limit the margin, see :class:`Margin`).
    """
    v = np.asarray(values, dtype=float)
    ok = np.asarray(ok, dtype=bool)
    if v.shape != ok.shape or v.ndim != 1 or v.size == 0:
        raise ValueError("values and ok must be 1-D arrays of the same length")
    d = int(np.argmin(np.abs(v - design)))
    why = lambda i: "" if reasons is None else reasons[i]  # noqa: E731
    if not ok[d]:
        return Margin(name, unit, design, width, 0.0, 0.0, True, True, limit, source,
                      f"the design value does not walk: {why(d)}".rstrip(": "))
    below = [i for i in range(d) if not ok[i]]
    above = [i for i in range(d + 1, v.size) if not ok[i]]
    ib = max(below) if below else None
    ia = min(above) if above else None
    b = design - v[ib] if ib is not None else design - v[0]
    a = v[ia] - design if ia is not None else v[-1] - design
    near = [(b, ib), (a, ia)]
    near = [x for x in near if x[1] is not None]
    reason = ""
    if near:
        dist, i = min(near)
        reason = f"{name} = {v[i]:.6g} {unit}: {why(i)}".rstrip(": ")
    return Margin(name, unit, design, width, float(max(b, 0.0)), float(max(a, 0.0)),
                  ib is not None, ia is not None, limit, source, reason,
                  below_bounded and ib is None)


def margin_from_map(result: MapResult, interval: tuple[float, float], limit: float) -> Margin:
    """Margin from a computed map's columns at the required ``interval`` [rad]."""
    mask = result.walk_mask()
    ok = required_columns_ok(mask, result.slopes, interval)
    s = np.asarray(result.slopes)
    sel = np.where((s >= min(interval) - 1e-12) & (s <= max(interval) + 1e-12))[0]
    reasons = []
    for i, col in enumerate(result.cells):
        bad = [j for j in sel if not col[j].walks]
        reasons.append("" if not bad else
                       f"{col[bad[0]].label.value} at {math.degrees(s[bad[0]]):.3g} deg")
    a = result.axis
    # the axis was cut or shifted at the physical lower bound (parameter_axis)
    bounded = a.design - a.values[0] < 0.5 * a.width - 0.5 * a.step
    return margin_from_mask(a.name, a.unit, a.values, ok, a.design, a.width, limit, "map",
                            reasons, bounded)


@dataclass(frozen=True)
class ProbeResult:
    ok: bool
    reason: str = ""


def bisect_margin(probe: Callable[[float], ProbeResult], design: float, direction: int,
                  start: float, max_distance: float, tol: float,
                  guess: float | None = None) -> tuple[float, bool, str]:
    """Distance from ``design`` along ``direction`` (±1) to the first failing value.

    Probes at ``start``, 2·``start``, 4·``start``, … (the last one at ``max_distance``);
    the first failing probe brackets the boundary with the last passing one, which is then
    bisected to ``tol``. Returns (distance to the nearest failing value found, found,
    reason); with no failure: (``max_distance``, False, "").

    ``guess``: where the boundary probably is (``math.inf``: beyond ``max_distance``), e.g.
    the last released design's boundary. After the probe at ``start`` (which decides a
    margin ``start`` = the required one, as without a guess), the bracket is looked for at
    the guess and then ``tol``, 2·``tol``, 4·``tol``, … outwards or inwards from it before
    the bisection: the same accuracy in a few probes when the guess is close.
    """
    if direction not in (1, -1) or not (start > 0 and max_distance > 0 and tol > 0):
        raise ValueError("direction must be +-1 and start, max_distance, tol > 0")
    lo, hi, reason = 0.0, None, ""
    d = min(start, max_distance)
    if guess is not None and not (guess > 0):
        guess = None
    while True:
        r = probe(design + direction * d)
        if not r.ok:
            hi, reason = d, r.reason
            break
        lo = d
        if d >= max_distance:
            return max_distance, False, ""
        if guess is not None:
            (lo, hi), reason, found = _bracket_from_guess(probe, design, direction, lo,
                                                          max_distance, tol, guess)
            if not found:
                return max_distance, False, ""
            break
        d = min(2 * d, max_distance)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        r = probe(design + direction * mid)
        if r.ok:
            lo = mid
        else:
            hi, reason = mid, r.reason
    return hi, True, reason


def _bracket_from_guess(probe, design: float, direction: int, lo: float, max_distance: float,
                        tol: float, guess: float):
    """((lo, hi), reason, found): a passing distance lo and a failing one hi found from
    ``guess`` (:func:`bisect_margin`); found False when ``max_distance`` passes."""
    g = max_distance if not math.isfinite(guess) else min(max(guess, lo + tol), max_distance)
    r = probe(design + direction * g)
    step = tol
    if r.ok:
        lo = g
        while True:
            if lo >= max_distance:
                return (lo, lo), "", False
            d = min(lo + step, max_distance)
            r = probe(design + direction * d)
            if not r.ok:
                return (lo, d), r.reason, True
            lo, step = d, 2 * step
    hi, reason = g, r.reason
    if not math.isfinite(guess):
        return (lo, hi), reason, True      # no boundary was expected: bisect [lo, max]
    while hi - lo > tol:
        d = max(hi - step, lo)
        if d <= lo:
            break
        r = probe(design + direction * d)
        if r.ok:
            return (d, hi), reason, True
        hi, reason, step = d, r.reason, 2 * step
    return (lo, hi), reason, True


class Prober:
    """``probe(value)``: does the walker with ``name`` = value walk (stable, confirmed) at
    every slope of ``slopes``? Warm-started from the fixed points of the passing value
    nearest to the new one (initially ``seeds``: (slope index, state))."""

    def __init__(self, spec, name: str, slopes: Sequence[float], options: MapOptions,
                 seeds: Sequence[tuple[int, np.ndarray]], resolution: float = 0.0):
        self.spec, self.name, self.slopes, self.options = spec, name, tuple(slopes), options
        self.resolution = resolution
        self.known: dict[float, list] = {spec.design_value(name, options.legs): list(seeds)}
        self.calls = 0

    substeps = 4        # initial continuation steps from the nearest passing value
    max_halvings = 6    # a continuation step may shrink to 1/(substeps·2^6) of the distance

    def _model(self, value: float):
        return self.spec.model(self.spec.assignment(self.name, value, self.options.legs))

    def _classify(self, value: float, seeds, fallback: bool = True):
        return classify_slopes(self._model(value), self.slopes, seeds, self.spec.guess,
                               self.options, fallback=fallback)

    def _retry(self, value: float, near: float, j: int):
        """Slope ``j`` again: the fixed point continued in the parameter from ``near`` to
        ``value`` (Newton only, no branch jumping), then classified at ``value``.

        Steps start at 1/``substeps`` of the distance; each guess is the secant prediction
        from the last two fixed points (so a length change keeps both feet on the ground
        to first order); a step whose Newton fails is halved, up to ``max_halvings``
        times. Returns (gait, cell), or None if the continuation does not reach ``value``.
        """
        x = next((s for i, s in self.known[near] if i == j), None)
        if x is None:
            return None
        s = self.slopes[j]
        total = value - near
        h_min = max(abs(total) / (self.substeps * 2 ** self.max_halvings), self.resolution)
        h = total / self.substeps
        v, x_prev, h_prev, J = near, None, None, None
        while abs(value - v) > 1e-12 * max(1.0, abs(value)):
            step = h if abs(h) < abs(value - v) else value - v
            guess = x if x_prev is None else x + (x - x_prev) * (step / h_prev)
            g = fixed_point(self._model(v + step), s, guess, J)
            if g.state is None:
                if x_prev is not None:   # the secant may overshoot: try the plain guess
                    g = fixed_point(self._model(v + step), s, x, J)
                if g.state is None:
                    h = 0.5 * step
                    if abs(h) < h_min:
                        return None   # the branch ends (or turns) before ``value``
                    continue
            x_prev, h_prev, x, v = x, step, g.state, v + step
            J = jacobian_of(g)
            h = step * 1.5 if abs(step * 1.5) <= abs(total / self.substeps) else total / self.substeps
        gs, cs = classify_slopes(self._model(value), (s,), [(0, x)], self.spec.guess,
                                 self.options)
        return gs[0], cs[0]

    def __call__(self, value: float) -> ProbeResult:
        """Direct Newton from the nearest passing value's fixed points; a slope that fails
        is retried by continuation in the parameter in ``substeps`` steps from there (no
        branch jumping; Newton only for the intermediate steps)."""
        self.calls += 1
        near = min(self.known, key=lambda v: abs(v - value))
        gaits, cells = self._classify(value, self.known[near])
        for j, c in enumerate(cells):
            if c.walks:
                continue
            again = self._retry(value, near, j)
            if again is not None and again[1].walks:
                gaits[j], cells[j] = again
            else:
                break        # one failing slope decides the probe
        bad = [j for j, c in enumerate(cells) if not c.walks]
        if bad:
            j = bad[0]
            return ProbeResult(False, f"{cells[j].label.value} at "
                                      f"{math.degrees(self.slopes[j]):.3g} deg")
        self.known[value] = [(j, g.state) for j, g in enumerate(gaits) if g is not None]
        return ProbeResult(True)


@dataclass
class MarginJob:
    spec: object
    name: str
    unit: str
    design: float
    width: float
    limit: float
    slopes: tuple[float, ...]
    seeds: list
    options: MapOptions
    lower_bound: float | None
    tol: float
    # where each side's boundary probably is (distance below, above; inf: beyond the
    # search; None: unknown): from the last released design's map (check_design)
    guesses: tuple[float | None, float | None] = (None, None)


@dataclass(frozen=True)
class MarginSide:
    """One direction of a bisection margin: ``direction`` (−1 below, +1 above the design),
    the distance to the first failing value, whether one was found, why it fails, and
    whether the search stopped at the parameter's physical lower bound."""

    direction: int
    distance: float
    found: bool
    reason: str
    at_bound: bool = False


def run_margin_side(job: MarginJob, direction: int) -> MarginSide:
    """Bisection margin of one parameter in one ``direction`` (±1)."""
    probe = Prober(job.spec, job.name, job.slopes, job.options, job.seeds, 0.5 * job.tol)
    reach = 0.5 * job.width
    start = job.limit if job.limit > 0 else job.tol * 4
    at_bound = False
    if direction < 0 and job.lower_bound is not None:
        vals = job.spec.leg_values(job.name, job.design, job.options.legs)
        bound = min(vals) - job.lower_bound
        at_bound = bound < reach
        reach = min(reach, bound)
    if reach <= 0:
        return MarginSide(direction, 0.0, False, "at the physical lower bound", at_bound)
    guess = job.guesses[0 if direction < 0 else 1]
    d, found, reason = bisect_margin(probe, job.design, direction, min(start, reach), reach,
                                     job.tol, guess)
    return MarginSide(direction, d, found, reason, at_bound)


def combine_sides(job: MarginJob, below: MarginSide, above: MarginSide) -> Margin:
    """The two directions' results as one :class:`Margin`."""
    b, bf, br = below.distance, below.found, below.reason
    a, af, ar = above.distance, above.found, above.reason
    reason = br if (bf and (not af or b <= a)) else ar
    return Margin(job.name, job.unit, job.design, job.width, b, a, bf, af, job.limit,
                  "bisection", reason, below.at_bound and not bf)


def run_margin_job(job: MarginJob) -> Margin:
    """Bisection margin of one parameter (both directions, one after the other)."""
    return combine_sides(job, run_margin_side(job, -1), run_margin_side(job, 1))


def _margin_side_task(arg: tuple[MarginJob, int]) -> MarginSide:
    return run_margin_side(*arg)


# ======================================================================= map sources
class StoredMaps:
    """Read-only lookup by cache key of the maps in ``maps.json`` (``pdw maps`` writes it
    into ``generated/maps/``, committed with the design): a fresh clone's ``pdw check``
    takes the margins of an unchanged design from there instead of bisecting. A map whose
    key differs (another design, grid, options or engine version) is never used."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        self._by_key: dict[str, dict] = {}
        self._by_name: dict[str, dict] = {}
        try:
            doc = json.loads(self.path.read_text())
            for name, m in (doc.get("maps") or {}).items():
                if isinstance(m, dict):
                    self._by_name[name] = m
                    if isinstance(m.get("cache_key"), str):
                        self._by_key[m["cache_key"]] = m
        except (OSError, ValueError, AttributeError):
            pass

    def get(self, key: str) -> dict | None:
        """The stored map with cache key ``key``, or None."""
        return self._by_key.get(key)

    def named(self, name: str) -> dict | None:
        """The stored map of parameter ``name`` whatever its key (possibly stale), or None."""
        return self._by_name.get(name)


class FirstHit:
    """``get(key)`` from the first of several map sources that has it."""

    def __init__(self, *sources):
        self.sources = sources

    def get(self, key: str) -> dict | None:
        for s in self.sources:
            hit = s.get(key)
            if hit is not None:
                return hit
        return None

    def named(self, name: str) -> dict | None:
        """The first source's stored map of parameter ``name`` whatever its key."""
        for s in self.sources:
            hit = s.named(name) if hasattr(s, "named") else None
            if hit is not None:
                return hit
        return None


COMMITTED_MAPS = "generated/maps/maps.json"   # how the report names the committed maps


@dataclass(frozen=True)
class StoredMap:
    """A swept parameter's stability map as found, never computed here.

    ``fresh``: True when its cache key is the current design's (from the map cache or the
    committed ``maps.json``), False for a ``maps.json`` map of another design or engine
    (stale), None when there is none or it cannot be read (``source`` says why).
    ``result``: the map; ``png``: the PNG ``pdw maps`` wrote beside it in ``maps.json``'s
    folder, if the map was read from there.
    """

    name: str
    source: str
    fresh: bool | None
    result: MapResult | None = None
    png: bytes | None = None

    @property
    def cells_walk(self) -> int:
        """Cells of the map that walk."""
        return 0 if self.result is None else int(self.result.walk_mask().sum())

    @property
    def cells(self) -> int:
        """Cells of the map."""
        return 0 if self.result is None else int(self.result.walk_mask().size)

    def design_range_deg(self, centre_deg: float) -> tuple[float, float] | None:
        """(gentlest, steepest) walking incline [deg] of the map's design column: the
        contiguous walking run containing (or nearest to) ``centre_deg``; None without a
        map or a walking cell."""
        if self.result is None:
            return None
        r = self.result
        return walking_range(np.degrees(np.asarray(r.slopes)).tolist(),
                             r.walk_mask()[r.axis.design_index].tolist(), centre_deg)


def stored_maps(walker: PlanarWalker, targets, options: MapOptions, cache: MapCache,
                maps_dir: Path, engine: str = "fast") -> tuple[StoredMap, ...]:
    """Every swept parameter's map from ``maps_dir/maps.json`` by cache key (fresh), then
    the map ``cache``, then that file by name (stale); a map read from that file comes with
    the PNG beside it (``maps_dir/<name>.png``). The committed file comes first so that
    what the report says of a map does not depend on the local cache (a fresh clone has
    none). Raises ValueError when the targets give no map request."""
    spec = KneedSpec(walker, engine=engine)
    committed = StoredMaps(Path(maps_dir) / "maps.json")
    out = []
    for req in requests_from_targets(spec, targets, options):
        name = req.axis.name
        key = map_key(spec, req, options)
        hit, fresh, where = committed.get(key), True, COMMITTED_MAPS
        from_file = hit is not None
        if hit is None:
            hit, where = cache.get(key), "map cache"
        if hit is None:
            from_file = True
            hit, fresh, where = committed.named(name), False, f"{COMMITTED_MAPS} (stale)"
        if hit is None:
            out.append(StoredMap(name, "not available: no cached map (run `pdw maps`)", None))
            continue
        try:
            res = MapResult.from_dict(hit, options)
        except (KeyError, ValueError, TypeError, IndexError) as e:
            out.append(StoredMap(name, f"not available: unreadable map: {e}", None))
            continue
        # `pdw maps` writes maps.json and the PNGs in one transaction, so the PNG beside the
        # file is the picture of the map read from it (fresh or stale), not of a cache hit
        png = Path(maps_dir) / f"{name}.png"
        out.append(StoredMap(name, where, fresh, res,
                             png.read_bytes() if from_file and png.is_file() else None))
    return tuple(out)


# ======================================================================= efficiency
@dataclass(frozen=True)
class LegAlignment:
    """The locked leg's CoM relative to the line from the hip to the foot-circle centre
    (thesis section 4, future work: put the CoM on that line). Leg frame: hip at the
    origin, y along the thigh axis towards the knee, x forward; knee locked at its stop.
    ``offset_m``: perpendicular distance of the CoM from the line, positive forward;
    ``along_m``: CoM position along the line from the hip."""

    com_m: tuple[float, float]
    foot_centre_m: tuple[float, float]
    offset_m: float
    along_m: float


def locked_leg_alignment(leg: PlanarLeg) -> LegAlignment:
    """See :class:`LegAlignment`. Shank frame = thigh frame rotated by the knee angle
    θK = knee_stop (positive moves the distal end forward), origin at the knee."""
    t = leg.knee_stop
    ex = np.array([math.cos(t), -math.sin(t)])   # shank x (forward) in the leg frame
    ey = np.array([math.sin(t), math.cos(t)])    # shank y (distal)
    knee = np.array([0.0, leg.L_U])
    c_u = np.array([leg.l_UX, leg.l_U])
    c_b = knee + leg.l_BX * ex + leg.l_B * ey
    com = (leg.m_U * c_u + leg.m_B * c_b) / (leg.m_U + leg.m_B)
    foot = knee + leg.R * math.sin(leg.eps) * ex + (leg.L_B - leg.R * math.cos(leg.eps)) * ey
    u = foot / np.linalg.norm(foot)
    n = np.array([u[1], -u[0]])                  # forward normal (x-positive side)
    return LegAlignment((float(com[0]), float(com[1])), (float(foot[0]), float(foot[1])),
                        float(com @ n), float(com @ u))


# ======================================================================= the gate
class Gate(str, enum.Enum):
    """What a criterion belongs to: the walking envelope, the fall-load stress, or an
    efficiency figure that is reported only."""

    ENVELOPE = "envelope"
    STRESS = "stress"
    ROBUST = "robust"            # the probability of walking under the BOM's tolerances
    ASSEMBLY = "assembly"        # interference, fits and clearance of the placed parts
    EFFICIENCY = "efficiency"


class Verdict(str, enum.Enum):
    """A gate's answer: every criterion passed, one failed, or one could not be decided."""

    PASS = "PASS"
    FAIL = "FAIL"
    UNKNOWN = "UNKNOWN"


WALKS_CRITERION = "walks on the required inclines"
LAMBDA_CRITERION = "max |lambda| on the required inclines"
STRESS_CRITERION = "stress (fall load)"
RANGE_CRITERION = "required parameter ranges"
ROBUST_CRITERION = "P(walk) under the BOM's tolerances"


def margin_criterion(parameter: str) -> str:
    """The criterion name of a parameter's margin."""
    return f"margin {parameter}"


def efficiency_criterion(leg: str) -> str:
    """The criterion name of a leg's locked-leg alignment (reported only)."""
    return f"efficiency: {leg} locked-leg CoM off the hip-foot line"


@dataclass(frozen=True)
class Criterion:
    """One row of the check table; ``passed`` None = reported only (or not decided)."""

    name: str
    value: str
    limit: str
    passed: bool | None
    detail: str = ""
    gate: Gate = Gate.ENVELOPE

    def to_dict(self) -> dict:
        return {"criterion": self.name, "value": self.value, "limit": self.limit,
                "passed": self.passed, "detail": self.detail}


def stress_row(value: str, limit: str, passed: bool | None, detail: str = "") -> Criterion:
    """The stress row of the gate (``pipeline.strength.stress.gate_criterion``'s answer)."""
    return Criterion(STRESS_CRITERION, str(value), str(limit),
                     None if passed is None else bool(passed), str(detail), Gate.STRESS)


GATE_NOT_RUN = Criterion("gate", "not run (--no-check)", "-", None,
                         "the design was released without the gate (pdw parts --no-check); "
                         "run `make parts` or `pdw check` to check it")

STRESS_NOT_CHECKED = Criterion(STRESS_CRITERION, "not available", "-", None,
                               "the stress check was not run", Gate.STRESS)


@dataclass
class CheckReport:
    """The gate's rows, the margins behind them, each leg's locked-leg alignment and the
    wall time of the check [s] (reported by ``pdw check``, never by the report)."""

    criteria: list[Criterion]
    margins: list[Margin] = field(default_factory=list)
    seconds: float = 0.0
    alignments: dict[str, LegAlignment] = field(default_factory=dict)
    stored: bool = False          # read back from a stored gate result (from_record)

    @property
    def failed(self) -> list[Criterion]:
        return [c for c in self.criteria if c.passed is False]

    @property
    def passed(self) -> bool:
        return not self.failed

    def verdict(self, gate: Gate) -> Verdict:
        """FAIL if a criterion of ``gate`` failed, UNKNOWN if one is undecided (or there is
        none), else PASS."""
        rows = [c for c in self.criteria if c.gate is gate]
        if any(c.passed is False for c in rows):
            return Verdict.FAIL
        if not rows or any(c.passed is None for c in rows):
            return Verdict.UNKNOWN
        return Verdict.PASS

    def to_dict(self) -> dict:
        return {"passed": self.passed, "failed": [c.name for c in self.failed],
                "criteria": [c.to_dict() for c in self.criteria],
                "margins": [m.to_dict() for m in self.margins], "seconds": self.seconds}

    def to_record(self) -> dict:
        """Everything of the report as plain JSON data (:meth:`from_record` rebuilds it
        exactly): what a stored gate result holds."""
        return {"criteria": [{**dataclasses.asdict(c), "gate": c.gate.value}
                             for c in self.criteria],
                "margins": [dataclasses.asdict(m) for m in self.margins],
                "seconds": self.seconds,
                "alignments": {leg: dataclasses.asdict(a) for leg, a in self.alignments.items()}}

    @classmethod
    def from_record(cls, record: dict) -> "CheckReport":
        """The report of :meth:`to_record`'s data."""
        criteria = [Criterion(**{**c, "gate": Gate(c["gate"])}) for c in record["criteria"]]
        # in LEG_NAMES order, as check_design makes them (the stored JSON sorts its keys)
        legs = sorted(record["alignments"], key=LEG_NAMES.index)
        alignments = {leg: LegAlignment(com_m=tuple(a["com_m"]),
                                        foot_centre_m=tuple(a["foot_centre_m"]),
                                        offset_m=a["offset_m"], along_m=a["along_m"])
                      for leg, a in ((leg, record["alignments"][leg]) for leg in legs)}
        return cls(criteria, [Margin(**m) for m in record["margins"]],
                   float(record["seconds"]), alignments, stored=True)

    def table(self) -> str:
        rows = [("criterion", "value", "limit", "result")]
        for c in self.criteria:
            res = "info" if c.passed is None else ("pass" if c.passed else "FAIL")
            rows.append((c.name, c.value, c.limit, res))
        w = [max(len(r[i]) for r in rows) for i in range(4)]
        lines = ["  ".join(r[i].ljust(w[i]) for i in range(4)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * x for x in w))
        for c in self.criteria:
            if c.detail and c.passed is False:
                lines.append(f"  {c.name}: {c.detail}")
        return "\n".join(lines)


def required_slopes(targets, step_deg: float | None = None) -> tuple[float, ...]:
    """Map inclines inside ``walk_incline_deg`` [rad]; thinned to every ``step_deg`` (the
    interval's ends always kept) when given."""
    lo, hi = sorted(targets.walk_incline_rad)
    s = [x for x in incline_slopes(targets) if lo - 1e-12 <= x <= hi + 1e-12]
    if not s:
        raise ValueError("no map incline inside walk_incline_deg")
    if step_deg:
        deg = np.degrees(s)
        keep, last = [], None
        for i, d in enumerate(deg):
            if last is None or abs(d - last) >= step_deg - 1e-9 or i == len(deg) - 1:
                keep.append(s[i])
                last = d
        s = keep
    return tuple(sorted(s))


def released_guesses(cache, name: str, design: float, interval, limit: float,
                     options: MapOptions) -> tuple[float | None, float | None]:
    """Where the boundaries of ``name``'s margin probably are for a design whose map is
    not stored: the boundaries (absolute values) of the stored map of another design (the
    last released one, ``maps.json``) as distances from ``design``; inf where that map
    found none; (None, None) without one or for another axis."""
    named = getattr(cache, "named", None)
    doc = named(name) if named is not None else None
    if doc is None:
        return None, None
    try:
        m = margin_from_map(MapResult.from_dict(doc, options), interval, limit)
    except (KeyError, TypeError, ValueError):
        return None, None
    below = design - (m.design - m.below) if m.below_found else math.inf
    above = (m.design + m.above) - design if m.above_found else math.inf
    return (below if below > 0 else None), (above if above > 0 else None)


def _fmt(x: float, unit: str) -> str:
    return f"{x:.4g} {unit}"


def check_design(walker: PlanarWalker, targets, *, options: MapOptions = MapOptions(),
                 engine: str = "fast", cache: MapCache | None = None, executor=None,
                 check_step_deg: float = 0.5, only: Sequence[str] | None = None,
                 stress: Criterion | Future | None = None,
                 robust: Criterion | Future | None = None,
                 progress: bool = False) -> CheckReport:
    """Run the gate (see ``pdw check``): walking on the required inclines, every swept
    parameter's margin, the stress verdict and the probability of walking (when given),
    and the efficiency report.

    ``robust`` is the probability-of-walking row, or a future of it computed alongside on
    the same ``executor`` (its jobs then fill the workers this gate's phases leave idle);
    ``stress`` the stress row or a future of it (computed in a thread alongside). A future
    is waited for only where its row is appended, so the rows and their order are the same
    either way."""
    t0 = time.perf_counter()
    spec = KneedSpec(walker, engine=engine)
    cache = cache or MapCache(None)
    executor = executor or InlineExecutor()
    criteria: list[Criterion] = []
    interval = tuple(sorted(targets.walk_incline_rad))
    full = required_slopes(targets)
    lo_deg, hi_deg = sorted(targets.walk_incline_deg)
    # 1. the design walks on the required inclines
    seed = run_seed(SeedJob(spec, full, seed_order(full, full), options.seed_tries))
    model = spec.model()
    seeds = [] if seed is None else [(int(np.argmin(np.abs(np.asarray(full) - seed[0]))), seed[1])]
    gaits, cells = classify_slopes(model, full, seeds, spec.guess, options)
    n_ok = sum(c.walks for c in cells)
    bad = [j for j, c in enumerate(cells) if not c.walks]
    detail = "; ".join(f"{math.degrees(full[j]):.3g} deg: {cells[j].label.value}"
                       for j in bad[:6]) + (" ..." if len(bad) > 6 else "")
    design_walks = not bad
    criteria.append(Criterion(WALKS_CRITERION, f"{n_ok}/{len(full)} inclines",
                              f"all of [{hi_deg:g}, {lo_deg:g}] deg", design_walks, detail))
    lams = [c.max_abs_eigenvalue for c in cells if c.max_abs_eigenvalue is not None]
    if lams:
        criteria.append(Criterion(LAMBDA_CRITERION, f"{max(lams):.4g}", "< 1",
                                  max(lams) < 1.0 if design_walks else False))
    # 2. margins
    thin = required_slopes(targets, check_step_deg)
    thin_seeds = [(thin.index(full[j]), g.state) for j, g in enumerate(gaits)
                  if g is not None and full[j] in thin]
    margins: list[Margin] = []
    jobs = {}
    for req in requests_from_targets(spec, targets, options, only):
        a = req.axis
        t = targets.parameters[a.name]
        hit = cache.get(map_key(spec, req, options))
        if hit is not None:
            margins.append(margin_from_map(MapResult.from_dict(hit, options), interval, t.margin))
        elif not design_walks:
            margins.append(Margin(a.name, a.unit, a.design, a.width, 0.0, 0.0, True, True,
                                  t.margin, "design", "the design does not walk"))
        else:
            job = MarginJob(spec, a.name, a.unit, a.design, a.width, t.margin, thin,
                            thin_seeds, options, LOWER_BOUND.get(a.name), a.step / 4,
                            released_guesses(cache, a.name, a.design, interval, t.margin,
                                             options))
            # the two directions are independent jobs (twice the parallelism)
            for direction in (-1, 1):
                jobs[executor.submit(_margin_side_task, (job, direction))] = job
    sides: dict[str, dict[int, MarginSide]] = {}
    pending = set(jobs)
    while pending:
        done, pending = executor.wait_first(pending)
        for f in done:
            job = jobs[f]
            side = f.result()
            got = sides.setdefault(job.name, {})
            got[side.direction] = side
            if len(got) == 2:
                margins.append(combine_sides(job, got[-1], got[1]))
    order = {n: i for i, n in enumerate(MAP_PARAMETERS)}
    margins.sort(key=lambda m: order.get(m.parameter, 99))
    for m in margins:
        lb = "" if m.margin_found or m.margin == 0 else ">= "
        criteria.append(Criterion(
            margin_criterion(m.parameter),
            f"{lb}{_fmt(m.margin, m.unit)} ({100 * m.share:.3g}% of range, {m.source})",
            f">= {_fmt(m.limit, m.unit)} ({100 * m.limit / m.width:.3g}%)", m.passed,
            m.reason))
    # parameters the targets hold to their Table 3-2 range (none by default)
    if targets.in_range_required:
        outside = range_violations(walker, targets)
        criteria.append(Criterion(RANGE_CRITERION,
                                  f"{len(outside)} outside" if outside else "all inside",
                                  "in range: " + ", ".join(targets.in_range_required),
                                  not outside, "; ".join(outside)))
    # 3. stress
    if isinstance(stress, Future):
        stress = stress.result()
    criteria.append(stress if stress is not None else STRESS_NOT_CHECKED)
    if robust is not None:
        criteria.append(robust.result() if isinstance(robust, Future) else robust)
    # 4. efficiency (reported only)
    alignments = {leg: locked_leg_alignment(walker.leg(leg)) for leg in LEG_NAMES}
    for leg, al in alignments.items():
        criteria.append(Criterion(efficiency_criterion(leg), f"{1000 * al.offset_m:+.2f} mm",
                                  "0 (thesis future work)", None, gate=Gate.EFFICIENCY))
    return CheckReport(criteria, margins, time.perf_counter() - t0, alignments)


__all__ = ["COMMITTED_MAPS", "LAMBDA_CRITERION", "RANGE_CRITERION", "ROBUST_CRITERION",
           "GATE_NOT_RUN", "STRESS_CRITERION", "STRESS_NOT_CHECKED",
           "WALKS_CRITERION", "CheckReport", "Criterion", "FirstHit", "Gate", "LegAlignment",
           "Margin", "MarginJob", "MarginSide", "ProbeResult", "Prober", "StoredMap",
           "StoredMaps", "Verdict", "bisect_margin", "check_design", "combine_sides",
           "efficiency_criterion", "locked_leg_alignment", "margin_criterion",
           "margin_from_map", "margin_from_mask", "released_guesses", "required_columns_ok",
           "required_slopes",
           "run_margin_job", "run_margin_side", "stored_maps", "stress_row"]

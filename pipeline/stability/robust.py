"""Will the robot as printed walk? The BOM's tolerances through the real pipeline.

``pdw robust`` samples the BOM-level inputs of :mod:`pipeline.design.tolerances` (masses,
printed walls and infill, filament, adjustable positions, segment lengths, feet, knee
stops; optionally planar parameters by ``--sigma``) on a seeded Latin hypercube,
derives each sample's planar walker from them, and classifies every sample at every
incline exactly as a stability-map cell is (:mod:`pipeline.stability.maps`):

1. *seed*: a period-one gait of the design at the incline nearest the middle of the
   required interval (``run_seed``, the maps' seed), and the design's own column
   (``classify_slopes`` from it);
2. *spine*: continuation in the parameters from the design to the sample at the seed
   incline (``run_spine`` over the two columns [design, sample]);
3. *column*: ``classify_slopes`` along the sample's inclines from the spine's fixed point
   (or, when the spine did not reach the sample, from the design column's fixed points,
   stable ones first: the maps' waves), then the confirming walk of every stable gait;
4. *repair*: a cell that does not walk where the design's does is retried from the design's
   fixed point at that incline (the maps' repair round).

A sample's column runs over the requested inclines and, between them and the seed, at most
:data:`PATH_STEP_DEG` apart (cells on that path that were not requested are not reported).
Every cell keeps its named outcome (``walks``, ``unstable``, ``no_gait``, ``fall``,
``scuff``, ...), max |λ|, step period [s] and speed [m/s].

Estimates (all from the same samples): P(walk) per incline with a 95 % Wilson score
interval, P(walk on every required incline) with its interval, the spread of the planar
parameters and of max |λ|, step period and speed, and the *weigh-first list*: RBD-FAST
first-order indices (SALib, given data: any sample design, Plischke 2010; bias corrected,
Tissot and Prieur 2012) of the walk indicator on every required incline, or of the worst
max |λ| on them (failures without a gait counted at the largest value), each with a 95 %
bootstrap interval. An index is the share of the outcome's variance that its input
explains alone. The walk indicator is used when each outcome has at least
:func:`min_class` samples; with fewer failures (or successes) it carries too little
variance to rank anything, and the worst max |λ| (:func:`stability_figure`) tells which
inputs move the robot towards losing its gait.

The gate (:func:`robust_for_check`, ``pdw check``) samples an edited design sequentially:
in looks of 64, 128, 256 and 512 samples, the first rows of the same Latin hypercube, it
stops as soon as a Bonferroni-corrected interval settles the verdict against
``min_walk_probability`` (:func:`stop_at_look`, which gives the reasoning and the error
rates) and says how many samples it used and why it stopped; its estimates and weigh-first
list then rest on those samples. ``pdw robust`` always classifies every sample.

Results are cached (``.cache/pdw/robust/<key>.json``) by a key of the design's sampled
bodies and inputs, the samples, seed, inclines, map options and the behaviour versions
(:data:`ROBUST_VERSION`, ``MAPS_VERSION``, the engine's); ``generated/robust.json`` is
reused when its ``cache_key`` matches.
"""

from __future__ import annotations

import enum
import functools
import io
import json
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from SALib.analyze import rbd_fast  # noqa: E402
from scipy.signal import periodogram  # noqa: E402
from scipy.stats import norm  # noqa: E402
from tqdm import tqdm  # noqa: E402

from pipeline.core.outputs import OutputSet
from pipeline.core.cache import digest, jsonable
from pipeline.core.executors import InlineExecutor
from pipeline.core.numbers import round_floats
from pipeline.core.store import Store
from pipeline.design.bom import Bom
from pipeline.design.tolerances import (DISPLAY, InputKind, ToleranceInput, ToleranceModel,
                                        Tolerances, default_tolerances_path, load_tolerances,
                                        tolerance_model)
from pipeline.dynamics.outcomes import Outcome
from pipeline.model import PlanarWalker
from pipeline.stability.envelope import required_slopes
from pipeline.stability.maps import (MAPS_VERSION, KneedSpec, MapOptions, SeedJob, SpineJob,
                                     classify_slopes, dumps_maps_json, incline_slopes, run_seed,
                                     run_spine, seed_order)
from pipeline.stability.tune import Objective, TuneResult, adjustables, moved_bom, round_mm

# Behaviour version of a sample's classification and of the estimates in robust.json.
ROBUST_VERSION = 1
ROBUST_FILE = "robust.json"
ROBUST_PNG = "robust.png"
DEFAULT_SAMPLES = 512
DEFAULT_SEED = 0
# A column steps at most this far in incline [deg] (the step of pdw check's margin search).
PATH_STEP_DEG = 0.5
# The default inclines reach this far [deg] beyond each end of the required interval.
WIDE_DEG = 1.5
CONFIDENCE = 0.95
SALIB_RESAMPLES = 100
# The weigh-first list needs at least this many samples (RBD-FAST's harmonics and bias
# correction assume many more samples than harmonics).
MIN_IMPORTANCE_SAMPLES = 32
# Samples per job sent to an executor (each job also re-solves the design's seed gait).
CHUNK = 8
# The gate's first look [samples]; later looks double it up to the planned samples.
FIRST_LOOK = 64


# ======================================================================= options
@dataclass(frozen=True)
class RobustOptions:
    """What ``pdw robust`` computes: ``samples`` (>= 1), ``seed`` (>= 0), the inclines
    [deg] (None: the required interval widened by :data:`WIDE_DEG` each side, every
    :data:`PATH_STEP_DEG`; the required inclines are always added), the classification
    options of the maps and the engine.

    ``looks``: None (every sample) or the increasing sample counts after which the
    sequential gate may stop (:func:`stop_at_look`), the last equal to ``samples``: the
    samples of a look are the first rows of the same ``samples``-point Latin hypercube, so a
    run that reaches its last look has classified exactly the samples of the full run."""

    samples: int = DEFAULT_SAMPLES
    seed: int = DEFAULT_SEED
    inclines_deg: tuple[float, ...] | None = None
    map_options: MapOptions = field(default_factory=MapOptions)
    engine: str = "fast"
    looks: tuple[int, ...] | None = None

    def __post_init__(self):
        if isinstance(self.samples, bool) or not isinstance(self.samples, (int, np.integer)) \
                or self.samples < 1:
            raise ValueError(f"--samples must be a whole number >= 1, got {self.samples!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ValueError(f"--seed must be a whole number >= 0, got {self.seed!r}")
        if self.inclines_deg is not None:
            inc = tuple(float(x) for x in self.inclines_deg)
            if not inc or not all(math.isfinite(x) and -45.0 < x <= 0.0 for x in inc):
                raise ValueError("--inclines-deg must be finite inclines in (-45, 0] deg "
                                 f"(downhill negative), got {list(self.inclines_deg)}")
            object.__setattr__(self, "inclines_deg", inc)
        if self.looks is not None:
            looks = tuple(self.looks)
            if not looks or any(isinstance(x, bool) or not isinstance(x, (int, np.integer))
                                for x in looks) \
                    or any(b <= a for a, b in zip((0,) + looks, looks)) \
                    or looks[-1] != self.samples:
                raise ValueError("looks must be increasing whole numbers >= 1 ending at the "
                                 f"samples ({self.samples}), got {list(self.looks)}")
            object.__setattr__(self, "looks", tuple(int(x) for x in looks))


def gate_looks(samples: int = DEFAULT_SAMPLES, first: int = FIRST_LOOK) -> tuple[int, ...]:
    """The looks of the sequential gate: ``first`` samples, doubled until ``samples``
    (64, 128, 256, 512 by default; powers of two are a whole number of :data:`CHUNK`
    jobs); just ``(samples,)`` when ``samples <= first``."""
    looks = []
    n = int(first)
    while n < samples:
        looks.append(n)
        n *= 2
    return tuple(looks) + (int(samples),)


def _axis_rad(targets, deg: float) -> float:
    """``deg`` in rad, the maps' own axis value when ``deg`` lies on that axis."""
    for s in incline_slopes(targets):
        if abs(math.degrees(s) - deg) < 1e-9:
            return float(s)
    return math.radians(deg)


def default_inclines_deg(targets) -> tuple[float, ...]:
    """The required interval widened by :data:`WIDE_DEG` each side (inside the maps' incline
    axis), every :data:`PATH_STEP_DEG`, from the gentlest end."""
    gentle, steep = targets.walk_incline_deg
    lo = min(targets.map_incline.start_deg, targets.map_incline.stop_deg)
    hi = max(targets.map_incline.start_deg, targets.map_incline.stop_deg)
    out = []
    k = -int(round(WIDE_DEG / PATH_STEP_DEG))
    while True:
        d = round(gentle - k * PATH_STEP_DEG, 9)
        if d < steep - WIDE_DEG - 1e-9:
            break
        if lo - 1e-9 <= d <= hi + 1e-9:
            out.append(d)
        k += 1
    return tuple(out)


@dataclass(frozen=True)
class InclinePlan:
    """The reported inclines and the column they are classified on (rad, descending:
    gentlest first, as the maps' axis), with the indices of the reported and required
    inclines in the column."""

    column: tuple[float, ...]
    reported: tuple[int, ...]
    required: tuple[int, ...]

    @property
    def reported_deg(self) -> list[float]:
        return [round(math.degrees(self.column[j]), 9) for j in self.reported]

    @property
    def required_deg(self) -> list[float]:
        return [round(math.degrees(self.column[j]), 9) for j in self.required]


def incline_plan(targets, inclines_deg: Sequence[float] | None) -> InclinePlan:
    """The inclines to report (``inclines_deg`` or :func:`default_inclines_deg`, with the
    required inclines of ``pdw check``'s 0.5° grid added) and the column that reaches them
    from the seed incline in steps of at most :data:`PATH_STEP_DEG`."""
    req = [float(s) for s in required_slopes(targets, PATH_STEP_DEG)]
    asked = [_axis_rad(targets, d) for d in (inclines_deg or default_inclines_deg(targets))]
    reported = sorted(set(asked) | set(req), reverse=True)
    mid = float(np.mean(targets.walk_incline_deg))
    seed = min(incline_slopes(targets), key=lambda s: abs(math.degrees(s) - mid))
    column = set(reported) | {float(seed)}
    lo, hi = min(reported + [seed]), max(reported + [seed])
    step = math.radians(PATH_STEP_DEG)
    for sgn in (1, -1):
        k = 1
        while lo - 1e-12 <= seed + sgn * k * step <= hi + 1e-12:
            column.add(_axis_rad(targets, round(math.degrees(seed + sgn * k * step), 9)))
            k += 1
    col = tuple(sorted(column, reverse=True))
    idx = {s: j for j, s in enumerate(col)}
    return InclinePlan(col, tuple(idx[s] for s in reported),
                       tuple(idx[s] for s in sorted(req, reverse=True)))


# ======================================================================= classification
@dataclass
class SampleCells:
    """One sample's cells along its column: label (an :class:`Outcome` value), max |λ|,
    step period [s], speed [m/s along the slope] (None where no period-one gait)."""

    index: int
    labels: list[str]
    max_abs_eigenvalue: list[float | None]
    step_period: list[float | None]
    speed: list[float | None]

    def walks(self) -> np.ndarray:
        return np.array([Outcome(x).walks for x in self.labels], dtype=bool)


@dataclass
class SampleJob:
    """Samples ``items`` = [(index, flat planar parameters)] to classify along ``slopes``
    from the design's seed gait (``seed``: (slope index, state) or None) and its column."""

    spec: Any
    slopes: tuple[float, ...]
    seed: tuple[int, np.ndarray] | None
    design_states: list[np.ndarray | None]
    design_stable: list[bool]
    design_walks: list[bool]
    options: MapOptions
    items: list[tuple[int, dict]]


def _f(x) -> float | None:
    return None if x is None or not math.isfinite(float(x)) else float(x)


def knee_stop_shift(state_names: Sequence[str], design: Mapping[str, float],
                    sample: Mapping[str, float]) -> np.ndarray:
    """The change of a section state's knee angles [rad] that keeps them where they were
    relative to the knee stops when the stop angles change from ``design`` to ``sample``
    (flat planar parameters). Stance = outer leg, swing = inner (the stride map's start)."""
    shift = np.zeros(len(state_names))
    for name, leg in (("theta_sK", "outer"), ("theta_wK", "inner")):
        if name in state_names:
            shift[list(state_names).index(name)] = (float(sample[f"{leg}.knee_stop"])
                                                    - float(design[f"{leg}.knee_stop"]))
    return shift


def trailing_clearance(model, x: np.ndarray, slope: float) -> float:
    """Height [m] of the swing (trailing) foot's arc above the ground at section state
    ``x`` (the kneed walker's geometry; the stance foot on the ground)."""
    p, kp = model.setup(slope, "outer")
    y = model.initial_full_state(np.asarray(x, dtype=float), p)
    return float(model.clearance(y[:6], p, kp))


def guess_at_stops(source_model, model, x: np.ndarray, slope: float, shift: np.ndarray
                   ) -> np.ndarray:
    """A guess for ``model`` from a fixed point ``x`` of ``source_model`` whose knee stops
    differ by ``shift`` (:func:`knee_stop_shift`): the knee angles move with the stops and
    the swing thigh angle is then solved (secant) so that the trailing foot keeps its
    clearance. The stance knee is held at (or past) its stop, so the unmoved state would
    start flexed off a higher stop (``knee_buckle`` at once), and moving the knees alone
    puts the trailing foot about 1 mm per 0.2 deg into the ground (``scuff``)."""
    x = np.asarray(x, dtype=float)
    if not np.any(shift) or not hasattr(model, "clearance"):
        return x
    names = list(model.state_names)
    j = names.index("theta_wU")
    target = trailing_clearance(source_model, x, slope)
    xs = x + shift

    def resid(v: float) -> float:
        z = xs.copy()
        z[j] = v
        return trailing_clearance(model, z, slope) - target

    a, fa = xs[j], resid(xs[j])
    b = a + 1e-3
    fb = resid(b)
    for _ in range(12):
        if abs(fb) < 1e-12 or fb == fa:
            break
        a, fa, b = b, fb, b - fb * (b - a) / (fb - fa)
        fb = resid(b)
    xs[j] = b if abs(fb) < abs(resid(x[j] + shift[j])) else xs[j]
    return xs


def classify_sample(job: SampleJob, index: int, flat: Mapping[str, float]) -> SampleCells:
    """One sample as a map column next to the design's (module docstring, steps 2-4).

    The knee-stop angle is where the stance knee is held, so it cannot be continued like
    the other parameters from the design's states: the spine runs to the sample with the
    design's stop angles, and every guess handed to the sample's column (the spine's fixed
    point, the design's fixed points for the wave and the repair) is moved to the sampled
    stops by :func:`guess_at_stops`. With the design's stops the procedure is the maps'."""
    spec, slopes, opts = job.spec, job.slopes, job.options
    design = spec.walker.to_flat()
    flat = {k: float(flat[k]) for k in design}
    model = spec.model(flat)
    shift = knee_stop_shift(model.state_names, design, flat)
    at_design_stops = dict(flat, **{k: design[k] for k in design if k.endswith(".knee_stop")})
    source = spec.model(at_design_stops) if np.any(shift) else model
    design_model = spec.model() if np.any(shift) else model

    def moved(m, x, j):
        return guess_at_stops(m, model, x, slopes[j], shift)

    seeds: list[tuple[int, np.ndarray]] = []
    if job.seed is not None:
        j, x = job.seed
        _, spine = run_spine(SpineJob("robust", spec, [design, at_design_stops], 0, slopes[j], x))
        if spine[1] is not None:
            seeds = [(j, moved(source, spine[1], j))]
    if not seeds:   # the maps' wave: the neighbour (design) column's fixed points
        seeds = [(j, moved(design_model, x, j)) for j, x in enumerate(job.design_states)
                 if x is not None]
        seeds.sort(key=lambda jx: (not job.design_stable[jx[0]],))
    gaits, cells = classify_slopes(model, slopes, seeds, spec.guess, opts)
    retry = [(j, moved(design_model, job.design_states[j], j)) for j, c in enumerate(cells)
             if not c.walks and job.design_walks[j] and job.design_states[j] is not None]
    if retry:   # the maps' repair round, from the design column
        skip = tuple(j for j, c in enumerate(cells) if c.walks)
        g2, c2 = classify_slopes(model, slopes, retry, spec.guess, opts, skip, fallback=False)
        for j, c in enumerate(c2):
            if c is not None and c.walks and not cells[j].walks:
                cells[j], gaits[j] = c, g2[j]
    return SampleCells(
        index, [c.label.value for c in cells], [_f(c.max_abs_eigenvalue) for c in cells],
        [_f(g.step_period) if g is not None and c.walks else None for g, c in zip(gaits, cells)],
        [_f(c.speed) if c.walks else None for c in cells])


def run_sample_job(job: SampleJob) -> list[SampleCells]:
    """Classify every sample of ``job`` (runs in a worker)."""
    return [classify_sample(job, i, flat) for i, flat in job.items]


class MapClassifier:
    """Classifies sampled walkers along ``slopes`` [rad] as stability-map cells next to the
    design's column (module docstring). The seed gait and the design's column are computed
    once, here."""

    def __init__(self, design_walker: PlanarWalker, slopes: Sequence[float],
                 required: Sequence[float], options: MapOptions = MapOptions(),
                 engine: str = "fast"):
        self.spec = KneedSpec(design_walker, engine=engine)
        self.slopes = tuple(float(s) for s in slopes)
        self.options = options
        seed = run_seed(SeedJob(self.spec, self.slopes, seed_order(self.slopes, required),
                                options.seed_tries))
        self.seed = None
        seeds = []
        if seed is not None:
            j = int(np.argmin(np.abs(np.asarray(self.slopes) - seed[0])))
            self.seed = (j, np.asarray(seed[1]))
            seeds = [self.seed]
        gaits, cells = classify_slopes(self.spec.model(), self.slopes, seeds, self.spec.guess,
                                       options)
        self.design_cells = cells
        self.design_states = [None if g is None else np.asarray(g.state) for g in gaits]
        self.design_stable = [g is not None and g.stable for g in gaits]

    def classify(self, flats: Sequence[Mapping[str, float]], executor=None,
                 progress: bool = False, chunk: int = CHUNK) -> list[SampleCells]:
        """Every sample's cells, in the order of ``flats``."""
        executor = executor or InlineExecutor()
        jobs = {}
        items = list(enumerate(flats))
        for a in range(0, len(items), chunk):
            job = SampleJob(self.spec, self.slopes, self.seed, self.design_states,
                            self.design_stable, [c.walks for c in self.design_cells],
                            self.options, [(i, dict(f)) for i, f in items[a:a + chunk]])
            jobs[executor.submit(run_sample_job, job)] = job
        out: dict[int, SampleCells] = {}
        bar = tqdm(total=len(items), desc="robust", unit="sample", file=sys.stderr,
                   disable=not progress, smoothing=0.05)
        try:
            pending = set(jobs)
            while pending:
                done, pending = executor.wait_first(pending)
                for f in done:
                    for sc in f.result():
                        out[sc.index] = sc
                    bar.update(len(jobs[f].items))
        finally:
            bar.close()
        return [out[i] for i in range(len(items))]


# ======================================================================= estimators
@functools.lru_cache(maxsize=None)
def _two_sided_z(confidence: float) -> float:
    """The standard normal quantile of a two-sided ``confidence`` interval."""
    return float(norm.ppf(0.5 + confidence / 2))


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k``/``n`` (``n`` >= 1), two-sided
    at ``confidence``. The intervals of one ``k``/``n`` are nested: a higher confidence
    gives an interval containing the lower one's."""
    if n < 1:
        raise ValueError("n must be >= 1")
    z = _two_sided_z(float(confidence))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


# ======================================================================= the sequential gate
def interim_confidence(n_looks: int, confidence: float = CONFIDENCE) -> float:
    """The Bonferroni-corrected confidence of the interim looks: 1 − (1 − ``confidence``) /
    ``n_looks`` (0.9875 for four looks at 95 %)."""
    return 1.0 - (1.0 - confidence) / int(n_looks)


@dataclass(frozen=True)
class SequentialStop:
    """Where and why the sequential gate stopped (:func:`stop_at_look`).

    ``samples``: samples classified; ``looks``: the planned looks (the last is the full
    sample); ``walks``: samples walking on every required incline; ``passed``: the gate's
    verdict (None when ``min_walk_probability`` is not set); ``decisive``: stopped at an
    interim look because the corrected interval settled the verdict; ``interval``: the
    interval the decision was read from (the corrected one at an interim look, the 95 %
    one at the last) and its ``confidence``."""

    samples: int
    looks: tuple[int, ...]
    walks: int
    passed: bool | None
    decisive: bool
    interval: tuple[float, float]
    confidence: float

    @property
    def planned(self) -> int:
        return self.looks[-1]

    @property
    def words(self) -> str:
        """E.g. ``decisive pass at 64 of 512``, ``pass at the last look (512 of 512)``."""
        at = f"{self.samples} of {self.planned}"
        if self.passed is None:
            return f"no target to decide: every look ({at})"
        verdict = "pass" if self.passed else "fail"
        return f"decisive {verdict} at {at}" if self.decisive else \
            f"{verdict} at the last look ({at})"

    def to_dict(self) -> dict:
        return {"looks": list(self.looks), "samples": self.samples,
                "planned_samples": self.planned, "walks": self.walks, "passed": self.passed,
                "decisive": self.decisive, "interval": list(self.interval),
                "confidence": self.confidence, "stopped": self.words,
                "interim_confidence": interim_confidence(len(self.looks)),
                "rule": SEQUENTIAL_RULE}


SEQUENTIAL_RULE = (
    "the samples are drawn in looks; at an interim look the gate stops with a pass when "
    "the Bonferroni-corrected (1 - 0.05/looks) Wilson interval of P(walk on every required "
    "incline) lies wholly at or above min_walk_probability, with a fail when it lies wholly "
    "below; at the last look it fails when the whole 95 % interval lies below")


def stop_at_look(look: int, walks: int, looks: Sequence[int], target: float | None
                 ) -> SequentialStop | None:
    """The sequential gate's decision after look ``look`` (0-based) of ``looks`` (sample
    counts, increasing), at which ``walks`` of the ``looks[look]`` samples walk on every
    required incline; None: not settled, draw the next look.

    At an interim look the interval is the two-sided Wilson interval at the corrected
    confidence :func:`interim_confidence` (1 − 0.05/4 = 0.9875, z = 2.498, for the gate's
    four looks 64, 128, 256, 512): **decisive pass** when its lower bound is >= ``target``,
    **decisive fail** when its upper bound is < ``target``. At the last look the existing
    rule of :func:`robust_criterion` applies unchanged: fail when the whole 95 % interval
    lies below ``target``, else pass. Without a target nothing is decided: every look is
    drawn.

    Why this does not loosen the criterion. Wilson intervals are nested in the
    confidence, so a decisive pass (corrected lower bound >= target) implies the 95 %
    upper bound is >= target: the existing rule passes the same samples too; likewise a
    decisive fail implies the existing rule's fail. Decisive pass is stricter than the
    final rule, which passes whenever the 95 % interval reaches the target. The risk of
    stopping is that the first samples say otherwise than all 512 would: for a design
    whose true P is at or below the target, a decisive pass needs the 98.75 % interval to
    lie wholly above the true P, nominally (1 − 0.9875)/2 = 0.00625 at each look, so at
    most 3 × 0.00625 = 0.019 over the three interim looks (Bonferroni: whatever the
    dependence between the looks). By the binomial distribution, at P = 0.9 exactly the
    chances of a decisive pass are 0.0012, 0.0031 and 0.0033 at 64, 128 and 256 samples
    (0.0076 in all, within the bound). On the fail side Wilson's interval is skewed near
    1: at P = 0.9 the chance that its corrected upper bound falls below the true P is
    0.0099, 0.0083 and 0.0091 at the three looks instead of the nominal 0.00625 (as the
    last look's 95 % rule, today's, has 0.028 instead of 0.025), so a design exactly at
    the target fails with probability at most 0.055 in all; a design 0.05 above it
    (P = 0.95) is never failed early (below 1e-5 at each look).

    The numbers at ``target`` = 0.9: 64 of 64 walking gives the corrected interval
    [0.911, 1] (64 / (64 + z²)): a decisive pass at 64; 63 of 64 gives [0.885, 0.998], not
    settled, and then 124 of 128 or more gives a lower bound >= 0.904: a pass at 128. A
    design with P ≈ 0.998 therefore stops at 64 with probability 0.998⁶⁴ = 0.88 and else
    almost always at 128: about 72 samples on average instead of 512. A decisive fail at
    64 needs 51 or fewer of 64 walking (51 gives the upper bound 0.893 < 0.9)."""
    looks = tuple(int(n) for n in looks)
    n = looks[look]
    last = look == len(looks) - 1
    if target is None:
        return SequentialStop(n, looks, int(walks), None, False, wilson_interval(walks, n),
                              CONFIDENCE) if last else None
    if not last:
        conf = interim_confidence(len(looks))
        lo, hi = wilson_interval(walks, n, conf)
        if lo >= target or hi < target:
            return SequentialStop(n, looks, int(walks), bool(lo >= target), True, (lo, hi),
                                  conf)
        return None
    lo, hi = wilson_interval(walks, n)
    return SequentialStop(n, looks, int(walks), bool(hi >= target), False, (lo, hi),
                          CONFIDENCE)


def sequential_decision(outcomes: Sequence[bool], looks: Sequence[int],
                        target: float | None) -> SequentialStop:
    """:func:`stop_at_look` over a sequence of outcomes (True: the sample walks on every
    required incline; at least ``looks[-1]`` of them): where the sequential gate stops
    and its verdict."""
    y = np.asarray(outcomes, dtype=bool)
    if y.size < looks[-1]:
        raise ValueError(f"{y.size} outcomes for looks up to {looks[-1]}")
    walks = np.cumsum(y)
    for i, n in enumerate(looks):
        stop = stop_at_look(i, int(walks[n - 1]), looks, target)
        if stop is not None:
            return stop
    raise AssertionError("the last look always decides")


def rbd_fast_importance(u: np.ndarray, y: np.ndarray, names: Sequence[str], seed: int,
                        resamples: int = SALIB_RESAMPLES) -> list[dict] | None:
    """RBD-FAST first-order indices of ``y`` (n,) on the inputs' columns ``u`` (n, d), given
    data (SALib's estimator: ``permute_outputs``, ``compute_first_order``, ``unskew_S1``;
    ranks only, so any monotone transform of ``u`` gives the same indices), sorted by
    index, largest first. Each has a 95 % interval: ± z × the standard deviation of the
    index over ``resamples`` bootstrap resamples of half the samples, SALib's scheme
    (resamples in which ``y`` is constant carry no information and are left out). None when
    ``y`` is constant or there are fewer than :data:`MIN_IMPORTANCE_SAMPLES` samples."""
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    n, d = u.shape
    if d == 0 or n < MIN_IMPORTANCE_SAMPLES or not np.ptp(y) > 0:
        return None
    harmonics = int(max(1, min(10, n // 32)))
    z = float(norm.ppf(0.5 + CONFIDENCE / 2))
    rng = np.random.default_rng(int(seed))
    half = n // 2
    idx = [rng.choice(n, size=half, replace=True) for _ in range(resamples)]
    idx = [i for i in idx if np.ptp(y[i]) > 0]

    def s1(xs: Sequence[np.ndarray], ys: Sequence[np.ndarray]) -> np.ndarray:
        # SALib's compute_first_order of each (x, y), one periodogram for all of them
        # (equal lengths): the same numbers, bit for bit, at a tenth of the time
        if not len(xs):
            return np.zeros(0)
        perm = np.stack([rbd_fast.permute_outputs(x, yy) for x, yy in zip(xs, ys)])
        _, pxx = periodogram(perm, axis=-1)
        raw = pxx[:, 1:harmonics + 1].sum(axis=1) / pxx[:, 1:].sum(axis=1)
        return rbd_fast.unskew_S1(raw, harmonics, perm.shape[1])

    out = []
    for k in range(d):
        est = float(s1([u[:, k]], [y])[0])
        boot = s1([u[i, k] for i in idx], [y[i] for i in idx])
        conf = z * float(boot.std(ddof=1)) if boot.size > 1 else math.inf
        out.append({"input": names[k], "index": est, "ci95": [est - conf, est + conf]})
    out.sort(key=lambda e: (-e["index"], e["input"]))
    return out


# ======================================================================= results
@dataclass
class RobustResult:
    """A computed (or cached) robustness result: ``doc`` is the content of ``robust.json``;
    the samples (``u`` (n, d) in (0, 1), ``delta`` (n, d) perturbations, ``walkers``,
    ``cells``) are kept when it was computed in this process."""

    doc: dict
    cached: bool = False
    seconds: float = 0.0
    u: np.ndarray | None = None
    delta: np.ndarray | None = None
    walkers: list[PlanarWalker] | None = None
    cells: list[SampleCells] | None = None

    @property
    def key(self) -> str:
        return self.doc["cache_key"]

    @property
    def all_inclines_probability(self) -> float:
        return float(self.doc["all_inclines_probability"])

    @property
    def all_inclines_ci95(self) -> tuple[float, float]:
        lo, hi = self.doc["all_inclines_ci95"]
        return float(lo), float(hi)

    @property
    def walk_probability(self) -> dict[float, float]:
        return dict(zip(self.doc["inclines_deg"], self.doc["walk_probability"]))


def _quantiles(x: Sequence[float]) -> dict | None:
    a = np.asarray([v for v in x if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return None
    q = np.quantile(a, [0.05, 0.5, 0.95])
    return {"n": int(a.size), "mean": float(a.mean()), "sd": float(a.std(ddof=1)) if a.size > 1
            else 0.0, "p05": float(q[0]), "p50": float(q[1]), "p95": float(q[2])}


def _inc_key(deg: float) -> str:
    return f"{deg:g}"


# what the weigh-first sentences call each target
_TARGET_WORDS = {
    "walk": "walking on every required incline",
    "max_abs_eigenvalue": "the worst max |lambda| on the required inclines, how close the gait "
                          "comes to losing its stability",
}
_TARGETS = {
    "walk": "walking on every required incline (1 walks, 0 does not)",
    "max_abs_eigenvalue": "the worst max |lambda| on the required inclines (how close the "
                          "gait is to losing stability; a sample that fails there without a "
                          "period-one gait counts as the largest value seen, at least 1)",
}


def min_class(n: int) -> int:
    """The fewest samples of each outcome (walks, does not) for the walk indicator to be
    the weigh-first list's target: 2 % of the samples and at least 10 (with fewer, the
    indicator's variance rests on a handful of samples)."""
    return max(10, int(math.ceil(0.02 * n)))


def stability_figure(cells: Sequence[SampleCells], required: Sequence[int]) -> np.ndarray:
    """(n,) the worst max |λ| over the ``required`` cells of each sample; a cell without a
    period-one gait counts as the largest max |λ| of all cells, at least 1 (a failure is at
    least as far from a stable gait as the stability limit)."""
    lams = [v for c in cells for j in required for v in [c.max_abs_eigenvalue[j]]
            if v is not None]
    worst = max([1.0] + lams)
    return np.array([max((worst if c.max_abs_eigenvalue[j] is None else c.max_abs_eigenvalue[j])
                         for j in required) if required else 0.0 for c in cells])


def _verb(inp: ToleranceInput) -> str:
    """What to do to pin an input down, in words."""
    k, t = inp.kind, inp.target
    one = " (each copy)" if inp.spread.correlation.value == "unit" and k.scales_mass else ""
    return {
        InputKind.MASS: f"weigh {t}{one}",
        InputKind.WEIGHED: f"weigh {t} on a finer scale",
        InputKind.WALLS: f"print and weigh one {t}",
        InputKind.INFILL: f"print and weigh one {t}",
        InputKind.FILAMENT: f"weigh a printed test part to calibrate the {t} flow",
        InputKind.POSITION: f"set and measure the position of {t}",
        InputKind.LENGTH: f"measure the {t} length (joint to joint)",
        InputKind.FOOT_RADIUS: f"measure the {t} foot radius",
        InputKind.FOOT_EPS: f"measure the {t} foot angle (eps)",
        InputKind.KNEE_STIFFNESS: "measure the knee stops' stiffness",
        InputKind.KNEE_DAMPING: "measure the knee stops' damping",
        InputKind.KNEE_HYPEREXTENSION: "measure the knee stops' angle",
        InputKind.PLANAR: f"pin down {t}",
    }[k]


def weigh_first_words(importance: Sequence[Mapping] | None, inputs: Mapping[str, ToleranceInput],
                      target: str | None, samples: int, top: int = 3) -> list[str]:
    """Plain words for the top entries of the weigh-first list (those whose interval
    excludes zero)."""
    if target is None:
        return ["every sample has the same outcome on the required inclines: no input "
                "decides it at this sample size"]
    if not importance:
        return [f"too few samples ({samples}) for the weigh-first list: it needs "
                f"{MIN_IMPORTANCE_SAMPLES}"]
    what = _TARGET_WORDS[target]
    sig = [e for e in importance if e["ci95"][0] > 0][:top]
    if not sig:
        e = importance[0]
        return [f"no input's share is distinguishable from zero with {samples} samples (the "
                f"largest, {e['input']}, explains {100 * e['index']:.0f} % of the variance of "
                f"{what}, 95 % interval {100 * e['ci95'][0]:.0f} to {100 * e['ci95'][1]:.0f} %)"]
    out = []
    for k, e in enumerate(sig):
        inp = inputs.get(e["input"])
        verb = e["input"] if inp is None else _verb(inp)
        unit = "kg" if inp is None or inp.unit == "1" else inp.unit
        spread = "" if inp is None else f" ({inp.spread.describe(unit)})"
        lead = "first" if k == 0 else "next"
        out.append(f"{verb[0].upper() + verb[1:]} {lead}: its uncertainty{spread} explains "
                   f"{100 * e['index']:.0f} % (95 % interval {100 * max(e['ci95'][0], 0):.0f} "
                   f"to {100 * e['ci95'][1]:.0f} %) of the variance of {what}.")
    return out


def _display(inp: ToleranceInput, values: np.ndarray) -> tuple[np.ndarray, str]:
    """Perturbations in a display unit: % for fractions, g, mm, deg."""
    if inp.unit == "1":
        return 100 * values, "%"
    scale, unit = DISPLAY.get(inp.unit, (1.0, inp.unit))
    return values / scale, unit


def robust_document(model: ToleranceModel, plan: InclinePlan, options: RobustOptions,
                    u: np.ndarray, delta: np.ndarray, walkers: Sequence[PlanarWalker],
                    cells: Sequence[SampleCells], key: str) -> dict:
    """The content of ``robust.json`` (see :func:`run_robust`)."""
    n = len(cells)
    walk = np.array([c.walks() for c in cells], dtype=bool).reshape(n, len(plan.column))
    rep, req = list(plan.reported), list(plan.required)
    probs, cis, counts, outcomes, metrics = [], [], [], {}, {}
    for j in rep:
        k = int(walk[:, j].sum())
        probs.append(k / n)
        cis.append(list(wilson_interval(k, n)))
        counts.append(k)
        deg = round(math.degrees(plan.column[j]), 9)
        tally: dict[str, int] = {}
        for c in cells:
            tally[c.labels[j]] = tally.get(c.labels[j], 0) + 1
        outcomes[_inc_key(deg)] = dict(sorted(tally.items()))
        metrics[_inc_key(deg)] = {
            "max_abs_eigenvalue": _quantiles([c.max_abs_eigenvalue[j] for c in cells
                                              if Outcome(c.labels[j]).walks]),
            "step_period": _quantiles([c.step_period[j] for c in cells]),
            "speed": _quantiles([c.speed[j] for c in cells])}
    all_req = walk[:, req].all(axis=1) if req else np.ones(n, dtype=bool)
    k_all = int(all_req.sum())
    # the outcome on the required inclines: walks, or the first failure from the gentlest
    req_outcome = []
    for c in cells:
        bad = [c.labels[j] for j in req if not Outcome(c.labels[j]).walks]
        req_outcome.append(bad[0] if bad else Outcome.WALKS.value)
    # the weigh-first list
    names = model.names
    target = None
    y = None
    if min(k_all, n - k_all) >= min_class(n):
        target, y = "walk", all_req.astype(float)
    elif k_all > 0:
        lam = stability_figure(cells, req)
        if np.ptp(lam) > 0:
            target, y = "max_abs_eigenvalue", lam
    importance = None if y is None else rbd_fast_importance(u, y, names, options.seed)
    by_name = {i.name: i for i in model.inputs}
    for e in importance or []:
        inp = by_name[e["input"]]
        e["description"] = inp.description
        e["kind"] = inp.kind.value
    # the planar parameters' spread
    flats = [w.to_flat() for w in walkers]
    design = model.design_walker.to_flat()
    params = {}
    for name in design:
        v = np.array([f[name] for f in flats])
        if np.ptp(v) > 0:
            q = _quantiles(v.tolist())
            params[name] = {"design": design[name], **q}
    # the scatter of the two most important inputs
    scatter = None
    if importance and len(importance) >= 1:
        axes = []
        for e in importance[:2]:
            j = names.index(e["input"])
            vals, unit = _display(model.inputs[j], delta[:, j])
            axes.append({"input": e["input"], "unit": unit, "values": vals.tolist()})
        worst = [max(c.max_abs_eigenvalue[j] for j in req)
                 if o == Outcome.WALKS.value and req else None
                 for c, o in zip(cells, req_outcome)]
        scatter = {"axes": axes, "outcome": req_outcome, "max_abs_eigenvalue": worst}
    doc = {
        "version": {"robust": ROBUST_VERSION, "maps": MAPS_VERSION},
        "cache_key": key,
        "samples": n,
        "seed": int(options.seed),
        "sampler": "Latin hypercube (scipy.stats.qmc.LatinHypercube, seeded)",
        "interval": "Wilson score, 95 %",
        "inclines_deg": plan.reported_deg,
        "required_inclines_deg": plan.required_deg,
        "column_inclines_deg": [round(math.degrees(s), 9) for s in plan.column],
        "walk_probability": probs,
        "walks": counts,
        "ci95": cis,
        "all_inclines_probability": k_all / n,
        "all_inclines_walks": k_all,
        "all_inclines_ci95": list(wilson_interval(k_all, n)),
        "outcomes": outcomes,
        "required_outcomes": {o: req_outcome.count(o) for o in sorted(set(req_outcome))},
        "metrics": metrics,
        "parameters": params,
        "importance_method": "RBD-FAST first-order index (SALib 1.6, given data, bias "
                             "corrected), 95 % bootstrap interval (half-size resamples)",
        "importance_target": None if target is None else {"name": target,
                                                          "description": _TARGETS[target]},
        "importance": importance or [],
        "weigh_first": weigh_first_words(importance, by_name, target, n),
        "scatter": scatter,
        "inputs": [i.to_dict() for i in model.inputs],
        "bom_tolerances": model.tolerances is not None,
        "tolerances_file": None if model.tolerances is None else Path(model.tolerances.path).name,
        "tolerances_sha256": None if model.tolerances is None else model.tolerances.sha256,
        "sigma": {n_: v for n_, v in model.sigma},
        "design": {"bom_sha256": model.bom.hash, "walker": design},
        "units": {"incline_deg": "deg, negative downhill", "step_period": "s",
                  "speed": "m/s along the slope", "parameters": "SI (pipeline/model.py)",
                  "inputs.spread": "fraction of nominal when relative, else the input's unit"},
        "sample_outcomes": [" ".join(c.labels[j] for j in rep) for c in cells],
    }
    return round_floats(doc)


# ======================================================================= running
def robust_key(model: ToleranceModel, plan: InclinePlan, options: RobustOptions,
               classifier_key: Mapping, stop_target: float | None = None) -> str:
    """sha256 of everything a result depends on (module docstring); a sequential run
    (``options.looks``) also depends on its looks and on the target it stops at
    (``stop_target``), so its key is never a full run's."""
    data = {"robust_version": ROBUST_VERSION, "model": model.key_data(),
            "samples": int(options.samples), "seed": int(options.seed),
            "column": list(plan.column), "reported": list(plan.reported),
            "required": list(plan.required), "classifier": dict(classifier_key)}
    if options.looks is not None:
        data["sequential"] = _sequential_key(options, stop_target)
    return digest(data)


def _sequential_key(options: RobustOptions, stop_target: float | None) -> dict:
    return {"looks": list(options.looks), "target": stop_target, "confidence": CONFIDENCE,
            "rule": SEQUENTIAL_RULE}


def classifier_key(model: ToleranceModel, options: RobustOptions) -> dict:
    """The key of the maps' classification of ``model``'s samples (without computing the
    design's seed and column)."""
    spec = KneedSpec(model.design_walker, engine=options.engine)
    return {"classifier": "maps", "spec": spec.cache_key(), "engine": spec.version(),
            "maps_version": MAPS_VERSION, "options": jsonable(options.map_options)}


def _read_result_doc(path: Path | str) -> dict | None:
    """The document of a stored ``robust.json`` (None: missing, unreadable, or without a
    ``cache_key``)."""
    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and "cache_key" in doc else None


def committed_result(path: Path | str, key: str) -> RobustResult | None:
    """The result in ``path`` (a committed ``robust.json``) when its key is ``key``."""
    doc = _read_result_doc(path)
    if doc is None or doc["cache_key"] != key:
        return None
    return RobustResult(doc, cached=True)


def _gate_fields(doc: dict, targets) -> dict:
    target = getattr(targets, "min_walk_probability", None)
    d = dict(doc)
    d["min_walk_probability"] = target
    seq = doc.get("sequential")
    if seq is not None and seq.get("passed") is not None:
        d["gate"] = {"passed": bool(seq["passed"]), "rule": seq["rule"],
                     "stopped": seq["stopped"]}
        return d
    d["gate"] = None if target is None else {
        "passed": bool(doc["all_inclines_ci95"][1] >= target),
        "rule": "fails when the whole 95 % interval of P(walk on every required incline) "
                "lies below min_walk_probability"}
    return d


def run_robust(model: ToleranceModel, targets, options: RobustOptions = RobustOptions(), *,
               executor=None, store: Store | None = None, committed: Path | None = None,
               progress: bool = False, classifier=None) -> RobustResult:
    """Sample ``model``'s inputs and classify every sample (module docstring).

    ``store`` / ``committed`` (a ``robust.json``): where a result with the same key is
    read from (and ``store`` written to). ``classifier``: anything with ``slopes`` and
    ``classify(flats, executor, progress) -> list[SampleCells]`` in place of the walker
    (tests); such results are not cached. Returns the result with the gate fields of
    ``targets`` (``min_walk_probability``) added.

    With ``options.looks`` the samples are classified look by look and the run stops as
    soon as :func:`stop_at_look` settles the gate against ``targets.min_walk_probability``:
    the document then holds the samples classified (``samples``; its estimates and the
    weigh-first list rest on them) and ``sequential`` (:meth:`SequentialStop.to_dict`:
    the looks, where and why it stopped).
    """
    t0 = time.perf_counter()
    plan = incline_plan(targets, options.inclines_deg)
    stop_target = getattr(targets, "min_walk_probability", None)
    if classifier is not None:
        plan = InclinePlan(tuple(classifier.slopes), tuple(range(len(classifier.slopes))),
                           tuple(j for j, s in enumerate(classifier.slopes)
                                 if s in set(required_slopes(targets, PATH_STEP_DEG))))
        data = {"robust_version": ROBUST_VERSION, "model": model.key_data(),
                "samples": options.samples, "seed": options.seed,
                "classifier": repr(type(classifier))}
        if options.looks is not None:
            data["sequential"] = _sequential_key(options, stop_target)
        key = digest(data)
    else:
        key = robust_key(model, plan, options, classifier_key(model, options), stop_target)
        for src in ([committed_result(committed, key)] if committed else []) + \
                ([None if store is None else store.get_json(key)]):
            doc = src.doc if isinstance(src, RobustResult) else src
            if isinstance(doc, dict) and doc.get("cache_key") == key:
                return RobustResult(_gate_fields(doc, targets), cached=True,
                                    seconds=time.perf_counter() - t0)
    u = model.sample_unit(options.samples, options.seed)
    delta = model.perturbations(u)
    walkers = model.walkers(delta)
    if classifier is None:
        classifier = MapClassifier(model.design_walker, plan.column,
                                   [plan.column[j] for j in plan.required],
                                   options.map_options, options.engine)
    flats = [w.to_flat() for w in walkers]
    if options.looks is None:
        cells = list(classifier.classify(flats, executor, progress))
        doc = robust_document(model, plan, options, u, delta, walkers, cells, key)
    else:
        cells, stop = classify_in_looks(classifier, flats, options.looks, plan.required,
                                        stop_target, executor, progress)
        n = stop.samples
        u, delta, walkers = u[:n], delta[:n], walkers[:n]
        doc = robust_document(model, plan, options, u, delta, walkers, cells, key)
        doc["sequential"] = round_floats(dict(stop.to_dict(), importance_samples=n))
        if doc["importance"]:
            doc["weigh_first"].append(
                f"(the weigh-first list rests on the {n} samples the gate drew before it "
                f"stopped, {stop.words}; `pdw robust` samples {options.samples})")
    if store is not None and isinstance(classifier, MapClassifier):
        store.put_json(key, doc)
    return RobustResult(_gate_fields(doc, targets), False, time.perf_counter() - t0, u, delta,
                        list(walkers), list(cells))


def classify_in_looks(classifier, flats: Sequence[Mapping[str, float]], looks: Sequence[int],
                      required: Sequence[int], target: float | None, executor=None,
                      progress: bool = False) -> tuple[list[SampleCells], SequentialStop]:
    """Classify ``flats`` (at least ``looks[-1]``) look by look until :func:`stop_at_look`
    settles the gate (``required``: the column indices of the required inclines): the
    cells of the samples classified (indexed from 0 in the order of ``flats``) and the
    stop."""
    cells: list[SampleCells] = []
    for i, n in enumerate(looks):
        start = len(cells)
        new = classifier.classify(flats[start:n], executor, progress)
        cells += [replace(c, index=start + j) for j, c in enumerate(new)]
        walks = sum(bool(c.walks()[list(required)].all()) if required else True
                    for c in cells)
        stop = stop_at_look(i, walks, looks, target)
        if stop is not None:
            return cells, stop
    raise AssertionError("the last look always decides")


# ======================================================================= outputs
def robust_figure_bytes(doc: Mapping) -> bytes:
    """``robust.png``: P(walk) against incline with its 95 % band (required interval shaded,
    the target dashed), and the two most important inputs as a scatter coloured by the
    outcome on the required inclines. Deterministic metadata."""
    inc = np.asarray(doc["inclines_deg"], dtype=float)
    p = np.asarray(doc["walk_probability"], dtype=float)
    ci = np.asarray(doc["ci95"], dtype=float).reshape(-1, 2)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
    ax = axes[0]
    ax.fill_between(inc, ci[:, 0], ci[:, 1], color="tab:blue", alpha=0.25, lw=0,
                    label="95 % interval (Wilson)")
    ax.plot(inc, p, "o-", color="tab:blue", label="P(walk)")
    req = doc.get("required_inclines_deg") or []
    if req:
        ax.axvspan(min(req), max(req), color="k", alpha=0.08, lw=0, label="required inclines")
    target = doc.get("min_walk_probability")
    if target is not None:
        ax.axhline(target, color="tab:red", ls="--", lw=1,
                   label=f"min_walk_probability {target:g}")
    lo, hi = doc["all_inclines_ci95"]
    ax.set_title(f"P(walk on every required incline) = {doc['all_inclines_probability']:.3f} "
                 f"[{lo:.3f}, {hi:.3f}]\n{doc['samples']} sampled robots (BOM tolerances)"
                 if doc.get("bom_tolerances") else
                 f"P(walk on every required incline) = {doc['all_inclines_probability']:.3f} "
                 f"[{lo:.3f}, {hi:.3f}]\n{doc['samples']} samples", fontsize=10)
    ax.set_xlabel("incline [deg] (negative = downhill)")
    ax.set_ylabel("P(walk)")
    ax.set_ylim(-0.02, 1.02)
    ax.invert_xaxis()
    ax.legend(loc="lower left", fontsize=8)
    ax2 = axes[1]
    sc = doc.get("scatter")
    if sc and sc.get("axes"):
        xs = sc["axes"][0]
        ys = sc["axes"][1] if len(sc["axes"]) > 1 else None
        outcome = sc["outcome"]
        kinds = sorted(set(outcome), key=lambda o: (o != Outcome.WALKS.value, o))
        colours = {Outcome.WALKS.value: "#2ca02c"}
        palette = ["#d62728", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#17becf",
                   "#bcbd22", "#1f77b4"]
        for o in kinds:
            colours.setdefault(o, palette[(len(colours) - 1) % len(palette)])
        xv = np.asarray(xs["values"], dtype=float)
        yv = np.asarray(ys["values"], dtype=float) if ys else np.zeros_like(xv)
        lam = sc.get("max_abs_eigenvalue")
        for o in kinds:
            m = np.array([x == o for x in outcome])
            label = f"{o} ({int(m.sum())})"
            if o == Outcome.WALKS.value and lam is not None:
                # walking samples coloured by how close they are to losing their gait
                v = np.array([np.nan if x is None else x for x in lam], dtype=float)[m]
                pts = ax2.scatter(xv[m], yv[m], s=12, c=v, cmap="viridis", label=label,
                                  alpha=0.9, lw=0)
                fig.colorbar(pts, ax=ax2, label="worst max |λ| on the required inclines")
            else:
                ax2.scatter(xv[m], yv[m], s=30 if o != Outcome.WALKS.value else 12,
                            color=colours[o], marker="x" if o != Outcome.WALKS.value else "o",
                            label=label, alpha=0.9, lw=1.5 if o != Outcome.WALKS.value else 0)
        ax2.set_xlabel(f"{xs['input']} [{xs['unit']}]")
        ax2.set_ylabel(f"{ys['input']} [{ys['unit']}]" if ys else "")
        ax2.legend(loc="best", fontsize=8, title="on the required inclines")
        tgt = (doc.get("importance_target") or {}).get("name", "")
        words = {"walk": "walking", "max_abs_eigenvalue": "the worst max |λ|"}.get(tgt, "")
        ax2.set_title("the two most important inputs" + (f" (for {words})" if words else ""))
    else:
        ax2.axis("off")
        ax2.text(0.5, 0.5, "no importance: the outcome does not vary", ha="center", va="center")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_robust(out_dir: Path | str, result: RobustResult) -> list[Path]:
    """Write ``robust.json`` and ``robust.png`` into ``out_dir`` together (staged: both or
    neither, one transaction); returns the paths whose content changed."""
    outputs = OutputSet(out_dir)
    outputs.put_text(ROBUST_FILE, dumps_maps_json(result.doc))
    outputs.put_bytes(ROBUST_PNG, robust_figure_bytes(result.doc))
    return outputs.commit().changed_paths


def summary_lines(doc: Mapping, top: int = 5) -> list[str]:
    """The text ``pdw robust`` prints."""
    lines = [f"{doc['samples']} samples (seed {doc['seed']}), {len(doc['inputs'])} inputs"
             + ("" if doc["bom_tolerances"] else " (no BOM tolerances)")
             + (f", --sigma {', '.join(f'{k}={v:g}' for k, v in doc['sigma'].items())}"
                if doc.get("sigma") else ""), "",
             f"{'incline':>8s}  {'P(walk)':>7s}  {'95 % interval':>15s}  outcomes"]
    req = set(doc["required_inclines_deg"])
    for d, p, ci in zip(doc["inclines_deg"], doc["walk_probability"], doc["ci95"]):
        oc = doc["outcomes"][_inc_key(d)]
        words = ", ".join(f"{k} {v}" for k, v in sorted(oc.items(), key=lambda kv: -kv[1]))
        lines.append(f"{d:7.3g}{'*' if d in req else ' '}  {p:7.3f}  [{ci[0]:.3f}, {ci[1]:.3f}]  "
                     f"{words}")
    lo, hi = doc["all_inclines_ci95"]
    lines += ["", f"P(walk on every required incline *) = {doc['all_inclines_probability']:.3f} "
                  f"[{lo:.3f}, {hi:.3f}]"]
    if doc.get("min_walk_probability") is not None:
        g = doc["gate"]
        lines.append(f"target min_walk_probability {doc['min_walk_probability']:g}: "
                     + ("pass" if g["passed"] else "FAIL (the whole interval lies below)"))
    if doc.get("importance"):
        lines += ["", f"weigh-first list ({doc['importance_target']['description']}):"]
        for e in doc["importance"][:top]:
            lines.append(f"  {e['index']:6.3f} [{e['ci95'][0]:6.3f}, {e['ci95'][1]:6.3f}]  "
                         f"{e['input']}")
    lines += [""] + [f"  {w}" for w in doc.get("weigh_first", [])]
    return lines


# ======================================================================= the gate
def robust_criterion(design, result: RobustResult, targets) -> tuple[str, str, bool | None, str]:
    """The ``pdw check`` row: (value, limit, passed, detail).

    ``passed`` is False when the whole 95 % interval of P(walk on every required incline)
    lies below ``targets.min_walk_probability`` (None when the target is not set). A
    sequential result (:func:`robust_for_check`) carries the verdict of
    :func:`stop_at_look`, which is this rule's on the samples it drew; the value then says
    how many of the planned samples were drawn and the detail why it stopped.

    Raises
    ------
    ValueError
        when ``result`` was computed for another design than ``design``.
    """
    doc = result.doc
    if doc["design"]["walker"] != round_floats(design.walker.to_flat()):
        raise ValueError("the robustness result belongs to another design (its planar "
                         "walker differs); recompute it with `pdw robust`")
    p = doc["all_inclines_probability"]
    lo, hi = doc["all_inclines_ci95"]
    seq = doc.get("sequential")
    if seq is None:
        value = f"{p:.3f} [{lo:.3f}, {hi:.3f}] ({doc['samples']} samples)"
    else:
        value = (f"{p:.3f} [{lo:.3f}, {hi:.3f}] ({seq['samples']} of {seq['planned_samples']}"
                 f" samples{', decisive' if seq['decisive'] else ''})")
    target = getattr(targets, "min_walk_probability", None)
    if target is None:
        return value, "-", None, "min_walk_probability is not set in targets.yaml"
    passed = bool(hi >= target)
    if seq is not None and seq.get("passed") is not None:
        passed = bool(seq["passed"])
    per = ", ".join(f"{d:g} deg {q:.3f}" for d, q in zip(doc["inclines_deg"],
                                                         doc["walk_probability"])
                    if d in set(doc["required_inclines_deg"]))
    bad = ", ".join(f"{k} {v}" for k, v in doc.get("required_outcomes", {}).items()
                    if k != Outcome.WALKS.value)
    detail = f"P(walk) per required incline: {per}" + (f"; failures: {bad}" if bad else "")
    if seq is not None:
        a, b = seq["interval"]
        detail = (f"stopped: {seq['stopped']} ({100 * seq['confidence']:g} % interval "
                  f"[{a:.3f}, {b:.3f}]); " + detail)
    if doc.get("weigh_first"):
        detail += f"; {doc['weigh_first'][0]}"
        if seq is not None and doc.get("importance"):
            detail += f" (from {seq['importance_samples']} samples)"
    return value, f">= {target:g} (95 % interval not below)", passed, detail


def robust_for_check(design, tolerances: Tolerances | None = None, *, bom_dir: Path | str,
                     out_dir: Path | str | None = None, executor=None,
                     store: Store | None = None, progress: bool = False,
                     looks: Sequence[int] | None = None, classifier=None) -> RobustResult:
    """The robustness result for the gate: the committed ``<out_dir>/robust.json`` or the
    cache when its key is the default run's of the design (seconds), or a cached full run
    of the default samples on the required inclines; else the required inclines only,
    sampled sequentially (:func:`stop_at_look`, ``looks``: default :func:`gate_looks` of
    the default samples) with the default seed, and cached under the sequential run's own
    key. ``classifier``: as :func:`run_robust`'s (tests; neither cached nor read)."""
    if tolerances is None:
        tolerances = load_tolerances(default_tolerances_path(bom_dir), design.bom)
    model = tolerance_model(design, tolerances)
    targets = design.bom.targets
    store = store if store is not None else Store("robust")
    req = tuple(round(math.degrees(s), 9) for s in required_slopes(targets, PATH_STEP_DEG))
    full = RobustOptions(inclines_deg=req)
    if classifier is None:
        key = _default_key_of(model, targets)
        full_key = robust_key(model, incline_plan(targets, req), full,
                              classifier_key(model, full))
        committed = None if out_dir is None else Path(out_dir) / ROBUST_FILE
        for hit, want in ((committed_result(committed, key) if committed else None, key),
                          (store.get_json(key), key), (store.get_json(full_key), full_key)):
            doc = hit.doc if isinstance(hit, RobustResult) else hit
            if isinstance(doc, dict) and doc.get("cache_key") == want:
                return RobustResult(_gate_fields(doc, targets), cached=True)
    looks = tuple(looks) if looks is not None else gate_looks(full.samples)
    return run_robust(model, targets, replace(full, looks=looks), executor=executor,
                      store=store, progress=progress, classifier=classifier)


# ======================================================================= the report
def default_key(design, tolerances: Tolerances | None = None,
                bom_dir: Path | str | None = None) -> str:
    """The key of ``pdw robust``'s default run (512 samples, seed 0, default inclines) of
    ``design`` with the tolerances of ``<bom_dir>/tolerances.yaml``."""
    if tolerances is None:
        bom_dir = bom_dir if bom_dir is not None else Path(design.bom.source_files[0]).parent
        tolerances = load_tolerances(default_tolerances_path(bom_dir), design.bom)
    return _default_key_of(tolerance_model(design, tolerances), design.bom.targets)


def _default_key_of(model: ToleranceModel, targets) -> str:
    """:func:`default_key` of an already built tolerance model."""
    opts = RobustOptions()
    return robust_key(model, incline_plan(targets, None), opts, classifier_key(model, opts))


def stored_result(design, out_dir: Path | str, bom_dir: Path | str | None = None
                  ) -> tuple[RobustResult | None, bool]:
    """``(<out_dir>/robust.json or None, fresh)``: fresh when it is the default run of this
    design with its BOM's tolerances (never computed here; for the report)."""
    doc = _read_result_doc(Path(out_dir) / ROBUST_FILE)
    if doc is None:
        return None, False
    return RobustResult(doc, cached=True), doc["cache_key"] == default_key(design, None, bom_dir)


def report_section(result: RobustResult | Mapping) -> tuple[dict, bytes]:
    """Data and PNG (:func:`robust_figure_bytes`) of the report's robustness section
    (:func:`report_data`)."""
    return report_data(result), robust_figure_bytes(result_doc(result))


def result_doc(result: RobustResult | Mapping) -> dict:
    """The stored document of ``result``."""
    return result.doc if isinstance(result, RobustResult) else dict(result)


def report_data(result: RobustResult | Mapping) -> dict:
    """The data of the report's robustness section: per-incline rows, P(walk on every
    required incline) with its interval, the target and verdict, the weigh-first list
    (plain words and the top ten indices), the inputs and their sources."""
    doc = result_doc(result)
    rows = []
    req = set(doc["required_inclines_deg"])
    for d, p, ci, k in zip(doc["inclines_deg"], doc["walk_probability"], doc["ci95"],
                           doc["walks"]):
        oc = doc["outcomes"][_inc_key(d)]
        rows.append({"incline_deg": d, "required": d in req, "walk_probability": p,
                     "ci95": ci, "walks": k,
                     "failures": ", ".join(f"{o} {c}" for o, c in sorted(oc.items())
                                           if o != Outcome.WALKS.value)})
    gate = doc.get("gate")
    data = {
        "available": True, "samples": doc["samples"], "seed": doc["seed"],
        "rows": rows,
        "all_inclines_probability": doc["all_inclines_probability"],
        "all_inclines_ci95": doc["all_inclines_ci95"],
        "min_walk_probability": doc.get("min_walk_probability"),
        "passed": None if gate is None else gate["passed"],
        "weigh_first": doc.get("weigh_first", []),
        "importance_target": doc.get("importance_target"),
        "importance": doc.get("importance", [])[:10],
        "inputs": [{"name": i["name"], "distribution": i["distribution"],
                    "standard_deviation": i["standard_deviation"], "relative": i["relative"],
                    "unit": i["unit"], "correlation": i["correlation"], "source": i["source"]}
                   for i in doc["inputs"]],
        "cache_key": doc["cache_key"],
    }
    return data


# ======================================================================= tuning
@dataclass
class RobustTuneResult(TuneResult):
    """A :class:`pipeline.stability.tune.TuneResult` of the robust objective, with the
    probabilities before and after (same samples: common random numbers) and the number
    of candidates evaluated. ``cost_*`` = −P(walk on every required incline)."""

    probability_before: float = 0.0
    probability_after: float = 0.0
    ci95_after: tuple[float, float] = (0.0, 0.0)
    evaluations: int = 0


def robust_score(result: RobustResult) -> tuple[float, float, float]:
    """What the robust tuning maximises, in order: P(walk on every required incline), the
    mean share of required inclines walked, and minus the median worst max |λ| there."""
    doc = result.doc
    req = set(doc["required_inclines_deg"])
    share = float(np.mean([p for d, p in zip(doc["inclines_deg"], doc["walk_probability"])
                           if d in req]))
    lam = [doc["metrics"][_inc_key(d)]["max_abs_eigenvalue"] for d in doc["required_inclines_deg"]]
    worst = max((m["p50"] for m in lam if m is not None), default=1.0)
    return doc["all_inclines_probability"], share, -worst


def tune_robust(design, tolerances: Tolerances | None, targets=None, *, samples: int = 64,
                seed: int = DEFAULT_SEED, max_evals: int = 20, initial_step_mm: float = 10.0,
                sigma: Sequence[tuple[str, float]] = (), executor=None,
                progress: bool = False, evaluate: Callable[[Bom], RobustResult] | None = None
                ) -> RobustTuneResult:
    """Move the adjustable positions within their limits to maximise :func:`robust_score`
    on the required inclines (bounded compass search, as ``tune.tune_margin``).

    Every candidate is sampled with the same points (``samples``, ``seed``: common random
    numbers), so two candidates differ by their positions, not by their samples.
    ``evaluate(bom) -> RobustResult`` replaces the sampling and classification (tests).
    """
    targets = targets if targets is not None else design.bom.targets
    req = tuple(round(math.degrees(s), 9) for s in required_slopes(targets, PATH_STEP_DEG))
    opts = RobustOptions(samples=samples, seed=seed, inclines_deg=req)
    adj = adjustables(design.bom)
    lo = np.array([a.min_m for a in adj])
    hi = np.array([a.max_m for a in adj])
    x0 = np.clip(np.array([a.coord_m for a in adj]), lo, hi)
    names0: list[str] = []

    def run(bom: Bom) -> RobustResult:
        if evaluate is not None:
            return evaluate(bom)
        model = tolerance_model(design, tolerances, sigma, bom=bom)
        if names0 and model.names != names0:
            raise RuntimeError("a moved design changed the sampled inputs")
        names0[:] = model.names
        return run_robust(model, targets, opts, executor=executor, progress=progress)

    def walker_of(bom: Bom) -> PlanarWalker:
        return tolerance_model(design, None, bom=bom).design_walker

    r0 = run(moved_bom(design.bom, adj, x0))
    best_x, best, best_r = x0, robust_score(r0), r0
    evals = 1
    step = initial_step_mm * 1e-3
    while evals < max_evals and step >= 1e-4:
        improved = False
        for i in range(len(adj)):
            for sgn in (1, -1):
                if evals >= max_evals:
                    break
                xt = best_x.copy()
                xt[i] = np.clip(round_mm((xt[i] + sgn * step) * 1e3) * 1e-3, lo[i], hi[i])
                if xt[i] == best_x[i]:
                    continue
                rt = run(moved_bom(design.bom, adj, xt))
                evals += 1
                st = robust_score(rt)
                if st > best:
                    best_x, best, best_r, improved = xt, st, rt, True
                    break
        if not improved:
            step /= 2
    w0 = walker_of(moved_bom(design.bom, adj, x0))
    w1 = walker_of(moved_bom(design.bom, adj, best_x))
    p0, p1 = r0.all_inclines_probability, best_r.all_inclines_probability
    return RobustTuneResult(adj, x0, best_x, w0, w1, Objective.ROBUST, -p0, -p1,
                            probability_before=p0, probability_after=p1,
                            ci95_after=best_r.all_inclines_ci95, evaluations=evals)


__all__ = ["CHUNK", "classifier_key", "classify_in_looks", "classify_sample",
           "committed_result", "default_inclines_deg", "default_key", "DEFAULT_SAMPLES",
           "DEFAULT_SEED", "FIRST_LOOK", "gate_looks", "guess_at_stops", "incline_plan",
           "InclinePlan", "interim_confidence", "knee_stop_shift", "MapClassifier",
           "min_class", "PATH_STEP_DEG", "rbd_fast_importance", "report_data", "report_section", "result_doc",
           "robust_criterion", "robust_document", "robust_figure_bytes", "ROBUST_FILE",
           "robust_for_check", "robust_key", "ROBUST_PNG", "robust_score",
           "ROBUST_VERSION", "RobustOptions", "RobustResult", "RobustTuneResult",
           "run_robust", "run_sample_job", "SampleCells", "SampleJob",
           "sequential_decision", "SEQUENTIAL_RULE", "SequentialStop", "stop_at_look",
           "stored_result", "summary_lines", "trailing_clearance", "tune_robust",
           "weigh_first_words", "wilson_interval", "write_robust"]

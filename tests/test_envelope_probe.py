"""The margin search's probe (``envelope.Prober``) on Garcia's simplest walker, whose
stable period-one gait exists for 0 < γ < 0.0151 (Garcia et al. 1998): with the slope
shifted by c, the probe at slopes γ ∈ {0.004, 0.008} must pass iff both 0 < γ + c < 0.0151,
also for values far from the known ones (direct Newton and the continuation retry)."""

import math

import numpy as np
import pytest

from pipeline.stability.envelope import MarginJob, Prober, margin_from_mask, run_margin_job
from pipeline.stability.maps import MapOptions, classify_slopes
from simplest_spec import SimplestSpec
from pipeline.dynamics.outcomes import Outcome, StepResult

SLOPES = (0.004, 0.008)
OPTS = MapOptions(confirm_steps=6)


@pytest.fixture(scope="module")
def prober():
    spec = SimplestSpec()
    gaits, cells = classify_slopes(spec.model(), SLOPES, [(1, spec.guess(0.008))], spec.guess,
                                   OPTS)
    assert all(c.walks for c in cells)
    return Prober(spec, "slope_offset", SLOPES, OPTS, [(j, g.state) for j, g in enumerate(gaits)])


@pytest.mark.parametrize("c, ok", [(-0.0025, True), (0.003, True), (0.0062, True),
                                   (-0.006, False), (0.009, False)])
def test_probe_matches_the_published_stable_range(prober, c, ok):
    r = prober(c)
    assert r.ok is ok, (c, r)
    if not ok:
        # names the failing incline: γ = 0.004 fails first below, γ = 0.008 first above
        deg = 0.229 if c < 0 else 0.458      # degrees(0.004), degrees(0.008)
        assert f"{deg:.3g} deg" in r.reason, r.reason


@pytest.mark.slow
def test_a_side_ending_at_the_physical_bound_without_failure_does_not_limit():
    """A parameter that cannot go lower (e.g. I_H ≥ 0) near its bound: the walker still
    walks at the bound, so the margin is the distance above (0.0151 − 0.008 here)."""
    spec = SimplestSpec()
    gaits, _ = classify_slopes(spec.model(), SLOPES, [(1, spec.guess(0.008))], spec.guess, OPTS)
    seeds = [(j, g.state) for j, g in enumerate(gaits)]
    job = MarginJob(spec, "slope_offset", "rad", 0.0, 0.02, 0.002, SLOPES, seeds, OPTS,
                    -0.001, 4e-4)   # "physical" bound 0.001 below the design
    m = run_margin_job(job)
    assert m.below == pytest.approx(0.001) and not m.below_found and m.below_at_bound
    assert m.margin == pytest.approx(0.0151 - 0.008, abs=6e-4) and m.passed
    assert m.margin_found
    # the same from a map grid that starts at the bound; a failure below still counts
    values = [0.0, 0.001, 0.002, 0.003, 0.004]
    ok = [True, True, True, True, False]
    mm = margin_from_mask("p", "kg", values, ok, 0.001, 0.02, 0.002, below_bounded=True)
    assert mm.margin == pytest.approx(0.003) and mm.below_at_bound and mm.passed
    ok[0] = False
    mf = margin_from_mask("p", "kg", values, ok, 0.001, 0.02, 0.002, below_bounded=True)
    assert mf.margin == pytest.approx(0.001) and not mf.below_at_bound and not mf.passed


class _Fold:
    """1-D map P(x) = x + (v + γ − x²)/2: the fixed point √(v + γ) (multiplier 1 − √(v + γ),
    stable) exists only for v + γ > 0 — a fold at v = −γ; far states fall."""

    state_names = ("x",)
    symmetric = True
    n_trivial_multipliers = 0

    def __init__(self, v, counter):
        self.v, self.counter = v, counter

    def step(self, x0, slope, *, stance="outer", record=False):
        self.counter[0] += 1
        x = float(x0[0])
        if abs(x) > 5:
            return StepResult(Outcome.FALL, None, 1.0)
        return StepResult(Outcome.STEP, np.array([x + 0.5 * (self.v + slope - x * x)]), 1.0,
                          {"step_length": 0.5})


class _FoldSpec(SimplestSpec):
    PARAMETERS = {"v": 0.0}

    def __init__(self):
        self.counter = [0]

    def model(self, assign=None):
        return _Fold((assign or {}).get("v", 0.0), self.counter)

    def guess(self, slope):
        return np.array([math.sqrt(slope)])


def test_retry_stops_halving_at_the_resolution():
    """A probe past a fold (no gait) is retried by continuation, whose steps halve down to
    ``resolution`` and not below: the same verdicts as the finest search (the fold at
    v = −0.004 for the inclines 0.004, 0.008), with fewer stride maps."""
    def run(resolution):
        spec = _FoldSpec()
        gaits, cells = classify_slopes(spec.model(), SLOPES, [(1, spec.guess(0.008))],
                                       spec.guess, OPTS)
        assert all(c.walks for c in cells)
        p = Prober(spec, "v", SLOPES, OPTS, [(j, g.state) for j, g in enumerate(gaits)],
                   resolution)
        spec.counter[0] = 0
        return [p(v).ok for v in (-0.0035, -0.0045, -0.0041)], spec.counter[0]

    full, n_full = run(0.0)
    coarse, n_coarse = run(2e-4)
    assert full == coarse == [True, False, False]
    assert n_coarse < 0.8 * n_full

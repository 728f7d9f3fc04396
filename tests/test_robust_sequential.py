"""Tests of the sequential gate of pipeline/stability/robust.py: the stopping rule on
synthetic outcome sequences (where it stops, the final rule, monotonicity, its error rates
and sample counts by simulation), the sequential run's document and cache key with a toy
classifier, and the gate of an edited real design (slow)."""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from SALib.analyze import rbd_fast
from scipy.stats import binom

from pipeline.cli import main
from pipeline.core.executors import make_executor
from pipeline.core.store import Store
from pipeline.design.build import compute
from pipeline.design.tolerances import default_tolerances_path, load_tolerances, tolerance_model
from pipeline.stability.envelope import ROBUST_CRITERION, required_slopes
from pipeline.stability.robust import (CONFIDENCE, DEFAULT_SAMPLES, MIN_IMPORTANCE_SAMPLES,
                                       RobustOptions, SampleCells, classifier_key,
                                       default_key, gate_looks, incline_plan,
                                       interim_confidence, rbd_fast_importance,
                                       robust_criterion, robust_for_check, robust_key,
                                       run_robust, sequential_decision, stop_at_look,
                                       wilson_interval)

REPO = Path(__file__).resolve().parents[1]
LOOKS = (64, 128, 256, 512)
TARGET = 0.9
# the Bonferroni bound of a wrong interim decision: (1 - 0.95) / 2 per look, / 4 looks,
# over the three interim looks
INTERIM_BOUND = 3 * (1 - CONFIDENCE) / 2 / len(LOOKS)


def every(k: int, n: int = 512) -> np.ndarray:
    """n outcomes with a failure at every k-th sample (indices k-1, 2k-1, ...)."""
    y = np.ones(n, dtype=bool)
    y[k - 1::k] = False
    return y


# ======================================================================= the rule
def test_gate_looks_double_from_64_to_the_samples():
    assert gate_looks() == LOOKS and gate_looks(DEFAULT_SAMPLES) == LOOKS
    assert gate_looks(100) == (64, 100) and gate_looks(64) == (64,) and gate_looks(8) == (8,)
    assert interim_confidence(4) == pytest.approx(0.9875)


def test_all_walking_is_a_decisive_pass_at_the_first_look():
    stop = sequential_decision(np.ones(512, dtype=bool), LOOKS, TARGET)
    lo, hi = wilson_interval(64, 64, 0.9875)
    assert lo == pytest.approx(64 / (64 + 2.4977 ** 2), abs=1e-4) and lo >= TARGET
    assert (stop.samples, stop.passed, stop.decisive) == (64, True, True)
    assert stop.interval == pytest.approx((lo, hi)) and stop.confidence == 0.9875
    assert stop.words == "decisive pass at 64 of 512"


def test_one_early_failure_is_settled_at_the_second_look():
    y = np.ones(512, dtype=bool)
    y[10] = False                           # 63 of 64: corrected interval [0.885, 0.998]
    stop = sequential_decision(y, LOOKS, TARGET)
    assert wilson_interval(63, 64, 0.9875)[0] < TARGET
    assert (stop.samples, stop.walks, stop.passed, stop.decisive) == (128, 127, True, True)
    assert stop.words == "decisive pass at 128 of 512"


def test_a_clearly_failing_design_is_a_decisive_fail_at_the_first_look():
    y = every(4)                            # 48 of 64 walk: corrected upper bound 0.859
    stop = sequential_decision(y, LOOKS, TARGET)
    assert (stop.samples, stop.walks, stop.passed, stop.decisive) == (64, 48, False, True)
    assert stop.interval[1] < TARGET and stop.words == "decisive fail at 64 of 512"
    # the last number of walks at 64 that is decisive: 51 (upper bound 0.893), not 52
    assert stop_at_look(0, 51, LOOKS, TARGET).passed is False
    assert stop_at_look(0, 52, LOOKS, TARGET) is None


@pytest.mark.parametrize("k, passed", [(10, True), (7, False)])
def test_undecided_runs_to_the_last_look_and_applies_the_final_rule(k, passed):
    """P = 0.9 and 0.857: no interim look settles it; at 512 the whole 95 % interval
    below the target fails (the existing rule of robust_criterion), else passes."""
    y = every(k)
    walks = np.cumsum(y)
    for i, n in enumerate(LOOKS[:-1]):
        assert stop_at_look(i, int(walks[n - 1]), LOOKS, TARGET) is None
    stop = sequential_decision(y, LOOKS, TARGET)
    k512 = int(y.sum())
    assert (stop.samples, stop.walks, stop.decisive) == (512, k512, False)
    assert stop.passed is passed and stop.passed == (wilson_interval(k512, 512)[1] >= TARGET)
    assert stop.confidence == CONFIDENCE
    assert stop.words == f"{'pass' if passed else 'fail'} at the last look (512 of 512)"


def test_without_a_target_every_look_is_drawn():
    stop = sequential_decision(np.ones(512, dtype=bool), LOOKS, None)
    assert stop.samples == 512 and stop.passed is None
    assert stop_at_look(0, 64, LOOKS, None) is None


def test_too_few_outcomes_is_an_error():
    with pytest.raises(ValueError, match="100 outcomes for looks up to 512"):
        sequential_decision(np.ones(100, dtype=bool), LOOKS, TARGET)


def test_the_decision_is_monotone_in_the_outcomes():
    """More samples walking never turns a pass into a fail."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(400):
        p = rng.uniform(0.8, 1.0)
        y = rng.random(512) < p
        better = y | (rng.random(512) < 0.05)
        a, b = sequential_decision(y, LOOKS, TARGET), sequential_decision(better, LOOKS, TARGET)
        assert b.passed >= a.passed
        checked += a.passed != b.passed
    assert checked > 0          # some pairs did cross from fail to pass


def simulate(p: float, runs: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """((passed, decisive, full), samples, walks) of ``runs`` seeded sequences of
    Bernoulli(p) outcomes: the sequential verdict, whether it stopped at an interim look,
    the existing rule's verdict on all 512 samples, the samples used, and the walking
    counts at the looks."""
    rng = np.random.default_rng(seed)
    steps = np.diff((0,) + LOOKS)
    walks = np.cumsum(rng.binomial(steps, p, size=(runs, len(LOOKS))), axis=1)
    passed = np.zeros(runs, dtype=bool)
    decisive = np.zeros(runs, dtype=bool)
    samples = np.zeros(runs, dtype=int)
    full = np.array([wilson_interval(int(k), 512)[1] >= TARGET for k in walks[:, -1]])
    for r in range(runs):
        for i in range(len(LOOKS)):
            stop = stop_at_look(i, int(walks[r, i]), LOOKS, TARGET)
            if stop is not None:
                passed[r], decisive[r], samples[r] = stop.passed, stop.decisive, stop.samples
                break
    return np.stack([passed, decisive, full]), samples, walks


@pytest.mark.parametrize("p", [TARGET - 0.05, TARGET])
def test_simulated_early_passes_below_the_target_are_within_the_bonferroni_bound(p):
    """A design with P at or below the target passes at an interim look in at most
    3 x 0.00625 of 20,000 simulated sequences."""
    (passed, decisive, full), samples, _ = simulate(p, 20_000, seed=11)
    early_pass = float(np.mean(passed & decisive))
    assert early_pass <= INTERIM_BOUND
    if p < TARGET:
        # and the sequential verdict passes no more often than the full rule plus the bound
        assert np.mean(passed) <= np.mean(full) + INTERIM_BOUND
        assert np.mean(passed & ~full) <= INTERIM_BOUND


def test_simulated_fails_above_the_target_are_within_the_bonferroni_bound():
    (passed, decisive, full), samples, _ = simulate(TARGET + 0.05, 20_000, seed=12)
    assert float(np.mean(~passed & decisive)) <= INTERIM_BOUND
    assert float(np.mean(~passed)) <= INTERIM_BOUND + (1 - CONFIDENCE) / 2
    assert np.mean(~passed & full) <= INTERIM_BOUND


def test_simulated_fails_at_the_target_are_within_the_binomial_union_bound():
    """At P = target exactly, Wilson's skew near 1 makes each interim fail a little more
    likely than the nominal 0.00625 (stop_at_look's docstring): the simulated rate of
    early fails is within the union of the exact binomial chances of the looks' fail
    thresholds, which the docstring quotes."""
    per_look = []
    for i, n in enumerate(LOOKS[:-1]):
        worst = max(k for k in range(n + 1)
                    if (s := stop_at_look(i, k, LOOKS, TARGET)) is not None and not s.passed)
        per_look.append(binom.cdf(worst, n, TARGET))
    assert per_look == pytest.approx([0.0099, 0.0083, 0.0091], abs=5e-5)
    (passed, decisive, full), _, _ = simulate(TARGET, 20_000, seed=12)
    bound = sum(per_look)
    early_fail = float(np.mean(~passed & decisive))
    assert early_fail <= bound + 3 * math.sqrt(bound / 20_000)
    last = binom.cdf(max(k for k in range(513) if wilson_interval(k, 512)[1] < TARGET),
                     512, TARGET)
    assert float(np.mean(~passed)) <= bound + last + 3 * math.sqrt((bound + last) / 20_000)


def test_a_design_at_p_0998_uses_far_fewer_than_512_samples():
    (passed, decisive, _), samples, _ = simulate(0.998, 20_000, seed=13)
    assert passed.all() and decisive.all()
    share64 = float(np.mean(samples == 64))
    assert share64 == pytest.approx(0.998 ** 64, abs=0.01)
    assert np.mean(samples) < 80 and samples.max() <= 256


# ======================================================================= the run (toy)
class ThresholdToy:
    """Walks on every slope iff the standardised m_U perturbation (``sigma`` [kg]) is
    below ``t``."""

    def __init__(self, design, sigma, t, slopes):
        self.m0 = design.to_flat()["outer.m_U"]
        self.sigma, self.t = sigma, t
        self.slopes = tuple(slopes)
        self.calls: list[int] = []

    def classify(self, flats, executor=None, progress=False):
        self.calls.append(len(flats))
        out = []
        for i, f in enumerate(flats):
            z = (f["outer.m_U"] - self.m0) / self.sigma
            ok = z < self.t
            n = len(self.slopes)
            out.append(SampleCells(i, ["walks" if ok else "fall"] * n,
                                   [0.5 + 0.01 * z if ok else None] * n,
                                   [0.4 if ok else None] * n, [0.3 if ok else None] * n))
        return out


SIGMA = 0.01     # kg, the toy's m_U standard deviation (--sigma m_U=0.01)


@pytest.fixture(scope="module")
def toy_model(built):
    return tolerance_model(built, None, [("m_U", SIGMA), ("k", 40.0)])


def toy(built, t):
    return ThresholdToy(built.walker, SIGMA, t, required_slopes(built.bom.targets, 0.5))


def test_a_passing_toy_stops_at_64_and_says_so(built, toy_model):
    targets = built.bom.targets
    c = toy(built, 10.0)                     # every sample walks
    r = run_robust(toy_model, targets, RobustOptions(looks=LOOKS), classifier=c)
    doc = r.doc
    assert c.calls == [64] and doc["samples"] == 64 and len(r.cells) == 64
    assert [x.index for x in r.cells] == list(range(64))
    seq = doc["sequential"]
    assert seq["stopped"] == "decisive pass at 64 of 512" and seq["planned_samples"] == 512
    assert seq["samples"] == 64 and seq["importance_samples"] == 64 and seq["passed"] is True
    assert doc["gate"]["passed"] is True and doc["gate"]["stopped"] == seq["stopped"]
    assert doc["all_inclines_ci95"] == pytest.approx(list(wilson_interval(64, 64)))
    # the weigh-first list is computed on the 64 samples and says so
    assert doc["importance"] and doc["importance_target"]["name"] == "max_abs_eigenvalue"
    assert doc["importance"][0]["input"] == "sigma:m_U"
    assert "rests on the 64 samples" in doc["weigh_first"][-1]
    value, limit, passed, detail = robust_criterion(built, r, targets)
    assert passed is True and "(64 of 512 samples, decisive)" in value
    assert detail.startswith("stopped: decisive pass at 64 of 512 (98.75 % interval [0.911, 1.000])")
    assert "(from 64 samples)" in detail


def test_a_failing_toy_is_a_decisive_fail_and_the_samples_are_the_full_runs(built, toy_model):
    targets = built.bom.targets
    r = run_robust(toy_model, targets, RobustOptions(looks=LOOKS), classifier=toy(built, 0.0))
    assert r.doc["sequential"]["stopped"] == "decisive fail at 64 of 512"
    assert robust_criterion(built, r, targets)[2] is False
    full = run_robust(toy_model, targets, RobustOptions(), classifier=toy(built, 0.0))
    # the looks are the first rows of the full run's Latin hypercube
    assert np.array_equal(r.u, full.u[:64]) and r.doc["sample_outcomes"] == \
        full.doc["sample_outcomes"][:64]
    assert "sequential" not in full.doc and full.doc["samples"] == 512


def test_an_undecided_toy_runs_every_look(built, toy_model):
    """P(walk) = Phi(1.28) = 0.9 (the target): every look is drawn."""
    targets = built.bom.targets
    c = toy(built, 1.2816)
    r = run_robust(toy_model, targets, RobustOptions(looks=LOOKS), classifier=c)
    assert c.calls == [64, 64, 128, 256] and r.doc["samples"] == 512
    assert r.doc["sequential"]["decisive"] is False
    full = run_robust(toy_model, targets, RobustOptions(), classifier=toy(built, 1.2816))
    assert r.doc["all_inclines_walks"] == full.doc["all_inclines_walks"]
    assert r.doc["gate"]["passed"] == full.doc["gate"]["passed"]


def test_the_sequential_key_is_its_own_and_the_default_key_unchanged(built):
    """The gate's sequential run has a key of its own (looks and target in it), the full
    run's key (and the committed robust.json's) is as before."""
    targets = built.bom.targets
    m = tolerance_model(built, None)
    req = tuple(round(math.degrees(s), 9) for s in required_slopes(targets, 0.5))
    opts = RobustOptions(inclines_deg=req)
    plan = incline_plan(targets, req)
    ck = classifier_key(m, opts)
    full = robust_key(m, plan, opts, ck)
    seq = robust_key(m, plan, replace(opts, looks=LOOKS), ck, 0.9)
    assert seq != full and seq != robust_key(m, plan, replace(opts, looks=LOOKS), ck, 0.95)
    assert robust_key(m, plan, opts, ck, 0.9) == full        # the target is not in a full key
    committed = json.loads((REPO / "generated" / "robust.json").read_text())
    assert default_key(built, bom_dir=REPO / "bom") == committed["cache_key"]


def test_robust_options_reject_bad_looks():
    for looks in [(), (64, 64, 512), (128, 64, 512), (64, 128), (0, 512), (64.0, 512),
                  (True, 512)]:
        with pytest.raises(ValueError, match="looks must be increasing"):
            RobustOptions(looks=looks)


def test_the_gate_prefers_a_cached_full_run_of_the_required_inclines(tmp_path, built,
                                                                     toy_model):
    """A full 512-sample run of the required inclines already in the store is taken as it
    is (no sample classified, no sequential run)."""
    targets = built.bom.targets
    tol = load_tolerances(default_tolerances_path(REPO / "bom"), built.bom)
    m = tolerance_model(built, tol)
    req = tuple(round(math.degrees(s), 9) for s in required_slopes(targets, 0.5))
    opts = RobustOptions(inclines_deg=req)
    key = robust_key(m, incline_plan(targets, req), opts, classifier_key(m, opts))
    store = Store("robust", tmp_path)
    fake = run_robust(toy_model, targets, RobustOptions(samples=8), classifier=toy(built, 9))
    store.put_json(key, dict(fake.doc, cache_key=key))
    got = robust_for_check(built, tol, bom_dir=REPO / "bom", store=store)
    assert got.cached and got.key == key and got.doc["samples"] == 8


# ======================================================================= the real design
@pytest.fixture(scope="module")
def edited_bom(tmp_path_factory):
    """bom/ with the hip weight 10 % heavier (a mass-only edit)."""
    d = tmp_path_factory.mktemp("edited") / "bom"
    shutil.copytree(REPO / "bom", d)
    p = d / "bought.yaml"
    text, n = re.subn(r"^(  hip_weight:(?:\n    .*)*?\n    mass_g: )797$", r"\g<1>876.7",
                      p.read_text(), count=1, flags=re.M)
    assert n == 1
    p.write_text(text)
    return d


@pytest.mark.slow
def test_an_edited_real_design_stops_at_a_decisive_look(tmp_path, edited_bom):
    """The edited design (P(walk) about 0.98) stops before 512 samples with a decisive pass:
    at 64 exactly when all 64 walk (63 of 64 is not decisive), later only after a failure."""
    design = compute(edited_bom, progress=False)
    assert default_key(design, bom_dir=edited_bom) != default_key(
        compute(REPO / "bom", progress=False), bom_dir=REPO / "bom")
    with make_executor("local", 2) as ex:
        r = robust_for_check(design, bom_dir=edited_bom, out_dir=tmp_path, executor=ex,
                             store=Store("robust", tmp_path / "cache"))
    doc = r.doc
    n = doc["samples"]
    assert not r.cached and n in (64, 128, 256)
    assert (n == 64) == (doc["all_inclines_walks"] == n)
    assert doc["sequential"]["stopped"] == f"decisive pass at {n} of 512"
    assert robust_criterion(design, r, design.bom.targets)[2] is True
    # cached under its own key: the second call classifies nothing
    again = robust_for_check(design, bom_dir=edited_bom, out_dir=tmp_path,
                             store=Store("robust", tmp_path / "cache"))
    assert again.cached and again.key == r.key and again.doc["sequential"] == doc["sequential"]


@pytest.mark.slow
def test_check_json_of_an_edited_design_says_how_many_samples(capsys, edited_bom, tmp_path,
                                                              monkeypatch):
    # a cache that knows the parts and the unit-load stress solutions, nothing of the edit
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path / "cache"))
    for kind in ("parts", "stress"):
        shutil.copytree(REPO / ".cache" / "pdw" / kind, tmp_path / "cache" / kind)
    rc = main(["check", "--bom", str(edited_bom), "--json", "--only", "k", "--jobs", "2"])
    doc = json.loads(capsys.readouterr().out)
    row = next(c for c in doc["criteria"] if c["criterion"] == ROBUST_CRITERION)
    n = re.search(r"\((\d+) of 512 samples, decisive\)", row["value"])
    assert n and int(n[1]) in (64, 128, 256), row["value"]
    assert row["detail"].startswith(f"stopped: decisive pass at {n[1]} of 512")
    assert row["passed"] is True and rc in (0, 1)


# ======================================================================= the importance
def test_rbd_fast_of_the_gates_64_samples_is_salibs_estimator_bit_for_bit():
    """The weigh-first indices (one periodogram for all bootstrap resamples) are SALib's
    per-vector estimate exactly, at the gate's 64 samples and at 512; fewer than
    MIN_IMPORTANCE_SAMPLES give none."""
    rng = np.random.default_rng(8)
    for n in (64, 512):
        u = rng.random((n, 4))
        y = u[:, 2] + 0.2 * rng.random(n)
        got = rbd_fast_importance(u, y, ["a", "b", "c", "d"], seed=0)
        harmonics = max(1, min(10, n // 32))
        for e in got:
            k = "abcd".index(e["input"])
            raw = rbd_fast.compute_first_order(rbd_fast.permute_outputs(u[:, k], y), harmonics)
            assert e["index"] == float(rbd_fast.unskew_S1(raw, harmonics, n))
        assert got[0]["input"] == "c" and got[0]["ci95"][0] > 0
    assert rbd_fast_importance(u[:MIN_IMPORTANCE_SAMPLES - 1], y[:MIN_IMPORTANCE_SAMPLES - 1],
                               list("abcd"), seed=0) is None

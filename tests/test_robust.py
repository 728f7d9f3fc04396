"""Tests of pipeline/stability/robust.py and ``pdw robust``: the estimators against an
analytic toy walker, P(walk) against an independent result (the committed stability map),
zero tolerances, determinism, the gate, tuning with common random numbers, bad input."""

from __future__ import annotations

import json
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import norm, truncnorm

from pipeline.cli import main
from pipeline.core.store import Store
from pipeline.design.tolerances import tolerance_model, zero_tolerances
from pipeline.stability.envelope import required_slopes
from pipeline.core.executors import make_executor
from pipeline.stability.maps import (KneedSpec, MapOptions, map_key,
                                     requests_from_targets)
from pipeline.stability.robust import (MapClassifier, RobustOptions, RobustResult, SampleCells,
                                       committed_result, default_key, guess_at_stops,
                                       incline_plan, robust_for_check, stored_result,
                                       knee_stop_shift, rbd_fast_importance, report_section,
                                       robust_criterion, robust_score, run_robust,
                                       trailing_clearance, tune_robust, weigh_first_words,
                                       wilson_interval)

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _caches(monkeypatch):
    # printed parts from the repository's cache (the commands here run with --no-cache)
    monkeypatch.setenv("PDW_CACHE_DIR", os.environ.get("PDW_CACHE_DIR",
                                                       str(REPO / ".cache" / "pdw")))


@pytest.fixture(scope="module")
def targets(built):
    return built.bom.targets


@pytest.fixture(scope="module")
def required(targets):
    return required_slopes(targets, 0.5)


# ======================================================================= the toy walker
class LinearToy:
    """Walks iff sum_k a_k (x_k - design_k) / sigma_k < threshold (standardised planar
    parameters), at every slope: P(walk) = P(a . Z < t), Z truncated standard normals."""

    def __init__(self, design, coef, sigma, threshold, slopes):
        self.design = design.to_flat()
        self.coef, self.sigma, self.t = dict(coef), dict(sigma), float(threshold)
        self.slopes = tuple(slopes)

    def score(self, flat):
        return sum(a * (flat[f"outer.{n}"] - self.design[f"outer.{n}"]) / self.sigma[n]
                   for n, a in self.coef.items())

    def classify(self, flats, executor=None, progress=False):
        out = []
        for i, f in enumerate(flats):
            ok = self.score(f) < self.t
            lab = "walks" if ok else "fall"
            n = len(self.slopes)
            out.append(SampleCells(i, [lab] * n, [0.5 + 0.01 * self.score(f) if ok else None] * n,
                                   [0.4 if ok else None] * n, [0.3 if ok else None] * n))
        return out


def exact_probability(a1, a2, t, trunc=3.0):
    """P(a1 Z1 + a2 Z2 < t) for independent standard normals truncated at +-trunc."""
    def f(z):
        return truncnorm.pdf(z, -trunc, trunc) * truncnorm.cdf((t - a1 * z) / a2, -trunc, trunc)

    return integrate.quad(f, -trunc, trunc, epsabs=1e-12)[0]


SIG = {"m_U": 0.01, "k": 40.0, "d": 2.0}


@pytest.fixture(scope="module")
def toy_model(built):
    return tolerance_model(built, None, list(SIG.items()))


def test_wilson_interval_known_values():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    lo, hi = wilson_interval(400, 512)
    assert lo < 400 / 512 < hi and hi - lo == pytest.approx(2 * 1.96 * math.sqrt(
        0.78 * 0.22 / 512), rel=0.03)


def test_toy_walker_probability_is_the_normal_probability(built, targets, required, toy_model):
    """A linear threshold on the sampled inputs: the estimate agrees with the exact
    probability within the Monte Carlo error and its interval contains it."""
    toy = LinearToy(built.walker, {"m_U": 1.0, "k": 0.5}, SIG, 0.6, required)
    p = exact_probability(1.0, 0.5, 0.6)
    assert p == pytest.approx(norm.cdf(0.6 / math.sqrt(1.25)), abs=5e-3)   # ~ Phi(.)
    r = run_robust(toy_model, targets, RobustOptions(samples=256, seed=5), classifier=toy)
    doc = r.doc
    assert doc["inclines_deg"] == [round(math.degrees(s), 9) for s in required]
    for q, ci in zip(doc["walk_probability"], doc["ci95"]):
        assert abs(q - p) < 3 * math.sqrt(p * (1 - p) / 256)
        assert ci[0] <= p <= ci[1]
    assert doc["all_inclines_probability"] == doc["walk_probability"][0]
    assert sum(doc["outcomes"][f"{doc['inclines_deg'][0]:g}"].values()) == 256


def test_toy_walker_interval_covers_over_repeated_seeds(built, required, toy_model):
    """Over 200 seeds the 95 % interval contains the exact probability at least 93 % of the
    time (a Latin hypercube is better than independent samples, so it is conservative) and
    the estimates average to it."""
    toy = LinearToy(built.walker, {"m_U": 1.0, "k": 0.5}, SIG, 0.6, required)
    p = exact_probability(1.0, 0.5, 0.6)
    cover, est = 0, []
    j_m, j_k = toy_model.names.index("sigma:m_U"), toy_model.names.index("sigma:k")
    for seed in range(200):
        d = toy_model.perturbations(toy_model.sample_unit(48, seed))
        z = d[:, j_m] / SIG["m_U"] + 0.5 * d[:, j_k] / SIG["k"]
        k = int((z < 0.6).sum())
        lo, hi = wilson_interval(k, 48)
        cover += lo <= p <= hi
        est.append(k / 48)
    assert cover / 200 >= 0.93
    assert np.mean(est) == pytest.approx(p, abs=0.01)


def test_dominant_input_ranks_first_and_an_irrelevant_one_is_zero(built, targets, required,
                                                                   toy_model):
    toy = LinearToy(built.walker, {"m_U": 1.0, "k": 0.3}, SIG, 0.3, required)
    r = run_robust(toy_model, targets, RobustOptions(samples=512, seed=1), classifier=toy)
    imp = {e["input"]: e for e in r.doc["importance"]}
    assert r.doc["importance_target"]["name"] == "walk"
    assert r.doc["importance"][0]["input"] == "sigma:m_U"
    assert imp["sigma:m_U"]["index"] > 0.4 and imp["sigma:m_U"]["ci95"][0] > 0.2
    assert imp["sigma:k"]["index"] < imp["sigma:m_U"]["index"]
    lo, hi = imp["sigma:d"]["ci95"]       # d does not enter the toy
    assert lo <= 0.0 <= hi and abs(imp["sigma:d"]["index"]) < 0.05
    words = r.doc["weigh_first"]
    assert words[0].startswith("Pin down m_U first: its uncertainty (normal sigma 10 g) "
                               "explains")


def test_rbd_fast_of_a_constant_outcome_is_none():
    u = np.random.default_rng(0).random((64, 3))
    assert rbd_fast_importance(u, np.ones(64), ["a", "b", "c"], 0) is None
    assert rbd_fast_importance(u[:8], np.arange(8.0), ["a", "b", "c"], 0) is None


def test_weigh_first_words_name_the_action_the_spread_and_the_share(built):
    from pipeline.design.tolerances import load_tolerances

    tol = load_tolerances(REPO / "bom" / "tolerances.yaml", built.bom)
    m = tolerance_model(built, tol)
    imp = [{"input": "mass:hip_weight", "index": 0.4, "ci95": [0.3, 0.5]},
           {"input": "knee_stop.hyperextension", "index": 0.2, "ci95": [0.05, 0.35]},
           {"input": "mass:nut_m3", "index": 0.01, "ci95": [-0.04, 0.06]}]
    w = weigh_first_words(imp, {i.name: i for i in m.inputs}, "walk", 512)
    assert len(w) == 2      # the third is not distinguishable from zero
    assert w[0] == ("Weigh hip_weight first: its uncertainty (normal sigma 2 %) explains 40 % "
                    "(95 % interval 30 to 50 %) of the variance of walking on every required "
                    "incline.")
    assert w[1].startswith("Measure the knee stops' angle next: its uncertainty (normal "
                           "sigma 0.2 deg)")


# ======================================================================= the real walker
@pytest.fixture(scope="module")
def zero_result(built, targets):
    """Zero tolerances through the real classification: every sample is the design."""
    m = tolerance_model(built, zero_tolerances())
    req = tuple(round(math.degrees(s), 9) for s in required_slopes(targets, 0.5))
    return m, run_robust(m, targets, RobustOptions(samples=8, seed=0, inclines_deg=req))


def test_zero_tolerances_walk_with_probability_one(zero_result):
    m, r = zero_result
    assert m.dimension == 0
    doc = r.doc
    assert doc["all_inclines_probability"] == 1.0 and doc["all_inclines_walks"] == 8
    assert all(p == 1.0 for p in doc["walk_probability"])
    assert all(o == {"walks": 8} for o in doc["outcomes"].values())
    assert doc["all_inclines_ci95"] == pytest.approx(list(wilson_interval(8, 8)))
    assert doc["importance"] == [] and doc["importance_target"] is None
    # the design's own gait: one max |lambda| per incline, below 1
    for d in doc["inclines_deg"]:
        lam = doc["metrics"][f"{d:g}"]["max_abs_eigenvalue"]
        assert lam["sd"] == pytest.approx(0.0, abs=1e-9) and lam["p50"] < 1.0


def test_gate_reads_the_interval_against_the_target(built, targets, zero_result):
    _, r = zero_result
    value, limit, passed, detail = robust_criterion(built, r, targets)
    assert passed is True and value.startswith("1.000 [")
    assert limit == ">= 0.9 (95 % interval not below)"
    low = replace(targets, min_walk_probability=0.99)     # Wilson(8, 8) = [0.676, 1]: passes
    assert robust_criterion(built, r, low)[2] is True
    below = RobustResult(dict(r.doc, all_inclines_probability=0.5, all_inclines_ci95=[0.4, 0.6]))
    v, lim, passed, detail = robust_criterion(built, below, targets)
    assert passed is False and "P(walk) per required incline" in detail
    assert robust_criterion(built, r, replace(targets, min_walk_probability=None))[2] is None
    other = RobustResult(json.loads(json.dumps(r.doc)))
    other.doc["design"]["walker"]["outer.m_U"] += 0.01
    with pytest.raises(ValueError, match="another design"):
        robust_criterion(built, other, targets)


def test_results_are_cached_and_committed_results_reused(tmp_path, built, targets, zero_result):
    m, r = zero_result
    store = Store("robust", tmp_path / "cache")
    opts = RobustOptions(samples=8, seed=0, inclines_deg=tuple(r.doc["inclines_deg"]))
    store.put_json(r.key, {k: v for k, v in r.doc.items() if k not in ("gate",
                                                                       "min_walk_probability")})
    hit = run_robust(m, targets, opts, store=store)
    assert hit.cached and hit.doc == r.doc
    p = tmp_path / "robust.json"
    p.write_text(json.dumps(r.doc))
    assert committed_result(p, r.key).doc == r.doc
    assert committed_result(p, "0" * 64) is None
    # a design with other positions has another key
    from pipeline.stability.tune import adjustables, moved_bom

    adj = adjustables(built.bom)
    moved = moved_bom(built.bom, adj, [a.coord_m + (1e-3 if a.label == "MCU" else 0.0)
                                       for a in adj])
    m2 = tolerance_model(built, zero_tolerances(), bom=moved)
    r2 = run_robust(m2, targets, RobustOptions(samples=1, seed=0,
                                               inclines_deg=(r.doc["inclines_deg"][0],)),
                    store=store)
    assert not r2.cached and r2.key != r.key


def test_the_gate_and_the_report_reuse_a_committed_default_run(tmp_path, built, zero_result):
    """A robust.json whose key is the default run's of this design is taken as it is (no
    sample is classified); another key is stale."""
    _, r = zero_result
    key = default_key(built, bom_dir=REPO / "bom")
    (tmp_path / "robust.json").write_text(json.dumps(dict(r.doc, cache_key=key)))
    got = robust_for_check(built, bom_dir=REPO / "bom", out_dir=tmp_path,
                           store=Store("robust", None))
    assert got.cached and got.key == key and got.doc["samples"] == 8
    res, fresh = stored_result(built, tmp_path, REPO / "bom")
    assert fresh and res.key == key
    (tmp_path / "robust.json").write_text(json.dumps(r.doc))
    assert stored_result(built, tmp_path, REPO / "bom")[1] is False
    assert stored_result(built, tmp_path / "none", REPO / "bom") == (None, False)


def test_report_section(zero_result):
    _, r = zero_result
    data, png = report_section(r)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert [row["incline_deg"] for row in data["rows"]] == r.doc["inclines_deg"]
    assert data["passed"] is True and data["min_walk_probability"] == 0.9
    assert all(row["failures"] == "" and row["required"] for row in data["rows"])
    assert report_section(r.doc)[1] == png            # from the JSON alone, deterministic


def test_agrees_with_the_probability_mass_of_the_committed_map_interval(built, targets):
    """--sigma on l_BX alone (both legs, one draw): at -0.9 deg the committed l_BX map walks
    on one interval with both edges inside its axis, so P(walk) there is the truncated
    normal mass of that interval. A Latin hypercube puts one point in each of the n strata
    of each input, so the estimate of an interval's probability is within 2/n;
    the map's grid adds half a step at each edge."""
    doc = json.loads((REPO / "generated" / "maps" / "maps.json").read_text())["maps"]["l_BX"]
    spec = KneedSpec(built.walker)
    (req,) = requests_from_targets(spec, targets, MapOptions(), ["l_BX"])
    assert doc["cache_key"] == map_key(spec, req, MapOptions())    # the current design's map
    vals = np.array(doc["parameter"]["values"])
    inc = np.array(doc["incline"]["incline_deg"])
    walks = np.array(doc["walks"])
    design, step, sigma, n = doc["parameter"]["design"], doc["parameter"]["step"], 0.005, 32

    def mass(deg):
        col = walks[:, int(np.argmin(np.abs(inc - deg)))]
        return col, sum(truncnorm.cdf((v + step / 2 - design) / sigma, -3, 3)
                        - truncnorm.cdf((v - step / 2 - design) / sigma, -3, 3)
                        for v, w in zip(vals, col) if w)

    col, p_ref = mass(-0.9)
    idx = np.where(col)[0]
    assert 0 < idx.min() and idx.max() < len(vals) - 1 and col[idx.min():idx.max() + 1].all()
    edge = 2 * step / 2 / sigma * norm.pdf(0.9)          # the grid's uncertainty at the edges
    m = tolerance_model(built, None, [("l_BX", sigma)])
    with make_executor("local", 2) as ex:
        r = run_robust(m, targets, RobustOptions(samples=n, seed=0, inclines_deg=(-0.9,)),
                       executor=ex)
    p = dict(zip(r.doc["inclines_deg"], r.doc["walk_probability"]))
    assert abs(p[-0.9] - p_ref) <= 2 / n + edge, (p[-0.9], p_ref)
    assert 0.2 < p_ref < 0.8          # neither all nor none walk: the test can tell them apart
    # at the required inclines the map's axis covers +-1.2 sigma only: a lower bound
    for d in r.doc["required_inclines_deg"]:
        assert p[d] >= mass(d)[1] - 2 / n - edge


def test_a_raised_knee_stop_is_classified_from_guesses_moved_with_it(built, targets, required):
    """The stance knee is held at its stop: a design state below a higher sampled stop
    starts flexed off it. Moved with the stop (knee angles, then the swing thigh so the
    trailing foot keeps its clearance), the sample walks like the design."""
    spec = KneedSpec(built.walker)
    flat = built.walker.to_flat()
    for leg in ("outer", "inner"):
        flat[f"{leg}.knee_stop"] += math.radians(0.4)
    model, dmodel = spec.model(flat), spec.model()
    clf = MapClassifier(built.walker, required, required)
    j = 1
    x = clf.design_states[j]
    shift = knee_stop_shift(model.state_names, built.walker.to_flat(), flat)
    assert shift[1] == shift[3] == pytest.approx(math.radians(0.4))
    assert shift.sum() == shift[1] + shift[3]
    g = guess_at_stops(dmodel, model, x, required[j], shift)
    assert trailing_clearance(model, g, required[j]) == pytest.approx(
        trailing_clearance(dmodel, x, required[j]), abs=1e-9)
    assert model.step(x, required[j]).outcome.value == "knee_buckle"   # the unmoved guess
    cells = clf.classify([flat])[0]
    assert cells.labels == ["walks"] * len(required)
    for lam, c in zip(cells.max_abs_eigenvalue, clf.design_cells):
        assert lam == pytest.approx(c.max_abs_eigenvalue, abs=0.1)


def test_incline_plan_reaches_every_incline_from_the_seed(targets):
    plan = incline_plan(targets, (-0.9,))
    deg = [round(math.degrees(s), 6) for s in plan.column]
    assert deg == [-0.9, -1.0, -1.5, -2.0, -2.5, -3.0, -3.5]
    assert plan.reported_deg == [-0.9, -2.5, -3.0, -3.5]
    assert plan.required_deg == [-2.5, -3.0, -3.5]
    default = incline_plan(targets, None)
    assert default.reported_deg == [-1.0, -1.5, -2.0, -2.5, -3.0, -3.5, -4.0, -4.5, -5.0]


# ======================================================================= tuning
def test_tune_robust_moves_towards_the_better_position_with_common_random_numbers(built):
    """A stand-in evaluation: P(walk) = share of the same 64 uniform draws below a bump
    centred 30 mm above the battery's position. Common draws make the score a step function
    of the position only; the compass search climbs it and never ends worse."""
    from pipeline.stability.tune import adjustables

    adj = adjustables(built.bom)
    i_bat = next(i for i, a in enumerate(adj) if a.label == "battery")
    best = adj[i_bat].coord_m + 0.030
    draws = np.random.default_rng(0).random(64)
    calls = []

    def evaluate(bom):
        a = next(a for a in adjustables(bom) if a.label == "battery")
        calls.append(a.coord_m)
        p = float(np.mean(draws < math.exp(-((a.coord_m - best) / 0.02) ** 2)))
        doc = {"required_inclines_deg": [-3.0], "inclines_deg": [-3.0], "walk_probability": [p],
               "all_inclines_probability": p, "all_inclines_ci95": list(wilson_interval(
                   round(p * 64), 64)),
               "metrics": {"-3": {"max_abs_eigenvalue": {"p50": 0.3}}}}
        return RobustResult(doc)

    res = tune_robust(built, None, samples=64, max_evals=30, evaluate=evaluate)
    assert res.evaluations == len(calls) <= 30
    assert res.probability_after > res.probability_before
    assert abs(res.after_m[i_bat] - best) < abs(res.before_m[i_bat] - best)
    assert res.objective.value == "robust" and res.cost_after == -res.probability_after
    assert robust_score(evaluate(built.bom))[0] == res.probability_before


def test_tune_robust_runs_the_real_pipeline_within_the_limits(built):
    """Two candidates of the real sampling and classification (2 samples each, the same
    points): the start and one compass move; every position stays within its limits."""
    from pipeline.design.tolerances import load_tolerances

    tol = load_tolerances(REPO / "bom" / "tolerances.yaml", built.bom)
    res = tune_robust(built, tol, samples=2, max_evals=2)
    assert res.evaluations == 2
    lo = np.array([a.min_m for a in res.adj])
    hi = np.array([a.max_m for a in res.adj])
    assert np.all(lo <= res.after_m) and np.all(res.after_m <= hi)
    assert res.probability_after >= res.probability_before
    assert 0.0 <= res.probability_before <= 1.0 and res.walker_before == tolerance_model(
        built, None).design_walker


# ======================================================================= the command
def _run(capsys, *args):
    rc = main(["robust", *args])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("args, words", [
    (["--samples", "0"], "argument --samples: 0 is outside [1, 1e+06]"),
    (["--samples", "-3"], "argument --samples: -3 is outside [1, 1e+06]"),
    (["--seed", "-1"], "argument --seed: -1 is outside [0, "),
    (["--inclines-deg", "2"], "--inclines-deg must be finite inclines in (-45, 0]"),
    (["--sigma", "m_U=-0.1"], "must be a finite number >= 0"),
    (["--sigma", "m_UU=0.1"], "unknown planar parameter 'm_UU' (did you mean 'm_U'?)"),
    (["--sigma", "m_U=lots"], "'lots' is not a number"),
    (["--jobs", "0"], "argument --jobs: 0 is outside [1, 1024]"),
])
def test_bad_arguments_exit_2_and_write_nothing(tmp_path, capsys, args, words):
    out = tmp_path / "out"
    rc, _, err = _run(capsys, "--out", str(out), "--no-cache", *args)
    assert rc == 2 and words in err
    assert not out.exists()


def test_bad_tolerances_file_exits_2_with_file_line_key(tmp_path, capsys):
    bad = tmp_path / "tolerances.yaml"
    bad.write_text((REPO / "bom" / "tolerances.yaml").read_text().replace(
        "sigma_pct: 7.5", "sigma_pct: -7.5", 1))
    out = tmp_path / "out"
    rc, _, err = _run(capsys, "--out", str(out), "--no-cache", "--tolerances", str(bad))
    assert rc == 2
    assert f"{bad}:" in err
    assert "defaults.mass.estimate.sigma_pct: -7.5 (float) is not allowed" in err
    assert "nothing was written" in err and not out.exists()


def test_same_seed_gives_a_byte_identical_robust_json(tmp_path, capsys):
    """Four samples through the real pipeline, once inline and once on two processes."""
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    common = ["--samples", "4", "--inclines-deg", "-3", "--no-cache"]
    assert _run(capsys, *common, "--seed", "3", "--jobs", "1", "--out", str(a))[0] == 0
    assert _run(capsys, *common, "--seed", "3", "--jobs", "2", "--out", str(b))[0] == 0
    assert _run(capsys, *common, "--seed", "4", "--jobs", "1", "--out", str(c), "--json")[0] == 0
    ja, jb, jc = ((d / "robust.json").read_bytes() for d in (a, b, c))
    assert ja == jb and ja != jc
    assert (a / "robust.png").read_bytes() == (b / "robust.png").read_bytes()
    doc = json.loads(ja)
    for key in ("inclines_deg", "walk_probability", "ci95", "all_inclines_probability",
                "samples", "seed", "outcomes", "importance"):
        assert key in doc
    assert doc["samples"] == 4 and doc["seed"] == 3 and len(doc["inputs"]) > 50
    assert doc["inclines_deg"] == [-2.5, -3.0, -3.5]


def test_check_has_the_probability_of_walking_row_from_the_committed_result(capsys):
    """``pdw check`` takes P(walk) from the committed generated/robust.json (its key
    matches the default design) as a criterion of its own gate; ``--no-robust`` and
    ``--set`` (a design the result does not belong to) leave it out."""
    from pipeline.stability.envelope import ROBUST_CRITERION, Gate

    gate = ["--json", "--only", "k", "--jobs", "1"]
    assert main(["check", *gate]) == 0
    doc = json.loads(capsys.readouterr().out)
    row = next(c for c in doc["criteria"] if c["criterion"] == ROBUST_CRITERION)
    committed = json.loads((REPO / "generated" / "robust.json").read_text())
    assert row["passed"] is True
    assert f"{committed['all_inclines_probability']:.3f}" in row["value"]
    assert Gate.ROBUST.value == "robust"
    for extra in (["--no-robust"], ["--set", "m_B=0.25"]):
        main(["check", *gate, *extra])
        doc = json.loads(capsys.readouterr().out)
        assert ROBUST_CRITERION not in [c["criterion"] for c in doc["criteria"]]


def test_tune_robust_objective_is_offered_and_rejects_bad_samples(capsys):
    """``pdw tune --objective robust`` is a choice of the tune command; ``--samples 0`` is
    an argument error (exit 2), before any sampling."""
    from pipeline.stability.tune import Objective

    assert Objective("robust") is Objective.ROBUST
    assert main(["tune", "--objective", "robust", "--samples", "0", "--no-margins"]) == 2
    assert "argument --samples: 0 is outside [1, " in capsys.readouterr().err

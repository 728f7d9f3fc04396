"""The map's shortcuts give the same answers as the long way, on Garcia's simplest walker
(stable period-one gait for 0 < γ < 0.0151; Garcia, Chatterjee, Ruina, Coleman 1998).

* the confirming walk's early exit (``walks(..., fixed_point=...)``): it stops only when
  the state is back within the tolerance of the fixed point, after the number of strides
  the largest multiplier predicts;
* ``maps.solve_gait`` (Newton once, multipliers only for reported cells) equals ``find_gait``;
* labels with and without the early exit are identical;
* the committed outputs are byte-deterministic (JSON rounding, PNG metadata).
"""

import json
import math

import numpy as np
import pytest

from pipeline.core.numbers import round_floats
from pipeline.dynamics.gait import find_gait, walks
from pipeline.dynamics.simplest import SimplestWalker
from pipeline.stability.maps import (MapOptions, MapRequest, ParameterAxis, compute_maps,
                                     dumps_maps_json, maps_document, solve_gait)
from pipeline.stability.plots import map_figure_bytes
from simplest_spec import SimplestSpec

GAMMA = 0.009          # stable long-period gait, max|λ| ≈ 0.4 (published: 0.0151 loses it)
UNSTABLE_GAMMA = 0.018  # past the period doubling


@pytest.fixture(scope="module")
def gait():
    m = SimplestWalker()
    g = find_gait(m, GAMMA, m.default_guess(GAMMA))
    assert g.stable
    return m, g


def test_early_exit_stops_within_tolerance_when_the_multiplier_predicts(gait):
    m, g = gait
    x0 = g.state * (1 + 1e-3)
    tol = 1e-9
    full = walks(m, x0, GAMMA, 60, record=False)
    early = walks(m, x0, GAMMA, 60, record=False, fixed_point=g.state, converged_tol=tol)
    assert full.survived and full.converged_at is None and full.n_steps == 60
    assert early.survived and early.converged_at == early.n_steps < 60
    dev = [float(np.max(np.abs(x - g.state))) for x in full.states]
    # the early walk is the start of the full one and stops at the first contracting
    # stride within tol
    first = next(k for k in range(1, len(dev)) if dev[k] <= tol and dev[k] < dev[k - 1])
    assert early.converged_at == first
    assert np.allclose(early.states[-1], full.states[first], rtol=0, atol=1e-14)
    # linear contraction: dev_k ≈ dev_0 · max|λ|^k (within a few strides)
    lam = g.max_abs_eigenvalue
    predicted = math.log(tol / dev[0]) / math.log(lam)
    assert abs(first - predicted) <= 4, (first, predicted, lam)


def test_early_exit_never_fires_on_an_unstable_gait():
    m = SimplestWalker()
    g = find_gait(m, UNSTABLE_GAMMA, m.default_guess(UNSTABLE_GAMMA), try_period_two=False)
    assert g.max_abs_eigenvalue is not None and g.max_abs_eigenvalue > 1
    w = walks(m, g.state * (1 + 1e-3), UNSTABLE_GAMMA, 40, record=False,
              fixed_point=g.state, converged_tol=1e-9)
    assert w.converged_at is None


def test_solve_equals_find_gait(gait):
    m, g = gait
    guess = g.state * (1 + 2e-2)
    a = solve_gait(m, GAMMA, guess)
    b = find_gait(m, GAMMA, guess, settle_steps=0, try_period_two=False, central=False)
    assert a.outcome is b.outcome
    assert np.array_equal(a.state, b.state)
    assert np.array_equal(a.eigenvalues, b.eigenvalues)
    assert a.step_length == b.step_length and a.speed == b.speed
    # and both fail the same way where there is no gait (uphill)
    c, d = solve_gait(m, -0.005, guess), find_gait(m, -0.005, guess, settle_steps=0,
                                                try_period_two=False)
    assert not c.walks and not d.walks


SLOPES = tuple(round(0.002 * i, 6) for i in range(10))
AXIS = ParameterAxis("slope_offset", "rad", (-0.002, 0.0, 0.004), 0.0, 0.0, 0.01,
                     (-0.002, 0.004), 0.002)


def _map(opts):
    return compute_maps(SimplestSpec(), [MapRequest(AXIS, SLOPES, (0.009,))], opts)[
        "slope_offset"]


@pytest.mark.slow
def test_labels_identical_with_and_without_early_exit():
    slow = _map(MapOptions(confirm_steps=30, confirm_converged_tol=0.0))
    fast = _map(MapOptions(confirm_steps=30))
    assert [[c.label for c in col] for col in slow.cells] == \
        [[c.label for c in col] for col in fast.cells]
    walked = [(a.walk_steps, b.walk_steps) for ca, cb in zip(slow.cells, fast.cells)
              for a, b in zip(ca, cb) if a.walks]
    assert walked and all(a == 30 and b <= 30 for a, b in walked)
    assert sum(b < 30 for _, b in walked) >= len(walked) // 2
    # the reported multipliers do not depend on the confirming walk
    assert np.array_equal(slow.metric("max_abs_eigenvalue"), fast.metric("max_abs_eigenvalue"),
                          equal_nan=True)


def test_bad_tolerance_is_rejected():
    with pytest.raises(ValueError, match="confirm_converged_tol"):
        MapOptions(confirm_converged_tol=-1.0)


@pytest.mark.slow
def test_maps_json_is_rounded_sorted_and_stable():
    r = _map(MapOptions(confirm_steps=6))
    doc = maps_document({"slope_offset": r})
    text = dumps_maps_json(doc)
    assert text == dumps_maps_json(json.loads(text))          # a fixed point: stable
    back = json.loads(text)
    assert back == json.loads(json.dumps(round_floats(doc)))   # only whitespace differs
    assert list(back) == sorted(back)
    assert round_floats(0.1 + 0.2) == 0.3 and round_floats(1 / 3) == 0.333333333
    # one map column per line: the label rows are single lines
    assert text.count('"labels": [\n') == 1
    assert all(line.strip().startswith('["') for line in
               text.split('"labels": [\n')[1].split("]")[0].splitlines()[:len(AXIS.values)])


@pytest.mark.slow
def test_png_is_byte_deterministic(tmp_path):
    r = _map(MapOptions(confirm_steps=6))
    a, b = map_figure_bytes(r, (0.004, 0.012)), map_figure_bytes(r, (0.004, 0.012))
    assert a[:8] == b"\x89PNG\r\n\x1a\n" and a == b
    assert b"matplotlib" not in a.lower()

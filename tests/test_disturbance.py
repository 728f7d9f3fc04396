"""Disturbed steps and what the gait layer builds on them.

A step meets a :class:`~pipeline.dynamics.disturbance.Disturbance` (the floor heights around
it and a horizontal hip push). Checked here: a zero disturbance is the undisturbed step;
a floor step's effect is linear to second order (the linearisation the gait sensitivity
norm is built on); the gait sensitivity norm (Hobbelen and Wisse 2007) computed from the
linearisation and from simulated walks agree; the largest disturbances survived are
bracketed by walks that survive and fail; the simplest walker's basin slice is the small,
thin set Schwab and Wisse (2001) found; rough-floor walks are reproducible; bad input is
refused by name; the push and impact laws have the momentum balances they claim.
"""

import math

import numpy as np
import pytest

from pipeline.dynamics.compass import (GOSWAMI_SLOPE, CompassWalker, _points)
from pipeline.dynamics.compass import push_response as compass_push
from pipeline.dynamics.disturbance import Disturbance, DisturbanceError, step_disturbances
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.gait_basin import (BasinSlice, component_directions,
                                          dominant_directions, grid_plane, start_states,
                                          walk_point, walk_row)
from pipeline.dynamics.gait_disturb import (RETURN_TOL, SURVIVAL_STEPS, DisturbanceKind,
                                            Reference, disturbance_limit, disturbed_walk,
                                            kind_disturbances, largest_survived,
                                            rough_floor_walk)
from pipeline.dynamics.gait_sensitivity import (gait_sensitivity, linear_response,
                                                linearise_gait, linearise_step,
                                                simulated_response)
from pipeline.dynamics.kneed import KneedWalker
from pipeline.dynamics.outcomes import Outcome
from pipeline.dynamics.simplest import (SimplestWalker, heel_strike, hip_velocity, impact,
                                        push_response)

GAMMA = 0.009                     # Garcia et al. 1998 (simplest walker, positive downhill)
BASIN_GAMMA = 0.004               # Schwab and Wisse 2001's basin figure
KNEED_SLOPE = math.radians(-3.0)  # kneed walker: negative downhill
SIMPLEST = SimplestWalker(full_state=True)
COMPASS = CompassWalker()
TINY_FLOOR = 1e-12
TINY_PUSH = 1e-12
TOL_LEVEL = 1e-8                  # what "at the integration tolerance" means here


def _gait(model, slope):
    g = find_gait(model, slope, model.default_guess(slope))
    assert g.outcome is Outcome.CONVERGED and g.stable
    return g


@pytest.fixture(scope="module")
def simplest_gait():
    return _gait(SIMPLEST, GAMMA)


@pytest.fixture(scope="module")
def simplest_ref(simplest_gait):
    return Reference.of_gait(SIMPLEST, simplest_gait)


@pytest.fixture(scope="module")
def compass_ref():
    return Reference.of_gait(COMPASS, _gait(COMPASS, GOSWAMI_SLOPE))


@pytest.fixture(scope="module")
def kneed(built):
    m = KneedWalker(built.walker)
    assert not m.symmetric
    return m


@pytest.fixture(scope="module")
def kneed_gait(kneed):
    g = _gait(kneed, KNEED_SLOPE)
    assert len(g.steps) == 2
    return g


@pytest.fixture(scope="module")
def kneed_ref(kneed, kneed_gait):
    return Reference.of_gait(kneed, kneed_gait)


@pytest.fixture
def case(request):
    """(model, reference, legs) of the walker named by the test's parameter."""
    name = request.param
    if name == "simplest":
        return SIMPLEST, request.getfixturevalue("simplest_ref"), ("outer",)
    if name == "compass":
        return COMPASS, request.getfixturevalue("compass_ref"), ("outer",)
    return (request.getfixturevalue("kneed"), request.getfixturevalue("kneed_ref"),
            ("outer", "inner"))


def _other(model, leg):
    return leg if model.symmetric else {"outer": "inner", "inner": "outer"}[leg]


# -- 1. a zero disturbance ------------------------------------------------------------------

@pytest.mark.parametrize("case", ["simplest", "compass", "kneed"], indirect=True)
def test_zero_disturbance_is_the_undisturbed_step_bit_for_bit(case):
    """Disturbance() (and a zero push at any time) takes the undisturbed code path: the
    same x_next and step time to the last bit, for every model and stance leg."""
    model, ref, legs = case
    for leg in legs:
        x = ref.fixed_points[leg]
        r0 = model.step(x, ref.slope, stance=leg)
        assert r0.outcome is Outcome.STEP
        for d in (Disturbance(), Disturbance(push_impulse=0.0, push_time=0.3)):
            r = model.step(x, ref.slope, stance=leg, disturbance=d)
            assert r.outcome is Outcome.STEP
            assert np.array_equal(r.x_next, r0.x_next)
            assert r.t_step == r0.t_step
            assert r.metrics["step_length"] == r0.metrics["step_length"]


@pytest.mark.parametrize("case", ["simplest", "compass", "kneed"], indirect=True)
def test_vanishing_floor_and_push_leave_the_fixed_point(case):
    """A floor 1e-12 above or below, or a 1e-12 push, runs the disturbed step's own code
    (another strike event, a split phase) yet changes the step only at the integration
    tolerance: as h → 0 the disturbed step is the gait's, so the fixed point maps to
    the next fixed point."""
    model, ref, legs = case
    for leg in legs:
        x = ref.fixed_points[leg]
        x_gait_next = ref.fixed_points[_other(model, leg)]
        r0 = model.step(x, ref.slope, stance=leg)
        for d in (Disturbance(floor_ahead=TINY_FLOOR), Disturbance(floor_ahead=-TINY_FLOOR),
                  Disturbance(floor_behind=TINY_FLOOR), Disturbance(floor_behind=-TINY_FLOOR),
                  Disturbance(push_impulse=TINY_PUSH, push_time=0.4 * ref.step_times[leg]),
                  Disturbance(push_impulse=-TINY_PUSH, push_time=0.0)):
            r = model.step(x, ref.slope, stance=leg, disturbance=d)
            assert r.outcome is Outcome.STEP, d
            assert np.max(np.abs(r.x_next - r0.x_next)) < TOL_LEVEL, d
            assert abs(r.t_step - r0.t_step) < TOL_LEVEL, d
            assert np.max(np.abs(r.x_next - x_gait_next)) < TOL_LEVEL, d


# -- 2. linear to second order --------------------------------------------------------------

def _floor_residuals(step_at, x0_next, Ba, hs):
    """max |x⁺(floor −h) − (x⁺(0) − Ba h)| for each h, and max |Ba h|."""
    res = []
    for h in hs:
        r = step_at(-h)
        assert r is not None and r.outcome is Outcome.STEP
        res.append(float(np.max(np.abs(r.x_next - (x0_next - Ba * h)))))
    return res


def test_simplest_step_down_response_is_linear_to_second_order(simplest_ref):
    """x⁺(h) after a step down h differs from x⁺(0) + Ba (−h) by O(h²) (Ba the central
    difference ∂x⁺/∂floor_ahead of linearise_step): halving h quarters the residual, and
    it is small against the linear term. This is the differentiability the gait
    sensitivity norm assumes."""
    x = simplest_ref.fixed_points["outer"]
    L = linearise_step(SIMPLEST, x, GAMMA, "outer")
    assert L is not None
    x0_next = SIMPLEST.step(x, GAMMA).x_next
    hs = (1e-3, 5e-4, 2.5e-4)
    res = _floor_residuals(lambda f: SIMPLEST.step(x, GAMMA,
                                                   disturbance=Disturbance(floor_ahead=f)),
                           x0_next, L.Ba, hs)
    for a, b in zip(res, res[1:]):
        assert 3.0 < a / b < 5.0
    for h, e in zip(hs, res):
        assert e < 0.02 * np.max(np.abs(L.Ba * h))
    # the floor behind the stance foot does not matter to the simplest walker
    assert np.all(L.Bb == 0.0)


def test_kneed_step_down_response_is_linear_to_second_order(kneed, kneed_ref):
    """The kneed walker's step down met on either stance leg, on the replayed (smooth)
    step: the residual of the linear prediction shrinks like h² (h = 4e-4, 2e-4, 1e-4 m)
    and is small against the linear term; the replay from x* reproduces the step."""
    for leg in ("outer", "inner"):
        x = kneed_ref.fixed_points[leg]
        L = linearise_step(kneed, x, KNEED_SLOPE, leg)
        assert L is not None
        res0, replay = kneed.replayer(x, KNEED_SLOPE, stance=leg)
        assert replay is not None
        x0_next = replay(x).x_next
        assert np.max(np.abs(x0_next - res0.x_next)) < 1e-12
        hs = (4e-4, 2e-4, 1e-4)
        res = _floor_residuals(lambda f: replay(x, disturbance=Disturbance(floor_ahead=f)),
                               x0_next, L.Ba, hs)
        for a, b in zip(res, res[1:]):
            assert 3.0 < a / b < 5.0, (leg, res)
        for h, e in zip(hs, res):
            assert e < 0.02 * np.max(np.abs(L.Ba * h)), leg


# -- 3. the gait sensitivity norm two ways --------------------------------------------------

def _check_gsn(model, ref, gait, sizes):
    gs = gait_sensitivity(model, ref)
    assert gs is not None and math.isfinite(gs.norm) and gs.simulated is not None
    assert gs.norm > 0
    assert gs.simulated == pytest.approx(gs.norm, rel=1e-2)
    # the stride map's multipliers from the steps' A: the gait's own
    assert np.max(np.abs(gs.stride_eigenvalues)) == pytest.approx(gait.max_abs_eigenvalue,
                                                                  abs=1e-3)
    # the two indicator parts make up the norm
    assert math.hypot(gs.step_time_norm, gs.step_length_norm) == pytest.approx(gs.norm,
                                                                             rel=1e-9)
    lins = linearise_gait(model, ref)
    y = linear_response(lins, 0)
    assert np.array_equal(y, gs.response)
    k = 6
    errs = []
    for size in sizes:
        s = simulated_response(model, ref, size)
        assert s is not None
        errs.append(float(np.max(np.abs(s[:k] - y[:k])) / np.max(np.abs(y[:k]))))
        # O(size / the walker's scale of nonlinearity): for the simplest walker that scale
        # is ~1e-3 leg lengths (it falls after a step down of ~8e-4), so ~1 % at 1e-5
        assert 0 < errs[-1] < 3e3 * size
    return errs


def test_simplest_gait_sensitivity_linear_and_simulated_agree(simplest_gait, simplest_ref):
    """Simplest walker (full state, γ = 0.009): the GSN from the linearised step and from
    a walk after a 1e-5 step down agree to 1 %, the linear response's first steps are
    the simulated one's to O(size), and the steps' A give the gait's multipliers."""
    _check_gsn(SIMPLEST, simplest_ref, simplest_gait, (1e-5,))


@pytest.mark.slow
def test_simulated_response_converges_to_the_linear_one_at_first_order(simplest_gait,
                                                                     simplest_ref):
    """Halving the simulated step down halves its response's departure from the linear
    response (a first-order, not a noise-level or constant, difference)."""
    errs = _check_gsn(SIMPLEST, simplest_ref, simplest_gait, (2e-5, 1e-5))
    assert 1.6 < errs[0] / errs[1] < 2.5


@pytest.mark.slow
def test_kneed_gait_sensitivity_linear_and_simulated_agree(kneed, kneed_gait, kneed_ref):
    """The kneed walker (unequal legs, the RMS over the two legs): the same checks, and
    the response's error is first order in the step down's size."""
    errs = _check_gsn(kneed, kneed_ref, kneed_gait, (1e-5, 5e-6))
    assert 1.6 < errs[0] / errs[1] < 2.5


# -- 4. disturbance limits ------------------------------------------------------------------

LIMIT_KINDS = [(DisturbanceKind.STEP_DOWN, 1e-3), (DisturbanceKind.STEP_UP, 1e-3),
               (DisturbanceKind.PUSH_FORWARD, 1e-2), (DisturbanceKind.PUSH_BACKWARD, 1e-2)]


def _check_limit(model, ref, kind, resolution, first, cap, stance="outer"):
    lim = disturbance_limit(model, ref, kind, stance=stance, resolution=resolution,
                            first=first, cap=cap)
    assert not lim.capped and lim.failed is not None
    assert lim.survived > 0
    assert 0 < lim.failed - lim.survived <= resolution
    walk = lambda size: disturbed_walk(  # noqa: E731
        model, ref, kind_disturbances(kind, size, ref, stance, 0.5), first_stance=stance)
    ok, bad = walk(lim.survived), walk(lim.failed)
    assert ok.outcome is Outcome.WALKS
    assert bad.outcome is not Outcome.WALKS
    assert bad.outcome.value == lim.failed_outcome
    return lim


@pytest.mark.parametrize("kind, first", LIMIT_KINDS, ids=[k.value for k, _ in LIMIT_KINDS])
def test_simplest_limit_is_bracketed_by_walks(simplest_ref, kind, first):
    """The reported largest disturbance survived walks back to the gait; the reported
    smallest failure, at most one resolution above, does not."""
    _check_limit(SIMPLEST, simplest_ref, kind, 1e-4, first, 0.5)


@pytest.mark.parametrize("kind", [DisturbanceKind.STEP_DOWN, DisturbanceKind.STEP_UP])
def test_survival_is_monotone_where_the_bisection_assumes_it(simplest_ref, kind):
    """The bisection assumes that every size below the limit is survived and every size
    from the first failure to twice the limit is not: checked on a grid of 20 sizes each
    side (for the simplest walker's floor steps at Garcia's slope)."""
    lim = disturbance_limit(SIMPLEST, simplest_ref, kind, resolution=1e-4, first=1e-3,
                            cap=0.5)

    def survives(size):
        return disturbed_walk(SIMPLEST, simplest_ref,
                              kind_disturbances(kind, size, simplest_ref, "outer", 0.5)).survived
    below = np.linspace(0.0, lim.survived, 20)
    above = np.linspace(lim.failed, 2 * lim.failed, 20)
    assert all(survives(h) for h in below)
    assert not any(survives(h) for h in above)


@pytest.mark.parametrize("slope", [0.004, 0.009, 0.013])
def test_simplest_survives_a_step_down_wherever_its_gait_is_stable(slope):
    """A stable gait (max |λ| < 1) has a neighbourhood it returns from, so some step
    down > 0 is survived, at every slope of the stable range tried."""
    g = _gait(SIMPLEST, slope)
    assert g.max_abs_eigenvalue < 1.0
    ref = Reference.of_gait(SIMPLEST, g)
    _check_limit(SIMPLEST, ref, DisturbanceKind.STEP_DOWN, 5e-5, 1e-3, 0.5)


@pytest.mark.slow
def test_kneed_step_down_limit_is_bracketed_by_walks(kneed, kneed_ref):
    """The kneed walker's largest step down at −3°, met on either stance leg: survived
    walks, failed (a resolution above) does not."""
    for leg in ("outer", "inner"):
        _check_limit(kneed, kneed_ref, DisturbanceKind.STEP_DOWN, 2e-4, 1e-3, 0.05, leg)


def test_largest_survived_brackets_a_known_threshold():
    """On a walk that survives exactly below 0.0123: doubling then bisection report a
    survived size below it and a failed one above it, within the resolution."""
    class W:
        def __init__(self, ok):
            self.survived = ok
            self.outcome = Outcome.WALKS if ok else Outcome.FALL

    lo, hi, out, n = largest_survived(lambda s: W(s < 0.0123), first=1e-3, resolution=1e-5,
                                      cap=1.0)
    assert lo < 0.0123 <= hi and hi - lo <= 1e-5 and out == "fall" and n > 4
    lo, hi, out, n = largest_survived(lambda s: W(True), first=1e-3, resolution=1e-5, cap=0.1)
    assert lo == 0.1 and hi is None and out is None


# -- 5. basin slice -------------------------------------------------------------------------

def _basin(model, ref, extent_u, extent_v, n):
    u, v, un, vn = component_directions(model.state_names, "theta", "theta_dot")
    plane = grid_plane(u, v, un, vn, extent_u, extent_v, n)
    xs = start_states(ref, plane)
    assert np.allclose(xs[n // 2, n // 2], ref.fixed_points["outer"])
    rows = [walk_row((model, ref, xs[j], SURVIVAL_STEPS, RETURN_TOL)) for j in range(n)]
    return BasinSlice(plane, rows)


def _check_small_thin(b, n, max_fraction):
    assert b.returns[n // 2, n // 2]            # the fixed point returns
    assert 0 < b.fraction < max_fraction
    shape = b.shape_of_basin()
    assert shape["points"] >= 3
    assert shape["thinness"] < 0.2
    assert sum(b.counts().values()) == n * n


@pytest.fixture(scope="module")
def basin_ref():
    m = SimplestWalker()
    return m, Reference.of_gait(m, _gait(m, BASIN_GAMMA))


def test_simplest_basin_is_small_and_thin(basin_ref):
    """Schwab and Wisse (2001, "Basin of attraction of the simplest walking model") found
    the simplest walker's basin "a small, thin area" of the (θ, θ̇) plane after heel
    strike. Here the slice at γ = 0.004 over θ* ± 0.1, θ̇* ± 0.15 (21 × 21): the fixed point
    returns, under 10 % of the grid does and the returning set is a strip (width ratio of
    its principal axes < 0.2). This slice differs from theirs: it is the 2-state section
    (φ = 2θ), a point counts as in the basin when 30 steps bring it within 1e-3 of x*, and
    it is a grid of single walks, where they used cell mapping."""
    model, ref = basin_ref
    n = 21
    b = _basin(model, ref, 0.1, 0.15, n)
    _check_small_thin(b, n, 0.1)
    # a grid point's label is its walk's
    j, i = np.argwhere(b.returns)[0]
    x = start_states(ref, b.plane)[j, i]
    assert walk_point(model, ref, x) is Outcome.WALKS


@pytest.mark.slow
def test_simplest_basin_is_small_and_thin_on_a_wide_grid(basin_ref):
    """As above over θ* ± 0.2, θ̇* ± 0.3 (41 × 41): a still smaller fraction returns."""
    model, ref = basin_ref
    n = 41
    b = _basin(model, ref, 0.2, 0.3, n)
    _check_small_thin(b, n, 0.05)


def test_dominant_directions_of_a_known_jacobian():
    """Real multipliers: the two largest modes' eigenvectors, unit ∞-norm, largest entry
    positive; a complex dominant pair: its eigenvector's real and imaginary parts."""
    u, v, un, vn = dominant_directions(np.diag([0.5, -0.9, 0.1]), ("a", "b", "c"))
    assert np.allclose(u, [0, 1, 0]) and np.allclose(v, [1, 0, 0])
    assert "-0.900" in un and "0.500" in vn
    r, w = 0.6, 0.7
    J = np.array([[r, -w, 0.0], [w, r, 0.0], [0.0, 0.0, 0.2]])
    u, v, un, vn = dominant_directions(J, ("a", "b", "c"))
    assert abs(u[2]) < 1e-12 and abs(v[2]) < 1e-12
    assert abs(u @ v) < 1e-12 and np.max(np.abs(u)) == pytest.approx(1.0)
    assert "Re" in un and "Im" in vn and f"{math.hypot(r, w):.3f}" in un


# -- 6. rough floor -------------------------------------------------------------------------

def test_rough_floor_walk_is_reproducible_by_seed(simplest_ref):
    """The same seed draws the same floors (the same walk to the bit); other seeds draw
    other floors (other step times from the first step on)."""
    walks = {s: rough_floor_walk(SIMPLEST, simplest_ref, 1e-4, s, max_steps=15)
             for s in (0, 1, 2)}
    again = rough_floor_walk(SIMPLEST, simplest_ref, 1e-4, 0, max_steps=15)
    assert again.outcome is walks[0].outcome and again.steps == walks[0].steps
    assert np.array_equal(np.array(again.outputs), np.array(walks[0].outputs))
    assert walks[0].steps > 0
    for a, b in ((0, 1), (0, 2), (1, 2)):
        ya, yb = np.array(walks[a].outputs), np.array(walks[b].outputs)
        k = min(len(ya), len(yb))
        assert k > 0 and not np.allclose(ya[:k], yb[:k], rtol=0, atol=1e-9)


@pytest.mark.parametrize("case", ["simplest", "kneed"], indirect=True)
def test_level_rough_floor_walks_the_gait(case):
    """σ = 0 is the level slope: all steps taken, each step's time and length the gait's
    (alternating legs for unequal legs)."""
    model, ref, legs = case
    n = 12
    w = rough_floor_walk(model, ref, 0.0, 7, max_steps=n)
    assert w.outcome is Outcome.WALKS and w.steps == n and len(w.outputs) == n
    expected = np.array([ref.outputs[legs[i % len(legs)]] for i in range(n)])
    assert np.max(np.abs(np.array(w.outputs) - expected)) < 1e-9


# -- 7. bad input ---------------------------------------------------------------------------

@pytest.mark.parametrize("field", ["floor_ahead", "floor_behind", "push_impulse", "push_time"])
@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_disturbance_is_refused_by_name(field, value):
    with pytest.raises(DisturbanceError, match=field):
        Disturbance(**{field: value})


def test_bad_disturbance_values_are_refused():
    with pytest.raises(DisturbanceError, match="push_time"):
        Disturbance(push_impulse=1.0, push_time=-0.1)
    with pytest.raises(DisturbanceError, match="floor height 2"):
        step_disturbances([0.0, 0.1, float("inf")])
    assert issubclass(DisturbanceError, ValueError)


def test_step_disturbances_follow_the_floor_profile():
    """Step k meets the floor ahead z[k+1] − z[k] and behind z[k−1] − z[k]."""
    d = step_disturbances([0.0, -0.01, -0.01, 0.02])
    assert [x.floor_ahead for x in d] == pytest.approx([-0.01, 0.0, 0.03])
    assert [x.floor_behind for x in d] == pytest.approx([0.0, 0.01, 0.0])


def test_bad_basin_grid_is_refused():
    u, v, un, vn = component_directions(("theta", "theta_dot"), "theta", "theta_dot")
    for n in (-1, 1, 2.0):
        with pytest.raises(ValueError, match="at least 2 points"):
            grid_plane(u, v, un, vn, 0.1, 0.1, n)
    for e in (float("nan"), float("inf"), 0.0, -0.1):
        with pytest.raises(ValueError, match="extent along v"):
            grid_plane(u, v, un, vn, 0.1, e, 5)
    with pytest.raises(ValueError, match="'phi'"):
        component_directions(("theta", "theta_dot"), "theta", "phi")
    with pytest.raises(ValueError, match="differ"):
        component_directions(("theta", "theta_dot"), "theta", "theta")


def test_bad_walk_input_is_refused(simplest_ref):
    for size in (-1e-3, float("nan"), float("inf")):
        with pytest.raises(DisturbanceError, match="size"):
            kind_disturbances(DisturbanceKind.STEP_DOWN, size, simplest_ref, "outer", 0.5)
    with pytest.raises(DisturbanceError, match="push phase"):
        kind_disturbances(DisturbanceKind.PUSH_FORWARD, 0.01, simplest_ref, "outer", 1.0)
    with pytest.raises(ValueError, match="survival steps"):
        disturbed_walk(SIMPLEST, simplest_ref, [], n_steps=0)
    with pytest.raises(ValueError, match="return tolerance"):
        disturbed_walk(SIMPLEST, simplest_ref, [], return_tol=float("nan"))
    with pytest.raises(DisturbanceError, match="sigma"):
        rough_floor_walk(SIMPLEST, simplest_ref, -1e-3, 0, max_steps=3)
    with pytest.raises(ValueError, match="resolution"):
        largest_survived(lambda s: None, first=1e-3, resolution=1e-2, cap=1.0)


def test_two_state_simplest_walker_refuses_a_floor_step():
    """A floor step leaves the 2-state section (φ⁺ ≠ 2θ⁺): refused, naming full_state;
    a push keeps it on the section and is met."""
    m = SimplestWalker()
    x = m.default_guess(GAMMA)
    with pytest.raises(ValueError, match="full_state"):
        m.step(x, GAMMA, disturbance=Disturbance(floor_ahead=-1e-3))
    r = m.step(x, GAMMA, disturbance=Disturbance(push_impulse=1e-3, push_time=1.0))
    assert r.outcome is Outcome.STEP and r.x_next.shape == (2,)


# -- 8. pushes ------------------------------------------------------------------------------

@pytest.mark.parametrize("case, impulse", [("compass", 0.5), ("kneed", 0.1)],
                         indirect=["case"])
def test_forward_push_shortens_the_step_backward_lengthens_it(case, impulse):
    """A horizontal push at the hip 0.3 s into the step, in the walking direction, speeds
    the stance leg's fall forward and the heel strikes earlier; against it, later."""
    model, ref, legs = case
    for leg in legs:
        x = ref.fixed_points[leg]
        t0 = model.step(x, ref.slope, stance=leg).t_step
        fwd = model.step(x, ref.slope, stance=leg,
                         disturbance=Disturbance(push_impulse=impulse, push_time=0.3))
        back = model.step(x, ref.slope, stance=leg,
                          disturbance=Disturbance(push_impulse=-impulse, push_time=0.3))
        assert fwd.outcome is Outcome.STEP and back.outcome is Outcome.STEP
        assert fwd.t_step < t0 < back.t_step, leg


def test_push_after_heel_strike_is_not_met(simplest_ref):
    """A push timed at or after the step's heel strike does not change that step."""
    x = simplest_ref.fixed_points["outer"]
    r0 = SIMPLEST.step(x, GAMMA)
    r = SIMPLEST.step(x, GAMMA, disturbance=Disturbance(push_impulse=0.05,
                                                        push_time=r0.t_step + 0.1))
    assert np.max(np.abs(r.x_next - r0.x_next)) < TOL_LEVEL


def test_compass_push_changes_angular_momentum_about_the_stance_foot_by_its_moment(compass_ref):
    """With the stance foot held, a horizontal impulse P at the hip l(−sin θs, cos θs)
    changes the walker's angular momentum about the stance foot by r_hip × P = −l cos θs P,
    and leaves the configuration as it was."""
    p = COMPASS.params
    y = compass_ref.fixed_points["outer"].copy()
    y[2:] *= 0.7                                 # any state, not only the gait's
    P = 0.8

    def h_foot(s):
        return sum(m * (r[0] * v[1] - r[1] * v[0])
                   for m, r, v in (_points(p, s)[k] for k in ("stance_mass", "hip",
                                                              "swing_mass")))
    y2 = compass_push(p, y, P)
    assert np.array_equal(y2[:2], y[:2])
    assert h_foot(y2) - h_foot(y) == pytest.approx(-p.l * math.cos(y[1]) * P, rel=1e-12)


@pytest.mark.parametrize("y", [[0.1, 0.2, -0.15, 0.02], [-0.12, -0.3, -0.2, 0.1],
                               [0.05, -0.1, -0.3, -0.4]])
def test_simplest_push_response_is_the_constrained_impulse_response(y):
    """θ̇ changes by −P cos(θ − γ) and φ̇ by that × (1 − cos φ); equivalently, from the
    geometry: the hip's velocity changes by the impulse's part perpendicular to the rigid
    stance leg (hip mass 1), and the swing foot's velocity perpendicular to the massless
    swing leg is kept (the leg passes only axial force to the infinitesimal foot)."""
    y = np.array(y, float)
    gamma, P = 0.02, 0.07
    th, ph, thd, phd = y
    y2 = push_response(y, gamma, P)
    assert np.array_equal(y2[:2], y[:2])
    dthd = -P * math.cos(th - gamma)
    assert y2[2] - thd == pytest.approx(dthd, rel=1e-12)
    assert y2[3] - phd == pytest.approx(dthd * (1.0 - math.cos(ph)), rel=1e-12)
    # geometry, slope frame (x downhill along the slope, y along its normal)
    push = P * np.array([math.cos(gamma), math.sin(gamma)])  # world horizontal, forward
    e_leg = np.array([-math.sin(th), math.cos(th)])          # stance foot → hip
    dv_hip = hip_velocity(y2[None, :2], y2[None, 2:])[0] - hip_velocity(y[None, :2],
                                                                         y[None, 2:])[0]
    assert np.allclose(dv_hip, push - (push @ e_leg) * e_leg, rtol=0, atol=1e-14)

    def swing_foot_perp(s):
        t, f, td, fd = s
        psi, psid = t - f, td - fd                           # swing leg angle, rate
        v_foot = np.array([-math.cos(t) * td, -math.sin(t) * td]) + \
            np.array([math.cos(psi), math.sin(psi)]) * psid
        return v_foot @ np.array([math.cos(psi), math.sin(psi)])
    assert swing_foot_perp(y2) == pytest.approx(swing_foot_perp(y), abs=1e-14)


def test_simplest_forward_push_shortens_the_step(simplest_ref):
    """The simplest walker too: a forward push at mid-step brings heel strike earlier, a
    backward one later."""
    x = simplest_ref.fixed_points["outer"]
    r0 = SIMPLEST.step(x, GAMMA)
    t_push = 0.5 * r0.t_step
    fwd = SIMPLEST.step(x, GAMMA, disturbance=Disturbance(push_impulse=0.01, push_time=t_push))
    back = SIMPLEST.step(x, GAMMA, disturbance=Disturbance(push_impulse=-0.01, push_time=t_push))
    assert fwd.t_step < r0.t_step < back.t_step


# -- 9. the simplest walker's general impact ------------------------------------------------

@pytest.mark.parametrize("th, thd", [(0.2, -0.2), (-0.18, -0.25), (-0.05, 0.1)])
def test_general_impact_is_garcias_on_the_section(th, thd):
    """At φ⁻ = 2θ⁻ (the level floor's heel strike) the impact at any inter-leg angle is
    Garcia's eq. 5 (up to rounding of 2θ − θ versus θ)."""
    y = np.array([th, 2.0 * th, thd, 0.3])
    assert np.allclose(impact(y), heel_strike(y), rtol=1e-15, atol=1e-16)


@pytest.mark.parametrize("y", [[-0.2, -0.35, -0.19, -0.01], [-0.15, -0.2, -0.3, 0.05],
                               [-0.21, -0.42, -0.2, 0.0]])
def test_general_impact_conserves_the_hip_velocity_across_the_new_stance_leg(y):
    """The impact keeps the hip's velocity component perpendicular to the new stance leg
    (the old swing leg, at θ⁻ − φ⁻; its axial impulse removes the rest), so θ̇⁺ =
    cos φ⁻ θ̇⁻; and the old stance foot, at rest before, leaves with no velocity across
    its (new swing, massless) leg."""
    y = np.array(y, float)
    yp = impact(y)
    th, ph = y[0], y[1]
    assert yp[0] == pytest.approx(th - ph) and yp[1] == pytest.approx(-ph)
    assert yp[2] == pytest.approx(math.cos(ph) * y[2], rel=1e-14)
    n_perp = np.array([-math.cos(yp[0]), -math.sin(yp[0])])  # ⟂ the new stance leg
    v_before = hip_velocity(y[None, :2], y[None, 2:])[0]
    v_after = hip_velocity(yp[None, :2], yp[None, 2:])[0]
    assert v_after @ n_perp == pytest.approx(v_before @ n_perp, rel=1e-13)
    # the new swing foot: hip velocity + swing-leg rotation, across the leg: zero
    psi, psid = yp[0] - yp[1], yp[2] - yp[3]
    assert psi == pytest.approx(th)                            # it is the old stance leg
    e = np.array([math.cos(psi), math.sin(psi)])
    assert (v_after + e * psid) @ e == pytest.approx(0.0, abs=1e-14)

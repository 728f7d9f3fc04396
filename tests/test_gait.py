"""The generic gait layer on toy step models with closed-form fixed points and multipliers."""

import math

import numpy as np
import pytest

from pipeline.dynamics.gait import (Gait, NewtonStop, continuation, continue_in_parameter,
                                    continue_in_slope, fd_rel_step, find_gait,
                                    find_period_two, find_slope_range, floquet, map_jacobian,
                                    newton_fixed_point, stride_map, walks)
from pipeline.dynamics.outcomes import FAILURES, Outcome, StepResult
from pipeline.stability.maps import KneedSpec


class Linear:
    """x' = x*(s) + A (x − x*(s)); falls if |x| > limit or farther than ``basin`` from x*."""

    state_names = ("a", "b")
    symmetric = True

    def __init__(self, A, xstar=lambda s: np.array([0.1 + s, 2 * s]), basin=np.inf,
                 limit=10.0, trivial=0):
        self.A, self.xstar, self.basin, self.limit = np.asarray(A, float), xstar, basin, limit
        self.n_trivial_multipliers = trivial

    def step(self, x0, slope, *, stance="outer", record=False):
        xs = self.xstar(slope)
        if np.max(np.abs(x0)) > self.limit or np.max(np.abs(x0 - xs)) > self.basin:
            return StepResult(Outcome.FALL, None, 0.5, {"detail": "toy fall"})
        return StepResult(Outcome.STEP, xs + self.A @ (x0 - xs), 1.0 + slope,
                          {"step_length": 0.5, "friction_ratio": 0.1 + slope})


class Asymmetric:
    """Outer step x' = A_o x + b_o, inner step x' = A_i x + b_i."""

    state_names = ("a", "b")
    symmetric = False
    Ao, bo = np.array([[0.3, 0.1], [0.0, -0.4]]), np.array([0.2, -0.1])
    Ai, bi = np.array([[0.5, 0.0], [0.2, 0.6]]), np.array([-0.3, 0.05])

    def step(self, x0, slope, *, stance="outer", record=False):
        A, b, t = (self.Ao, self.bo, 0.7) if stance == "outer" else (self.Ai, self.bi, 0.9)
        return StepResult(Outcome.STEP, A @ x0 + b, t, {"step_length": 0.4 if stance == "outer" else 0.6})


class Logistic:
    """x' = r x (1 − x) (1-D); optional FALL near the period-one point."""

    state_names = ("x",)
    symmetric = True

    def __init__(self, r, forbid_period_one=False):
        self.r, self.forbid = r, forbid_period_one

    def step(self, x0, slope, *, stance="outer", record=False):
        x = float(x0[0])
        if not 0 <= x <= 1 or (self.forbid and abs(x - (1 - 1 / self.r)) < 0.1):
            return StepResult(Outcome.FALL, None, 1.0)
        return StepResult(Outcome.STEP, np.array([self.r * x * (1 - x)]), 1.0)


A = np.array([[0.5, 0.2], [-0.1, 0.3]])


def test_newton_finds_closed_form_fixed_point_and_multipliers():
    m = Linear(A)
    g = find_gait(m, 0.05, np.array([1.0, -1.0]))
    assert g.outcome is Outcome.CONVERGED
    assert g.state == pytest.approx([0.15, 0.1], abs=1e-10)
    assert sorted(g.eigenvalues, key=lambda z: z.imag) == pytest.approx(
        sorted(np.linalg.eigvals(A), key=lambda z: z.imag), abs=1e-7)
    assert g.max_abs_eigenvalue == pytest.approx(max(abs(np.linalg.eigvals(A))), abs=1e-7)
    assert g.stable
    assert g.step_period == pytest.approx(1.05) and g.speed == pytest.approx(0.5 / 1.05)
    assert g.metrics["friction_ratio"] == pytest.approx(0.15)
    d = g.to_dict()
    assert d["outcome"] == "converged" and d["fixed_point"]["a"] == pytest.approx(0.15)
    assert all(len(e) == 2 for e in d["eigenvalues"])


def test_unstable_fixed_point_is_found_and_reported_unstable():
    m = Linear(np.array([[-1.5, 0.0], [0.0, 0.2]]))
    g = find_gait(m, 0.0, np.array([0.3, 0.2]))
    assert g.outcome is Outcome.CONVERGED and not g.stable
    assert g.max_abs_eigenvalue == pytest.approx(1.5, abs=1e-7)


def test_trivial_multipliers_are_set_aside():
    m = Linear(np.array([[0.0, 0.0], [0.3, 0.8]]), trivial=1)   # eigenvalues 0, 0.8
    g = find_gait(m, 0.0, np.zeros(2))
    assert len(g.eigenvalues) == 1 and g.eigenvalues[0] == pytest.approx(0.8, abs=1e-7)
    assert abs(g.trivial_eigenvalues[0]) < 1e-7


def test_asymmetric_model_uses_the_two_step_stride_map():
    m = Asymmetric()
    g = find_gait(m, 0.0, np.zeros(2))
    xs = np.linalg.solve(np.eye(2) - m.Ai @ m.Ao, m.Ai @ m.bo + m.bi)
    assert g.state == pytest.approx(xs, abs=1e-10)
    assert sorted(g.eigenvalues.real) == pytest.approx(sorted(np.linalg.eigvals(m.Ai @ m.Ao).real), abs=1e-7)
    assert [s.t_step for s in g.steps] == [0.7, 0.9]
    assert g.step_period == pytest.approx(0.8) and g.stride_period == pytest.approx(1.6)
    assert g.speed == pytest.approx(1.0 / 1.6)
    r = stride_map(m, xs, 0.0)
    assert r.x == pytest.approx(xs)


def test_period_two_of_logistic_map_matches_closed_form():
    r = 3.2
    lo = ((r + 1) - math.sqrt((r - 3) * (r + 1))) / (2 * r)
    hi = ((r + 1) + math.sqrt((r - 3) * (r + 1))) / (2 * r)
    g = find_period_two(Logistic(r), 0.0, np.array([0.5]))
    assert g.outcome is Outcome.PERIOD_TWO
    assert sorted([g.state[0], g.state2[0]]) == pytest.approx([lo, hi], abs=1e-9)
    # multiplier of the two-step map: r²(1 − 2x1)(1 − 2x2) = 4 + 2r − r²
    assert g.eigenvalues[0].real == pytest.approx(4 + 2 * r - r * r, abs=1e-6)
    # period one exists (unstable, λ = 2 − r) and Newton finds it when not forbidden
    g1 = find_gait(Logistic(r), 0.0, np.array([0.7]))
    assert g1.outcome is Outcome.CONVERGED
    assert g1.eigenvalues[0].real == pytest.approx(2 - r, abs=1e-6)


def test_find_gait_reports_period_two_when_period_one_fails():
    g = find_gait(Logistic(3.2, forbid_period_one=True), 0.0, np.array([0.5]))
    assert g.outcome is Outcome.PERIOD_TWO and g.walks


def test_failure_outcomes_are_named():
    m = Linear(np.array([[2.0, 0.0], [0.0, 0.5]]), limit=10.0)
    g = find_gait(m, 0.0, np.array([50.0, 0.0]))
    assert g.outcome is Outcome.FALL and not g.walks and g.reason
    nr = newton_fixed_point(m, np.array([50.0, 0.0]), 0.0)
    assert nr.stop is NewtonStop.STEP_FAILED and nr.step_outcome is Outcome.FALL


def test_walk_records_outcome_per_step():
    # deviation doubles each step from x* = (0.1, 0): fails once |x| > 10
    m = Linear(np.array([[2.0, 0.0], [0.0, 0.5]]), limit=10.0)
    w = walks(m, np.array([0.1 + 0.01, 0.0]), 0.0, 30)
    k_fail = next(k for k in range(30) if 0.1 + 0.01 * 2 ** k > 10)
    assert w.outcome is Outcome.FALL and not w.survived
    assert w.n_steps == k_fail and len(w.steps) == k_fail + 1
    assert w.steps[-1].outcome is Outcome.FALL
    assert w.start_times[3] == pytest.approx(3.0)
    assert w.stance[:3] == ["outer", "inner", "outer"]
    with pytest.raises(ValueError):
        walks(m, np.zeros(2), 0.0, -1)


def test_continuation_in_slope_follows_the_branch():
    m = Linear(A)
    slopes = np.linspace(0.0, 0.5, 6)
    c = continue_in_slope(m, slopes, np.array([0.1, 0.0]))
    for s, g in zip(slopes, c.gaits):
        assert g.state == pytest.approx(m.xstar(s), abs=1e-9)


def test_continuation_step_halving_rescues_a_coarse_grid():
    # x*(s) = (s³, 0) and Newton only converges within 0.3 of x*: the quadratic predictor
    # misses at the jump to s = 1 (0.28 for 1), the bisected sub-steps reach it.
    m = Linear(np.array([[0.5, 0], [0, 0.5]]), xstar=lambda s: np.array([s ** 3, 0.0]), basin=0.3)
    slopes = [0.0, 0.1, 0.2, 1.0]
    bad = continue_in_slope(m, slopes, np.zeros(2), max_halvings=0)
    assert bad.gaits[-1].outcome is not Outcome.CONVERGED
    good = continue_in_slope(m, slopes, np.zeros(2), max_halvings=4)
    assert good.gaits[-1].state == pytest.approx([1.0, 0.0], abs=1e-9)


def test_continuation_in_parameter_and_slope_range():
    c = continue_in_parameter(lambda v: Linear(np.array([[v, 0], [0, 0.1]])), [0.2, 0.6, 0.9],
                              0.0, np.array([0.1, 0.0]))
    assert [g.max_abs_eigenvalue for g in c.gaits] == pytest.approx([0.2, 0.6, 0.9], abs=1e-7)
    # A walker whose fixed point stops existing beyond |s| > 0.3 (basin shrinks to 0)
    class Limited(Linear):
        def step(self, x0, slope, *, stance="outer", record=False):
            if abs(slope) > 0.3 + 1e-9:
                return StepResult(Outcome.FALL, None, 1.0)
            return super().step(x0, slope)
    sr = find_slope_range(Limited(A), np.linspace(-0.5, 0.5, 11), np.array([0.1, 0.0]))
    assert sr.interval() == pytest.approx((-0.3, 0.3))
    assert len(sr.walking()) == 7


class Counting:
    """Wraps a step model and counts its steps."""

    def __init__(self, model):
        self.model, self.n = model, 0
        self.state_names, self.symmetric = model.state_names, model.symmetric

    def step(self, x0, slope, **kw):
        self.n += 1
        return self.model.step(x0, slope, **kw)


class Quadratic(Linear):
    """x' = x* + A d + c d² (componentwise) with d = x − x*: Newton is needed, not one step."""

    def step(self, x0, slope, *, stance="outer", record=False):
        xs = self.xstar(slope)
        d = np.asarray(x0) - xs
        return StepResult(Outcome.STEP, xs + self.A @ d + 0.8 * d ** 2, 1.0, {})


class Noisy(Linear):
    """A linear map whose value carries deterministic noise of amplitude ``eps`` (like an
    integrated map at its tolerance)."""

    eps = 1e-10

    def step(self, x0, slope, *, stance="outer", record=False):
        r = super().step(x0, slope)
        # piecewise constant in x (like an integrator's step-size decisions): F cannot be
        # driven below ~eps
        noise = self.eps * (np.floor(np.asarray(x0) * 1e12) % 7 - 3) / 3
        return StepResult(r.outcome, r.x_next + noise, r.t_step, r.metrics)


def test_newton_from_a_neighbours_jacobian_saves_the_finite_differences():
    A = np.array([[0.4, 0.2], [-0.1, 0.3]])
    m = Counting(Quadratic(A))
    x0 = m.model.xstar(0.01) + np.array([0.02, -0.01])
    fd = newton_fixed_point(m, x0, 0.01)
    n_fd, m.n = m.n, 0
    from_J0 = newton_fixed_point(m, x0, 0.01, J0=A)
    assert fd.converged and from_J0.converged
    assert np.allclose(from_J0.x, fd.x, atol=1e-10)
    assert np.allclose(fd.x, m.model.xstar(0.01), atol=1e-10)
    assert m.n <= n_fd - 2        # the n = 2 finite-difference evaluations are not needed
    # the Jacobian it returns is close to the true one at the fixed point (A)
    assert np.allclose(from_J0.jacobian, A, atol=0.05)


def test_newton_with_a_misleading_J0_still_converges():
    A = np.array([[0.4, 0.2], [-0.1, 0.3]])
    m = Quadratic(A)
    x0 = m.xstar(0.0) + np.array([0.05, 0.05])
    nr = newton_fixed_point(m, x0, 0.0, J0=-5.0 * np.eye(2))
    assert nr.converged and np.allclose(nr.x, m.xstar(0.0), atol=1e-10)


def test_newton_stops_at_the_noise_floor_with_stall_tol():
    m = Noisy(np.array([[0.5, 0.1], [0.0, -0.3]]))
    x0 = m.xstar(0.0) + 0.01
    strict = newton_fixed_point(m, x0, 0.0, tol=1e-13)
    assert not strict.converged                      # below the noise: cannot converge
    nr = newton_fixed_point(m, x0, 0.0, tol=1e-13, stall_tol=1e-8)
    assert nr.converged and nr.residual <= 1e-8
    assert np.max(np.abs(nr.x - m.xstar(0.0))) < 1e-8
    assert nr.iterations < strict.iterations


def test_newton_and_find_gait_stall_at_a_declared_map_noise():
    """A model that declares ``map_noise`` gets stall_tol = 10 × it by default: Newton and
    find_gait converge at its noise floor instead of failing the line search there."""
    class Declared(Noisy):
        map_noise = 1e-10

    A = np.array([[0.5, 0.1], [0.0, -0.3]])
    x0 = Noisy(A).xstar(0.0) + 0.01
    assert not newton_fixed_point(Noisy(A), x0, 0.0, tol=1e-13).converged
    nr = newton_fixed_point(Declared(A), x0, 0.0, tol=1e-13)
    assert nr.converged and nr.residual <= 1e-9
    assert find_gait(Noisy(A), 0.0, x0, tol=1e-13, settle_steps=0).outcome is \
        Outcome.NO_FIXED_POINT
    g = find_gait(Declared(A), 0.0, x0, tol=1e-13, settle_steps=0)
    assert g.outcome is Outcome.CONVERGED
    assert np.max(np.abs(g.state - Noisy(A).xstar(0.0))) < 1e-9


def test_forward_difference_multipliers_match_central():
    A = np.array([[0.4, 0.2], [-0.1, 0.3]])
    m = Quadratic(A)
    xs = m.xstar(0.0)
    central = np.sort_complex(floquet(m, xs, 0.0)[0])
    forward = np.sort_complex(floquet(m, xs, 0.0, central=False)[0])
    exact = np.sort_complex(np.linalg.eigvals(A))
    assert np.allclose(central, exact, atol=1e-8)
    assert np.allclose(forward, exact, rtol=0, atol=1e-5)
    assert not np.allclose(forward, exact, rtol=0, atol=1e-9)   # O(h) error, visible


class Overriding(Linear):
    """``Linear`` whose step overrides x[1] with 0 (declared in ``ignored_inputs``)."""

    ignored_inputs = (1,)

    def __init__(self, A):
        super().__init__(A, xstar=lambda s: np.array([0.1 + s, 0.0]))
        self.calls = 0

    def step(self, x0, slope, *, stance="outer", record=False):
        self.calls += 1
        x = np.array([x0[0], 0.0])
        return super().step(x, slope, stance=stance, record=record)


def test_jacobian_skips_the_inputs_a_model_ignores():
    A = np.array([[0.4, 0.3], [0.2, -0.1]])
    m = Overriding(A)
    x = np.array([0.3, 0.7])
    J = map_jacobian(m, x, 0.0, rel_step=1e-6, central=False)
    assert m.calls == 2                    # P(x) and one column, not two
    # the ignored column is the true one (zero); the other as the map's derivative
    assert J[:, 1] == pytest.approx([0.0, 0.0], abs=0)
    assert J[:, 0] == pytest.approx(A[:, 0], abs=1e-8)


def test_kneed_walker_ignores_the_inputs_it_declares(built):
    """The declaration is true: perturbing θ̇sK (index 5) does not change the step."""
    spec = KneedSpec(built.derivation.walker)
    m = spec.model()
    s = math.radians(-3.0)
    x = spec.guess(s)
    a = m.step(x, s).x_next
    for j in m.ignored_inputs:
        e = np.zeros_like(x)
        e[j] = 0.1
        b = m.step(x + e, s).x_next
        assert np.array_equal(a, b)
    # a component that is not declared does change it
    e = np.zeros_like(x)
    e[4] = 1e-3
    assert not np.array_equal(a, m.step(x + e, s).x_next)


def test_continuation_predictor_is_exact_on_a_cubic_branch():
    """The predictor extrapolates the cubic through the last four points: on a branch
    x(v) = (v³, −v) the guesses from the fifth value on are exact."""
    guesses = []

    def solve(v, guess):
        guesses.append((v, np.array(guess, dtype=float)))
        return Gait(Outcome.CONVERGED, v, ("a", "b"), state=np.array([v ** 3, -v]))

    vals = [0.0, 0.3, 0.5, 0.9, 1.4, 1.6]
    c = continuation(solve, vals, np.array([0.0, 0.0]))
    assert all(g.outcome is Outcome.CONVERGED for g in c.gaits)
    for v, g in guesses[4:]:
        assert g == pytest.approx([v ** 3, -v], abs=1e-12)
    # the fourth guess is the quadratic through three points (exact in b, not in a)
    v, g = guesses[3]
    assert g[1] == pytest.approx(-v) and abs(g[0] - v ** 3) > 1e-3


@pytest.mark.parametrize("noise, step", [(None, 3e-7), (1e-11, 1e-6), (1e-9, 1e-5),
                                         (3e-9, 3e-5), (1e-7, 1e-4)])
def test_fd_rel_step_follows_the_declared_map_noise(noise, step):
    m = Linear(A)
    if noise is not None:
        m.map_noise = noise
    assert fd_rel_step(m, default=3e-7) == pytest.approx(step)


def test_default_jacobian_step_is_the_noise_aware_one():
    """map_jacobian's default step is fd_rel_step: on a map with a kink-free quadratic
    term the forward-difference error is the step times the curvature, so the default
    shows in the result."""
    class Quad(Linear):
        map_noise = 1e-8           # -> step 1e-4

        def step(self, x0, slope, *, stance="outer", record=False):
            r = super().step(x0, slope)
            return StepResult(r.outcome, r.x_next + np.array([x0[0] ** 2, 0.0]), r.t_step)

    m = Quad(A)
    x = np.array([0.5, 0.2])
    J = map_jacobian(m, x, 0.0, central=False)
    # d/dx (x0²) forward difference: 2 x0 + h, h = 1e-4 · max(1, |x0|)
    assert J[0, 0] - A[0, 0] - 2 * x[0] == pytest.approx(1e-4, rel=1e-6)


def test_one_outcome_enum_names_failures_and_walking_apart():
    """Every step failure is ``failed`` and never ``walks``; only a found gait or a walking
    map cell ``walks``; the values are unique (they are what the JSON outputs hold)."""
    assert {o for o in Outcome if o.walks} == {Outcome.CONVERGED, Outcome.PERIOD_TWO,
                                               Outcome.WALKS}
    assert {o for o in Outcome if o.failed} == set(FAILURES)
    assert Outcome.STEP not in FAILURES and not (set(FAILURES) & {o for o in Outcome if o.walks})
    assert len({o.value for o in Outcome}) == len(Outcome)

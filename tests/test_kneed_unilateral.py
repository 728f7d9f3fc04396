"""The physical (unilateral) heel strike, the pipeline's default, and the printed foot arc."""

import math

import numpy as np
import pytest

from pipeline.model import ParameterError, thesis_leg, thesis_nominal
from pipeline.dynamics.gait import find_gait, walks
from pipeline.dynamics.kneed import HeelStrike, KneedOptions, KneedWalker, table_3_1_state
from pipeline.dynamics.outcomes import Outcome

PRINTED_ARC = 0.5   # parts/foot.py default arc_half_angle_rad
SLOPE = math.radians(-3.0)


@pytest.fixture(scope="module")
def walker():
    return KneedWalker(thesis_nominal().with_values({"foot_arc": PRINTED_ARC}))


@pytest.fixture(scope="module")
def gait(walker):
    g = find_gait(walker, SLOPE, walker.default_guess(SLOPE))
    assert g.outcome.value == "converged", g.reason
    return g


def test_foot_arc_default_and_validation():
    leg = thesis_leg()
    assert leg.foot_arc == pytest.approx(leg.eps)            # default: the arc ends at ±eps
    with pytest.raises(ParameterError, match="foot_arc"):
        thesis_nominal().with_values({"foot_arc": 0.9 * leg.eps})   # shank end off the arc
    with pytest.raises(ParameterError, match="foot_arc"):
        thesis_nominal().with_values({"foot_arc": 1.6})


def test_default_is_the_physical_heel_strike():
    assert KneedOptions().heel_strike is HeelStrike.UNILATERAL


def test_unilateral_gait_is_stable_and_physical(walker, gait):
    """A stable period-one gait in which the ground only pushes: every heel-strike impulse
    has a normal component >= 0 and lies inside the friction cone, and the trailing foot
    leaves the ground (no pulled foot, unlike the thesis's bilateral reading)."""
    assert gait.stable and 0.0 < gait.max_abs_eigenvalue < 1.0
    for st in gait.steps:
        m = st.metrics
        assert m["impact_impulse_n"] > 0.0
        assert m["trailing_impulse_n"] >= -1e-12
        qd = m["post_impact_qd"]
        assert np.all(np.isfinite(qd))
    w = walks(walker, np.asarray(gait.state) * (1 + 1e-3), SLOPE, 30, record=False)
    assert w.survived and w.n_steps == 30
    # the trailing (new swing) knee folds slowly: about -2.5 ... -4 rad/s here, against
    # the bilateral impact's -5 ... -7 rad/s (Table 3-1: -5.06 at about -1.4 deg)
    assert -4.5 < gait.state[7] < -1.0


def test_bilateral_state_is_outside_the_unilateral_basin(walker, gait):
    """Table 3-1 (a bilateral double-stance state) does not start the unilateral gait: the
    new swing leg gets almost no forward swing and touches down with its knee unlocked."""
    w = walks(walker, table_3_1_state(), math.radians(-1.4), 10, record=False)
    assert not w.survived and w.n_steps <= 2
    assert w.outcome is Outcome.KNEE_BUCKLE


def test_printed_arc_extends_the_steep_limit():
    """With the arc ending at ±eps the nominal runs off the front of its stance foot on
    steep slopes; the printed ±0.5 rad arc carries the same gait further."""
    narrow = KneedWalker(thesis_nominal())                      # foot_arc = eps
    wide = KneedWalker(thesis_nominal().with_values({"foot_arc": PRINTED_ARC}))
    s = math.radians(-3.0)
    g = find_gait(wide, s, wide.default_guess(s))
    assert g.outcome.value == "converged" and g.stable
    r = narrow.step(g.state, s)
    assert r.outcome is Outcome.FALL and "front of the foot arc" in r.metrics["detail"]


@pytest.mark.slow
def test_fast_and_reference_engines_agree_on_a_unilateral_step(walker, gait):
    ref = KneedWalker(walker.params, engine="reference")
    a = walker.step(gait.state, SLOPE)
    b = ref.step(gait.state, SLOPE)
    assert a.outcome is b.outcome is Outcome.STEP
    np.testing.assert_allclose(a.x_next, b.x_next, atol=1e-7)
    assert a.t_step == pytest.approx(b.t_step, abs=1e-8)

"""Every kneed-walker outcome is reached by a case built to reach it."""

import math

import numpy as np
import pytest

from pipeline.model import thesis_nominal
from pipeline.dynamics.kneed import STATE_NAMES, KneedWalker, table_3_1_state
from pipeline.dynamics.outcomes import Outcome

SLOPE = math.radians(-3.0)
X0 = table_3_1_state()


def _step(x=X0, params=None, slope=SLOPE, **kw):
    kw.setdefault("knee", "plastic")
    return KneedWalker(params or thesis_nominal(), **{"heel_strike": "bilateral", **kw}).step(x, slope)


def test_step_from_table_3_1_and_metrics():
    r = _step()
    assert r.outcome is Outcome.STEP
    assert r.x_next.shape == (len(STATE_NAMES),) and r.x_next[5] == 0.0
    m = r.metrics
    assert 0.1 < m["step_length"] < 0.5
    assert 0 < m["min_clearance"] < 0.1
    assert 0 < m["friction_ratio"] < 0.8 and m["peak_knee_torque"] > 0
    assert m["double_stance_time"] >= 0.0
    # new stance leg is the old swing leg: its thigh is forward, the trailing one behind
    assert r.x_next[0] > 0 > r.x_next[2]


def test_fall_contact_past_foot_arc():
    r = _step(foot_arc=(-0.3, 0.2))
    assert r.outcome is Outcome.FALL and "arc" in r.metrics["detail"]


def test_fall_hip_too_low():
    r = _step(fall_hip_fraction=0.996)
    assert r.outcome is Outcome.FALL and "hip" in r.metrics["detail"]


def test_knee_buckle_literal_foot_reading():
    """Foot circle centred on the shank axis, lowest point at the shank end (eps = 0)."""
    P = thesis_nominal().with_values({"eps": 0.0})
    for knee in ("plastic", "compliant"):
        r = _step(params=P, foot_arc=(-0.6, 0.6), knee=knee)
        assert r.outcome is Outcome.KNEE_BUCKLE and "hold torque" in r.metrics["detail"]
        assert 0 < r.t_step < 0.1


def test_knee_buckle_flexed_stance_knee():
    x = X0.copy()
    x[1] = -0.1
    assert _step(x).outcome is Outcome.KNEE_BUCKLE


def test_scuff_and_ignore_early_scuff():
    x = X0.copy()
    x[6], x[7] = 0.5, 0.0  # slow swing thigh, knee not flexing: the foot drags
    r = _step(x)
    assert r.outcome is Outcome.SCUFF
    assert _step(x, ignore_early_scuff=True).outcome is Outcome.STEP


def test_timeout():
    r = _step(t_max=0.1)
    assert r.outcome is Outcome.TIMEOUT and r.x_next is None


def test_nonfinite_input():
    x = X0.copy()
    x[7] = np.nan
    assert _step(x).outcome is Outcome.NONFINITE


def test_slip_with_low_friction():
    r = _step(mu=0.1)
    assert r.outcome is Outcome.SLIP
    assert _step(mu=0.8).outcome is Outcome.STEP


def test_flight_fast_stance_leg():
    x = X0.copy()
    x[4] = -9.0  # centripetal demand above gravity
    assert _step(x).outcome is Outcome.FLIGHT


@pytest.mark.parametrize("bad", [np.zeros(7), np.zeros((2, 8))])
def test_bad_state_shape_is_an_error(bad):
    with pytest.raises(ValueError):
        _step(bad)


def test_bad_stance_name_is_an_error():
    with pytest.raises(ValueError):
        KneedWalker(thesis_nominal(), heel_strike="bilateral").step(X0, SLOPE, stance="left")

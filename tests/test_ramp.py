"""3D walks (pipeline/sim3d/ramps.py): the thesis's ramps, planar → 3D start, outcomes."""

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pipeline.cli import main
from pipeline.dynamics.kneed import KneedWalker
from pipeline.sim3d import mjcf, ramps

pytestmark = pytest.mark.mujoco

BOM = Path(__file__).resolve().parents[1] / "bom"


@pytest.fixture(scope="module")
def start(built):
    return ramps.planar_start(built.derivation.walker, math.radians(-3.0))


def test_ramps_match_the_thesis():
    r1, r2, r3 = ramps.RAMPS[1], ramps.RAMPS[2], ramps.RAMPS[3]
    assert len(r1.slopes_deg) == 41 and r1.slopes_deg[0] == -1.0 and r1.slopes_deg[-1] == -5.0
    assert np.allclose(np.diff(r1.slopes_deg), -0.1) and r1.plateau_m == 5.0
    assert len(r2.slopes_deg) == 11 and r2.slopes_deg[-1] == 0.0 and r2.plateau_m == 5.0
    assert r3.slopes_deg == (-2.0, -2.5, -3.0, -3.5, -4.0, -4.5, -5.0) and r3.plateau_m == 10.0


def test_surface_is_continuous_and_has_the_plateau_inclines():
    surf = ramps.ramp_surface(ramps.RAMPS[3])
    for a, b in zip(surf.pieces, surf.pieces[1:]):
        end = np.array(a.start_xz) + a.length_m * np.array([math.cos(a.slope_rad), math.sin(a.slope_rad)])
        np.testing.assert_allclose(end, b.start_xz, atol=1e-12)
    # drop over plateau 2 (-2.5 deg, 10 m) is 10 sin 2.5 deg
    z = [surf.point(s)[1] for s in (10.0, 20.0)]
    assert z[0] - z[1] == pytest.approx(10 * math.sin(math.radians(2.5)), rel=1e-12)
    assert surf.plateau_of(25.0) == 2 and surf.end_s == 70.0


def test_knee_stop_torque_closed_form():
    assert ramps.knee_stop_torque(0.0, 5.0, 880, 26, 0.01) == 0.0          # not engaged
    assert ramps.knee_stop_torque(0.02, 0.0, 880, 26, 0.01) == pytest.approx(-8.8)
    assert ramps.knee_stop_torque(0.02, 1.0, 880, 26, 0.01) == pytest.approx(-34.8)
    assert ramps.knee_stop_torque(0.02, -1.0, 880, 26, 0.01) == 0.0        # would pull


def test_settle_steps():
    L = [0.30, 0.20, 0.26, 0.25, 0.255, 0.251, 0.2551, 0.2509, 0.2550]
    # |L_j − L_{j−2}|: j=2..4 > 2 mm (0.04, 0.05, 0.005), j ≥ 5 ≤ 2 mm
    assert ramps.settle_steps(L, tol=0.002) == 5
    assert ramps.settle_steps([0.3, 0.1, 0.3, 0.1, 0.25], tol=0.002) is None
    # a later stride past the band (contact jitter) does not move the end of the transient
    jitter = L + [0.2525, 0.2551, 0.2526]          # j = 9: |0.2525 − 0.2509| ok, j = 10 ok,
    jitter[10] = 0.2580                             # then one 3 mm excursion
    assert ramps.settle_steps(jitter, tol=0.002) == 5
    # three quiet strides in a row are needed: two between jumps are not settled
    d = [0.01, 0.0, 0.0] * 4
    lengths = [0.30, 0.20]
    for x in d:
        lengths.append(lengths[-2] + x)
    assert ramps.settle_steps(lengths, tol=0.002) is None
    assert ramps.settle_steps(lengths + [lengths[-2]], tol=0.002) == len(d)


def test_planar_state_maps_to_double_support(built, spec, start):
    """At the planar fixed point (just after heel strike) both feet touch the ground."""
    surf = ramps.surface((start.slope_rad,), 10.0)
    m = mujoco.MjModel.from_xml_string(mjcf.mjcf_xml(spec, surf.pieces))
    d = mujoco.MjData(m)
    qpos, _ = ramps.state_3d(built.derivation.walker, start, surf)
    for n, v in qpos.items():
        d.qpos[m.jnt_qposadr[m.joint(n).id]] = v
    mujoco.mj_forward(m, d)
    R = spec.body("inner_shank").feet[0].radius_m
    for g in ("outer_left_foot", "outer_right_foot", "inner_foot_0", "inner_foot_1"):
        c = d.geom_xpos[m.geom(g).id]
        _, h, _ = surf.s_and_height(c[0], c[2])
        assert h - R == pytest.approx(0.0, abs=2e-5), g
    stance = d.geom_xpos[m.geom("outer_left_foot").id]
    s, _, _ = surf.s_and_height(stance[0], stance[2])
    assert s == pytest.approx(ramps.START_S_M + R * 0, abs=0.05)


def test_first_step_matches_planar_model(built, spec, start):
    """3D step 1 (same masses, planar constraint) takes the planar step's time and length."""
    params = built.derivation.walker
    sr = KneedWalker(params).step(start.x0, start.slope_rad, stance="outer")
    res = ramps.simulate(spec, params, ramps.surface((start.slope_rad,), 10.0), start,
                         max_steps=1, record=False)
    assert res.n_steps >= 1
    assert res.steps[0].period_s == pytest.approx(sr.t_step, rel=0.02)
    assert res.steps[0].length_m == pytest.approx(sr.metrics["step_length"], rel=0.05)


def test_walks_ten_steps_inside_planar_envelope(built, spec, start):
    res = ramps.simulate(spec, built.derivation.walker,
                         ramps.surface((start.slope_rad,), 10.0), start, max_steps=10,
                         record=False)
    assert res.outcome is ramps.RampOutcome.STEPS_DONE and res.n_steps >= 10


def test_far_outside_envelope_falls_with_named_outcome(built, spec):
    params = built.derivation.walker
    st = ramps.planar_start(params, math.radians(-3.8))
    res = ramps.simulate(spec, params, ramps.surface((math.radians(-10.0),), 10.0), st,
                         max_steps=10, record=False)
    assert not res.outcome.walks
    assert res.outcome.value.startswith("fall") and res.n_steps < 10
    assert res.detail


@pytest.mark.slow
def test_cli_ramp_json(capsys):
    rc = main(["ramp", "--slope-deg", "-10", "--steps", "3", "--json", "--bom", str(BOM)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["outcome"].startswith("fall") and out["walks"] is False
    assert out["plateaus"][0]["slope_deg"] == pytest.approx(-10.0)

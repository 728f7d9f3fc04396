"""``pdw gait`` / ``pdw simulate`` on the reduced models and the kneed walker."""

import json
import math
from dataclasses import fields

import pytest
import yaml

from pipeline.cli import main
from pipeline.dynamics.simplest import GARCIA_LONG
from pipeline.model import PlanarLeg, thesis_nominal


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_gait_simplest_json_matches_garcia(capsys):
    rc, out, _ = run(capsys, "gait", "--model", "simplest", "--slope", "0.009", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("outcome", "fixed_point", "step_period", "step_length", "speed",
                "eigenvalues", "max_abs_eigenvalue", "stable"):
        assert key in d
    assert d["outcome"] == "converged" and d["stable"] is True
    assert d["fixed_point"]["theta"] == pytest.approx(GARCIA_LONG[0], abs=1e-9)
    assert d["fixed_point"]["theta_dot"] == pytest.approx(GARCIA_LONG[1], abs=1e-9)
    assert d["step_period"] == pytest.approx(3.882, abs=1e-3)
    assert all(len(e) == 2 for e in d["eigenvalues"])


def test_gait_compass_slope_deg_and_set(capsys):
    rc, out, _ = run(capsys, "gait", "--model", "compass", "--slope-deg", "3", "--json")
    d = json.loads(out)
    assert rc == 0 and d["fixed_point"]["theta_s"] == pytest.approx(0.2187, abs=1e-3)
    # masses scale out of the motion: doubling both leaves the gait unchanged
    rc, out2, _ = run(capsys, "gait", "--model", "compass", "--slope-deg", "3", "--json",
                      "--set", "m=10", "--set", "m_H=20")
    assert json.loads(out2)["fixed_point"]["theta_s"] == pytest.approx(
        d["fixed_point"]["theta_s"], abs=1e-9)


def test_no_gait_exits_nonzero_with_named_outcome(capsys):
    rc, out, _ = run(capsys, "gait", "--model", "simplest", "--slope", "0.5", "--json")
    assert rc == 1
    assert json.loads(out)["outcome"] in ("fall", "no_fixed_point", "timeout")


def test_bad_set_is_a_clear_error(capsys):
    rc, _, err = run(capsys, "gait", "--model", "compass", "--slope-deg", "3", "--set", "mass=1")
    assert rc == 2 and "allowed" in err
    rc, _, err = run(capsys, "gait", "--model", "simplest", "--slope", "0.009", "--set", "g=2")
    assert rc == 2
    rc, _, err = run(capsys, "gait", "--model", "compass", "--slope-deg", "3", "--state", "1", "2")
    assert rc == 2 and "4 values" in err


def test_help_lists_parameter_names(capsys):
    with pytest.raises(SystemExit):
        main(["gait", "--help"])
    out = capsys.readouterr().out
    assert "outer.m_U" in out and "m_H" in out


def test_sweep_reports_stable_range(capsys):
    rc, out, _ = run(capsys, "gait", "--model", "compass", "--slope-deg", "3",
                     "--sweep-deg", "3", "5", "0.5", "--json")
    d = json.loads(out)
    assert rc == 0
    assert d["stable_interval_deg"][0] == pytest.approx(3.0)
    assert 4.0 <= d["stable_interval_deg"][1] < 4.5


def test_simulate_writes_plot_and_steps(capsys, tmp_path):
    png = tmp_path / "walk.png"
    rc, out, _ = run(capsys, "simulate", "--model", "compass", "--slope-deg", "3",
                     "--steps", "3", "--plot", str(png), "--json")
    d = json.loads(out)
    assert rc == 0 and d["completed_steps"] == 3 and d["outcome"] == "step"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # from a state that falls: exit 1, the failure is named
    rc, out, _ = run(capsys, "simulate", "--model", "simplest", "--slope", "0.009",
                     "--steps", "3", "--state", "0.2", "0.3", "--json")
    d = json.loads(out)
    assert rc == 1 and d["outcome"] == "fall" and d["steps"][0]["outcome"] == "fall"


def test_kneed_rejects_unknown_parameter(capsys):
    rc, _, err = run(capsys, "gait", "--model", "kneed", "--slope-deg", "-3", "--set", "m_X=1")
    assert rc == 2 and "unknown parameter" in err


def test_kneed_heel_strike_conventions(capsys, tmp_path):
    """The thesis's bilateral impact reproduces Table 3-1 (trailing knee folding at about
    -5 rad/s near -1.4 deg); the default physical one is a different, slower-folding gait."""
    P = thesis_nominal()
    leg = {f.name: getattr(P.outer, f.name) for f in fields(PlanarLeg)}
    path = tmp_path / "nominal.yaml"
    path.write_text(yaml.safe_dump({"legs": {"outer": leg, "inner": leg},
                                    "hip": {"M": P.M, "I_H": P.I_H}}))
    rc, out, _ = run(capsys, "gait", "--model", "kneed", "--slope-deg", "-1.4", "--heel-strike",
                     "bilateral", "--params", str(path), "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["outcome"] == "converged"
    assert d["fixed_point"]["dtheta_wK"] == pytest.approx(-5.06, abs=0.15)
    assert math.isclose(d["fixed_point"]["theta_sU"], 0.124, abs_tol=0.005)
    rc, out, _ = run(capsys, "gait", "--model", "kneed", "--slope-deg", "-1.4",
                     "--params", str(path), "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["outcome"] == "converged" and d["stable"]
    assert -3.0 < d["fixed_point"]["dtheta_wK"] < -1.0

"""The command line's boundary: every number of every command is refused at argparse when
non-finite or implausible (exit 2, the flag named, no traceback, nothing written); cheap
names are checked before any expensive work; the top-level handler turns an unexpected
exception into a short message (exit 1) and an interrupt into exit 130."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pipeline.cli as cli
from pipeline.cli import fabrication, gait, maps, parts, report, robust, sim3d, stress
from pipeline.core.errors import PdwError
from pipeline.sim3d import mjcf
from pipeline.strength import fea

REPO = Path(__file__).resolve().parents[1]
PDW = REPO / ".venv" / "bin" / "pdw"
NON_FINITE = re.compile(r"\b(nan|inf|infinity)\b", re.IGNORECASE)

# every command function, to be replaced by one that fails the test if it is reached
COMMAND_FUNCTIONS = [
    (parts, "cmd_parts"), (parts, "cmd_massprops"), (parts, "cmd_inertia"),
    (gait, "run_gait"), (gait, "run_simulate"), (stress, "run_fea"), (stress, "run_stress"),
    (maps, "cmd_maps"), (maps, "cmd_check"), (maps, "cmd_tune"), (robust, "cmd_robust"),
    (report, "cmd_report"), (sim3d, "cmd_mjcf"), (sim3d, "cmd_urdf"), (sim3d, "cmd_ramp"),
    (sim3d, "cmd_compare3d"), (fabrication, "cmd_print"),
]


@pytest.fixture
def unreachable(monkeypatch):
    """Every command's function raises: an argument that gets past argparse exits 1."""
    def reached(args):
        raise AssertionError(f"pdw {args.command} reached its work")
    for module, name in COMMAND_FUNCTIONS:
        monkeypatch.setattr(module, name, reached)


@pytest.fixture
def stl(tmp_path) -> Path:
    path = tmp_path / "bar.stl"
    trimesh.creation.box(extents=(20.0, 5.0, 5.0)).export(path)
    return path


def run(capsys, argv):
    rc = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


# (command line before the flag, flag, values after the bad one for nargs > 1,
#  bad values besides nan/inf/1e308)
NUMBER_FLAGS = [
    (["gait", "--model", "simplest"], "--slope", [], ["1"]),
    (["gait", "--model", "kneed"], "--slope-deg", [], ["-45"]),
    (["gait", "--model", "compass", "--slope-deg", "3"], "--state", ["0", "0", "0"], ["1e3"]),
    (["gait", "--model", "kneed", "--slope-deg", "-3"], "--sweep-deg", ["-2", "-0.1"], ["-90"]),
    (["gait", "--model", "kneed", "--slope-deg", "-3"], "--settle-steps", [], ["-5", "2.5"]),
    (["simulate", "--model", "compass", "--slope-deg", "3"], "--steps", [],
     ["0", "-5", "100000000", str(10 ** 400)]),
    (["simulate", "--model", "compass", "--steps", "3"], "--slope-deg", [], ["31"]),
    (["fea", "{stl}", "--material", "petg", "--fix-plane", "x=min", "--load-plane", "x=max"],
     "--force", ["0", "0"], ["1e300"]),
    (["fea", "{stl}", "--poisson", "0.3", "--force", "1", "0", "0", "--fix-plane", "x=min",
      "--load-plane", "x=max"], "--youngs-modulus-mpa", [], ["-2000", "0"]),
    (["fea", "{stl}", "--youngs-modulus-mpa", "2000", "--force", "1", "0", "0",
      "--fix-plane", "x=min", "--load-plane", "x=max"], "--poisson", [], ["0.5", "-0.1"]),
    (["fea", "{stl}", "--material", "petg", "--force", "1", "0", "0", "--fix-plane", "x=min",
      "--load-plane", "x=max"], "--max-volume-mm3", [], ["-1", "0"]),
    (["fea", "{stl}", "--material", "petg", "--force", "1", "0", "0", "--fix-plane", "x=min",
      "--load-plane", "x=max"], "--refine", [], ["-1", "0", "7"]),
    (["fea", "{stl}", "--material", "petg", "--force", "1", "0", "0", "--fix-plane", "x=min",
      "--load-plane", "x=max"], "--tolerance", [], ["-0.1", "2"]),
    (["stress", "--out", "{out}"], "--jobs", [], ["0", "-1", "5000"]),
    (["inertia", "{stl}"], "--density", [], ["-5", "0", "1e6"]),
    (["parts", "--out", "{out}"], "--jobs", [], ["0"]),
    (["maps", "--out", "{out}"], "--steps", [], ["0", "-5"]),
    (["maps", "--out", "{out}"], "--confirm-tol", [], ["-1", "2"]),
    (["maps", "--out", "{out}"], "--jobs", [], ["0"]),
    (["check"], "--incline-step", [], ["0", "-0.5"]),
    (["check"], "--steps", [], ["0"]),
    (["tune"], "--samples", [], ["0"]),
    (["tune"], "--max-evals", [], ["0", "-3"]),
    (["robust", "--out", "{out}"], "--samples", [], ["0", "-3"]),
    (["robust", "--out", "{out}"], "--seed", [], ["-1", str(2 ** 32)]),
    (["robust", "--out", "{out}"], "--inclines-deg", ["-3"], ["-90"]),
    (["robust", "--out", "{out}"], "--steps", [], ["0"]),
    (["report", "--out", "{out}"], "--gait-step", [], ["0", "-1"]),
    (["report", "--out", "{out}"], "--incline-step", [], ["0"]),
    (["mjcf", "--out", "{out}"], "--slope-deg", [], ["-90"]),
    (["ramp"], "--slope-deg", [], ["45"]),
    (["ramp", "--slope-deg", "-3"], "--steps", [], ["0", "-5", "100000000"]),
    (["compare3d", "--out", "{out}"], "--slopes-deg", ["-3"], ["-60"]),
    (["compare3d", "--out", "{out}"], "--steps", [], ["0"]),
]
NUMBER_CASES = [(pre, flag, rest, bad) for pre, flag, rest, extra in NUMBER_FLAGS
                for bad in ["nan", "inf", "-inf", "1e308", *extra]]


@pytest.mark.parametrize("pre, flag, rest, bad", NUMBER_CASES,
                         ids=[f"{c[0][0]} {c[1]}={c[3][:12]}" for c in NUMBER_CASES])
def test_every_number_flag_refuses_non_finite_and_implausible_values(
        unreachable, stl, tmp_path, capsys, pre, flag, rest, bad):
    out = tmp_path / "out"
    argv = [a.format(stl=stl, out=out) for a in pre]
    if rest:
        argv += [flag, bad, *rest]
    else:
        argv += [f"{flag}={bad}"]   # "=": a leading "-" is the value's, not an option
    rc, stdout, err = run(capsys, argv)
    assert rc == 2, err
    assert f"argument {flag}" in err
    assert "Traceback" not in err and "reached its work" not in err
    assert not out.exists()


@pytest.mark.parametrize("flag, value", [("--set", "m_B=nan"), ("--set", "m_B=1e300"),
                                         ("--set", "m_B"), ("--set", "=1"),
                                         ("--set", "m_B=lots")])
def test_set_values_are_finite_and_bounded(unreachable, capsys, flag, value):
    for pre in (["gait", "--model", "kneed", "--slope-deg", "-3"], ["check"], ["maps"]):
        rc, _, err = run(capsys, [*pre, flag, value])
        assert rc == 2 and "argument --set" in err and "Traceback" not in err


def test_sigma_values_are_finite(unreachable, tmp_path, capsys):
    rc, _, err = run(capsys, ["robust", "--out", tmp_path / "o", "--sigma", "m_U=inf"])
    assert rc == 2 and "argument --sigma: m_U: inf is not a finite number" in err


@pytest.mark.parametrize("sweep, words", [
    (["-1", "-2", "0"], "STEP 0 must be nonzero"),
    (["-1", "-2", "0.1"], "lead from FROM -1 to TO -2"),
    (["-1", "-2", "-0.0001"], "STEP 0.0001 is outside"),
    (["-29", "29", "0.01"], "5801 inclines; at most 1201"),
])
def test_sweep_needs_a_step_leading_from_from_to_to_and_a_bounded_count(
        unreachable, capsys, sweep, words):
    rc, _, err = run(capsys, ["gait", "--model", "kneed", "--slope-deg", "-3",
                              "--sweep-deg", *sweep])
    assert rc == 2 and words in err, err


def test_missing_files_and_folders_are_refused_at_argparse(unreachable, tmp_path, capsys):
    nope = tmp_path / "nope"
    for argv in (["parts", "--bom", nope], ["check", "--bom", nope], ["print", "--bom", nope],
                 ["gait", "--model", "kneed", "--slope-deg", "-3", "--params", nope],
                 ["gait", "--model", "kneed", "--slope-deg", "-3", "--bom", nope],
                 ["robust", "--tolerances", nope], ["inertia", nope, "--density", "1000"],
                 ["fea", nope, "--material", "petg", "--fix-plane", "x=min",
                  "--load-plane", "x=max", "--force", "1", "0", "0"]):
        rc, _, err = run(capsys, argv)
        assert rc == 2 and str(nope.name) in err and "Traceback" not in err


def test_bad_plane_is_refused_at_argparse(unreachable, stl, capsys):
    rc, _, err = run(capsys, ["fea", stl, "--material", "petg", "--fix-plane", "w=min",
                              "--load-plane", "x=max", "--force", "1", "0", "0"])
    assert rc == 2 and "argument --fix-plane" in err


# ----------------------------------------------------------------------------- fea
def test_zero_force_is_refused_before_reading_or_meshing(monkeypatch, stl, capsys):
    def never(*a, **k):
        raise AssertionError("meshed")
    for name in ("analyse", "analyse_cached", "refine"):
        monkeypatch.setattr(fea, name, never)
    monkeypatch.setattr(stress, "read_stl", never)
    rc, out, err = run(capsys, ["fea", stl, "--material", "petg", "--fix-plane", "x=min",
                                "--load-plane", "x=max", "--force", "0", "0", "0", "--json"])
    assert rc == 2 and "--force 0 0 0" in err and "zero force" in err
    assert out == "" and "Traceback" not in err


def _result(value: float) -> fea.FeaResult:
    return fea.FeaResult(**{k: value for k in fea.SUMMARY_KEYS}, fields=None)


def test_fea_result_never_becomes_non_finite():
    with pytest.raises(PdwError, match="overflows"):
        _result(1e10).scaled(1e300)
    with pytest.raises(PdwError, match="not finite"):
        _result(float("nan")).report_mm_mpa()
    assert _result(2e6).scaled(2.0).report_mm_mpa()["max_von_mises_mpa"] == 4.0


# ----------------------------------------------------------------------------- mjcf
def test_mjcf_nan_slope_is_refused_and_writes_nothing(unreachable, tmp_path, capsys):
    rc, _, err = run(capsys, ["mjcf", "--slope-deg", "nan", "--out", tmp_path / "g"])
    assert rc == 2 and "argument --slope-deg: nan is not a finite number" in err
    assert not (tmp_path / "g").exists()


def test_mjcf_writer_refuses_non_finite_numbers(tmp_path):
    with pytest.raises(PdwError, match="non-finite"):
        mjcf._f(float("nan"))
    with pytest.raises(PdwError, match="non-finite"):
        mjcf._v((1.0, float("inf")))
    with pytest.raises(PdwError, match="finite"):
        mjcf.export(None, tmp_path / "g", float("nan"))   # refused before the design is read
    assert not (tmp_path / "g").exists()
    assert mjcf.NON_FINITE_ATTRIBUTE.search('<geom quat="nan 0 nan 0"/>')
    assert not mjcf.NON_FINITE_ATTRIBUTE.search('<geom name="infill" quat="1 0 0 0"/>')


# ----------------------------------------------------------------------------- cheap first
@pytest.fixture
def expensive_forbidden(monkeypatch):
    def never(*a, **k):
        raise AssertionError("expensive work started")
    monkeypatch.setattr(maps, "design_of", never)
    monkeypatch.setattr(maps, "compute", never)
    monkeypatch.setattr(maps.stress, "gate_criterion", never)
    monkeypatch.setattr(maps, "check_design", never)
    monkeypatch.setattr(maps, "compute_maps", never)


@pytest.mark.parametrize("command", ["check", "maps"])
def test_only_and_set_names_are_checked_before_any_expensive_work(
        expensive_forbidden, tmp_path, capsys, command):
    extra = ["--out", tmp_path / "m"] if command == "maps" else []
    rc, _, err = run(capsys, [command, "--only", "I_HH", *extra])
    assert rc == 2 and "--only I_HH" in err and "did you mean 'I_H'" in err
    rc, _, err = run(capsys, [command, "--only", "nosuch", *extra])
    assert rc == 2 and "unknown mapped parameter 'nosuch'" in err
    rc, _, err = run(capsys, [command, "--set", "m_UU=0.1", *extra])
    assert rc == 2 and "did you mean 'm_U'" in err
    assert "expensive work" not in err and not (tmp_path / "m").exists()


def test_gait_set_names_are_checked_before_the_model_is_built(monkeypatch, capsys):
    monkeypatch.setattr(gait, "compute", lambda *a, **k: pytest.fail("built"))
    monkeypatch.setattr(gait.kneed, "KneedWalker", lambda *a, **k: pytest.fail("built"))
    rc, _, err = run(capsys, ["gait", "--model", "kneed", "--slope-deg", "-3", "--bom",
                              REPO / "bom", "--set", "m_BB=0.2"])
    assert rc == 2 and "did you mean 'm_B'" in err
    rc, _, err = run(capsys, ["gait", "--model", "compass", "--slope-deg", "3",
                              "--set", "mH=1"])
    assert rc == 2 and "did you mean 'm_H'" in err


# ----------------------------------------------------------------------------- the handler
GAIT = ["gait", "--model", "simplest", "--slope", "0.009"]


def test_an_unexpected_exception_is_a_short_message_and_exit_1(monkeypatch, capsys):
    def boom(args):
        raise RuntimeError("boom\nsecond line")
    monkeypatch.setattr(gait, "run_gait", boom)
    rc, _, err = run(capsys, GAIT)
    assert rc == 1
    assert "pdw gait: internal error: RuntimeError: boom" in err
    assert "second line" not in err and "Traceback" not in err and "--debug" in err
    for argv in (["--debug", *GAIT], [*GAIT, "--debug"]):
        rc, _, err = run(capsys, argv)
        assert rc == 1 and "Traceback" in err and "RuntimeError: boom" in err


def test_interrupt_exits_130_with_one_line(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(gait, "run_gait", interrupted)
    rc, _, err = run(capsys, GAIT)
    assert rc == 130 and err.strip() == "pdw gait: interrupted"


def test_numerical_warnings_do_not_reach_stderr(monkeypatch, capsys):
    def noisy(args):
        np.log(np.zeros(1))
        warnings.warn("overflow in a falling walker", RuntimeWarning)
        return 0
    monkeypatch.setattr(gait, "run_gait", noisy)
    rc, _, err = run(capsys, GAIT)
    assert rc == 0 and err == ""


def test_project_errors_still_exit_2(monkeypatch, capsys):
    def bad(args):
        raise PdwError("a clear message")
    monkeypatch.setattr(gait, "run_gait", bad)
    rc, _, err = run(capsys, GAIT)
    assert rc == 2 and err.strip() == "error: a clear message"


# ----------------------------------------------------------------------------- fuzzing
FUZZ_NUMBERS = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "-0.0", "0", "-1",
                     str(10 ** 30), str(-10 ** 30), "1e-320", "0x10", "1_000"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10 ** 40, max_value=10 ** 40).map(str),
    st.sampled_from(["", "é", "../x", "-", "--", "ü=1", "=", "1e", "∞", "NaN", " 1"]),
)
FUZZ_FLAGS = [(pre, flag) for pre, flag, rest, _ in NUMBER_FLAGS if not rest]


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(FUZZ_FLAGS), value=FUZZ_NUMBERS)
def test_fuzzed_arguments_never_trace_back(monkeypatch, stl, tmp_path, capsys, case, value):
    """Any value of any number flag: refused (2) or accepted by the stubbed command (0)."""
    def accepted(args):
        print('{"ok": true}')
        return 0
    for module, name in COMMAND_FUNCTIONS:
        monkeypatch.setattr(module, name, accepted)
    pre, flag = case
    out = tmp_path / "fuzz-out"
    argv = [a.format(stl=stl, out=out) for a in pre] + [f"{flag}={value}"]
    rc, stdout, err = run(capsys, argv)
    assert rc in (0, 2), err
    assert "Traceback" not in err
    assert not NON_FINITE.search(stdout)
    assert not out.exists()


@settings(max_examples=60, deadline=None)
@given(slope=FUZZ_NUMBERS, state=st.lists(FUZZ_NUMBERS, min_size=2, max_size=2),
       steps=st.one_of(FUZZ_NUMBERS, st.integers(1, 4).map(str)))
def test_fuzzed_simplest_walker_runs_or_refuses_without_non_finite_output(slope, state, steps):
    """The real commands on the cheap (simplest) model: any outcome but a traceback, and
    nothing non-finite in their JSON."""
    import io
    from contextlib import redirect_stderr, redirect_stdout

    for argv in (["gait", "--model", "simplest", f"--slope={slope}", "--json"],
                 ["simulate", "--model", "simplest", "--slope=0.009", f"--steps={steps}",
                  "--state", *[f"{s}" for s in state], "--json"]):
        o, e = io.StringIO(), io.StringIO()
        with redirect_stdout(o), redirect_stderr(e):
            rc = cli.main(argv)
        assert rc in (0, 1, 2), e.getvalue()
        assert "Traceback" not in e.getvalue() and "internal error" not in e.getvalue()
        assert not NON_FINITE.search(o.getvalue()), o.getvalue()


# ----------------------------------------------------------------------------- end to end
@pytest.mark.parametrize("argv", [   # a process each (imports: seconds): one in the fast tier
    ["gait", "--model", "kneed", "--slope-deg", "nan"],
    pytest.param(["gait", "--model", "kneed", "--slope-deg", "-3", "--sweep-deg", "-1", "-2",
                  "nan"], marks=pytest.mark.slow),
    pytest.param(["ramp", "--slope-deg", "nan"], marks=pytest.mark.slow),
    pytest.param(["simulate", "--model", "simplest", "--slope", "nan", "--steps", "3"],
                 marks=pytest.mark.slow),
])
def test_installed_pdw_exits_2_without_a_traceback(tmp_path, argv):
    exe = [str(PDW)] if PDW.exists() else [sys.executable, "-m", "pipeline.cli"]
    p = subprocess.run(exe + argv, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 2 and "Traceback" not in p.stderr and "error:" in p.stderr
    assert list(tmp_path.iterdir()) == []

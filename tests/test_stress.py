"""Fall-load stress check: beam hand computations, the load-case file's validation, the
fall load from the design, the unit-load cache (a mass-only edit re-solves nothing), and
the gate failing with the part's name.

Cheap: the FEA cases used here are the tiny TPU knee stop and one small knee piece; one
cache ($PDW_CACHE_DIR, parts and unit-load solutions) serves the whole module, so each is
solved once."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.cli.maps import stress_criterion
from pipeline.core.errors import ValidationError
from pipeline.design.bom import load_bom
from pipeline.design.build import compute
from pipeline.strength import beams, fea, stress
from pipeline.strength.loads import BeamCase, BeamPoint, TableRow, load_cases

REPO = Path(__file__).resolve().parents[1]
BOM = REPO / "bom"


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PDW_CACHE_DIR", str(tmp_path_factory.mktemp("stress-cache")))
        yield


def copy_bom(tmp_path: Path, loads_text: str | None = None, targets_sub=None,
             bought_sub=None) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    if loads_text is not None:
        (d / "loads.yaml").write_text(loads_text)
    for name, sub in (("targets.yaml", targets_sub), ("bought.yaml", bought_sub)):
        if sub is not None:
            t = (d / name).read_text()
            new = re.sub(sub[0], sub[1], t, flags=re.M)
            assert new != t
            (d / name).write_text(new)
    return d


def design_of(bom_dir: Path):
    return compute(bom_dir, progress=False)


SMALL = """\
settings: {refine_levels: 2, target_elements: 200}
fea:
  knee_stop:
    table: {part: knees, component: knee stop (TPU)}
    part: knee_stop
    fixed: [knee_stop.glue_face]
    load: {at: [knee_stop.contact_face], direction: [0, 0, -1], share: 1.0}
beams:
  outer_shank_shaft:
    table: {part: outer shank, component: shaft, thesis_mpa: 3.409}
    shaft: shaft_6x300
    axial_share: 1.0
  hip_shaft_inner_flying:
    table: {part: hip, component: "shaft, inner leg flying", thesis_mpa: 99.81}
    shaft: shaft_6x300
    supports:
      - {part: hip_joint_thigh_outer, region: hip.shaft_passage}
      - {part: hip_joint_thigh_outer, region: hip.shaft_passage, mirror: true}
    loads:
      - {part: hip_weight, region: origin, share: 0.35}
      - {part: hip_weight, region: origin, mirror: true, share: 0.35}
"""


# ----------------------------------------------------------------------------- beams
def test_two_support_beam_matches_simply_supported_closed_form():
    bl, (r1, r2) = stress.two_support_beam([0.0, 0.2], [(0.05, 100.0)])
    ref = beams.simply_supported_point_load(0.2, 100.0, 0.05)
    assert bl.max_moment_nm == pytest.approx(ref.max_moment_nm)      # P a b / L = 3.75
    assert bl.max_moment_nm == pytest.approx(100 * 0.05 * 0.15 / 0.2)
    assert bl.max_shear_n == pytest.approx(ref.max_shear_n)
    assert (r1, r2) == pytest.approx((75.0, 25.0))


def test_two_support_beam_overhang_is_a_cantilever_at_the_support():
    # load 12 mm beyond the second support: M at that support = P * 12 mm
    bl, (r1, r2) = stress.two_support_beam([0.102, 0.118], [(0.130, 110.0)])
    assert bl.max_moment_nm == pytest.approx(110.0 * 0.012)
    assert r1 + r2 == pytest.approx(110.0)
    assert r2 == pytest.approx(110.0 * 0.028 / 0.016)  # ΣM about the first support
    # shear: |R1| = 82.5 N between the supports, P = 110 N on the overhang
    assert r1 == pytest.approx(-82.5)
    assert bl.max_shear_n == pytest.approx(110.0)


def test_hip_shaft_case_matches_hand_computation():
    """Supports ±110 mm, 0.35 F at ±60 mm, 0.15 F at ±28 mm, Ø6 stainless, F = 110 N."""
    bom = load_bom(BOM)
    pts = lambda zs: tuple(BeamPoint(f"p{i}", z, s) for i, (z, s) in enumerate(zs))
    case = BeamCase("hip", TableRow("hip", "shaft", 99.81), "shaft_6x300", 0.0,
                    pts([(-0.110, 0), (0.110, 0)]),
                    pts([(0.060, 0.35), (-0.060, 0.35), (0.028, 0.15), (-0.028, 0.15)]))
    F = 110.0
    res = stress.analyse_beam(case, bom, F)
    # by hand: R = F/2 each; M(28 mm) = R*0.082 - 0.35F*0.032 (largest, constant-ish middle)
    m = 0.5 * F * 0.082 - 0.35 * F * 0.032
    d = 0.006
    sigma = m * 32 / (math.pi * d ** 3)
    tau = 4 / 3 * (0.5 * F) / (math.pi / 4 * d ** 2)
    vm = math.sqrt(sigma ** 2 + 3 * tau ** 2)
    assert res.loads.max_moment_nm == pytest.approx(m)
    assert res.stress.von_mises_pa == pytest.approx(vm)
    assert res.stress.safety_factor == pytest.approx(530e6 / vm)


def test_hip_case_positions_come_from_the_assembly():
    bom = load_bom(BOM)
    cases = {c.name: c for c in load_cases(bom).beams}
    hip = cases["hip_shaft_inner_flying"]
    seg = bom.segments[next(s for s in bom.segments if s.value == "hip")]
    weight = next(p for p in seg.placements if p.part == "hip_weight")
    zs = sorted(p.z_m for p in hip.loads if p.label.startswith("hip_weight"))
    assert zs == pytest.approx([-weight.position[2], weight.position[2]])
    assert sum(p.share for p in hip.loads) == pytest.approx(1.0)


def test_axial_shaft_stress_is_f_over_a():
    bom = load_bom(BOM)
    case = BeamCase("s", TableRow("outer shank", "shaft", None), "shaft_6x300", 1.0, (), ())
    res = stress.analyse_beam(case, bom, 110.0)
    assert res.stress.von_mises_pa == pytest.approx(110.0 / (math.pi / 4 * 0.006 ** 2))
    assert res.stress.von_mises_pa / 1e6 == pytest.approx(3.89, abs=0.01)  # F / A at 110 N


def test_beam_at_a_load_is_the_unit_load_result_scaled():
    bom = load_bom(BOM)
    case = {c.name: c for c in load_cases(bom).beams}["hip_shaft_inner_flying"]
    unit = stress.unit_beam(case, bom)
    at = stress.analyse_beam(case, bom, 123.4)
    assert at.stress.von_mises_pa == pytest.approx(123.4 * unit.stress.von_mises_pa, rel=1e-12)
    assert at.loads.max_moment_nm == pytest.approx(123.4 * unit.loads.max_moment_nm, rel=1e-12)
    assert at.stress.safety_factor == pytest.approx(
        unit.stress.strength_pa / (123.4 * unit.stress.von_mises_pa), rel=1e-12)
    # and equal to the beam solved directly at that load
    direct, _ = stress.two_support_beam([s.z_m for s in case.supports],
                                        [(p.z_m, p.share * 123.4) for p in case.loads])
    assert at.loads.max_moment_nm == pytest.approx(direct.max_moment_nm, rel=1e-12)
    assert at.loads.max_shear_n == pytest.approx(direct.max_shear_n, rel=1e-12)


# ----------------------------------------------------------------------------- fall load
@pytest.fixture(scope="module")
def small_bom(tmp_path_factory) -> Path:
    """bom/ with the SMALL load cases (one TPU FEA case, two shafts)."""
    return copy_bom(tmp_path_factory.mktemp("small"), SMALL)


@pytest.fixture(scope="module")
def small_design(small_bom):
    return design_of(small_bom)


@pytest.fixture(scope="module")
def small_report(small_design):
    return stress.run(small_design, jobs=1)


@pytest.mark.slow
def test_fall_load_is_factor_times_design_mass_times_g(small_design, small_report):
    rep = small_report
    mass = sum(s.props.mass_kg for s in small_design.segments.values())
    factor = small_design.bom.targets.fall_load_factor
    assert rep.total_mass_kg == pytest.approx(mass, rel=1e-12)
    assert rep.g_m_s2 == small_design.walker.g == 9.81
    assert rep.load_n == pytest.approx(factor * mass * 9.81, rel=1e-12)
    assert rep.load_n == small_design.fall_load_n
    axial = next(r for r in rep.rows if r.case == "outer_shank_shaft")
    assert axial.value == pytest.approx(rep.load_n / (math.pi / 4 * 36e-6) / 1e6)
    knee_stop = next(o for o in rep.outcomes if o.case.name == "knee_stop")
    assert knee_stop.force_n == pytest.approx((0.0, 0.0, -rep.load_n))


@pytest.mark.slow
def test_mass_only_edit_reuses_the_unit_load_solutions(tmp_path, monkeypatch, small_report):
    """hip weight × 1.1: a new fall load, no new FEA solve, every stress × F'/F."""
    d = copy_bom(tmp_path, SMALL, bought_sub=(r"^(  hip_weight:(?:\n    .*)*?\n    mass_g: )797$",
                                              r"\g<1>876.7"))
    heavier = design_of(d)

    def no_solve(*args, **kwargs):
        raise AssertionError("a mass-only edit must not solve an FEA case again")

    monkeypatch.setattr(fea, "tetrahedralise", no_solve)
    monkeypatch.setattr(fea, "solve_mesh", no_solve)
    rep = stress.run(heavier, jobs=2)
    ratio = rep.load_n / small_report.load_n
    assert ratio > 1.01
    assert rep.load_n == pytest.approx(heavier.bom.targets.fall_load_factor
                                       * heavier.total_mass_kg * 9.81, rel=1e-12)
    before = {r.case: r for r in small_report.rows}
    for r in rep.rows:
        b = before[r.case]
        assert r.value == pytest.approx(b.value * ratio, rel=1e-12), r.case
        assert r.safety_factor == pytest.approx(b.safety_factor / ratio, rel=1e-12), r.case
    ks, ks0 = rep.outcomes[0], small_report.outcomes[0]
    assert ks.final.max_displacement_m == pytest.approx(ks0.final.max_displacement_m * ratio,
                                                        rel=1e-12)
    assert ks.relative_change == ks0.relative_change and ks.converged == ks0.converged


TWO_TPU = """\
settings: {refine_levels: 2, target_elements: 200}
fea:
  sole:
    table: {part: feet, component: sole (TPU)}
    part: sole
    fixed: [sole.seat_arc]
    load: {at: [sole.contact_arc], direction: [0, -1, 0], share: 1.0}
  knee_stop:
    table: {part: knees, component: knee stop (TPU)}
    part: knee_stop
    fixed: [knee_stop.glue_face]
    load: {at: [knee_stop.contact_face], direction: [0, 0, -1], share: 0.5}
"""


@pytest.mark.slow
def test_worker_processes_and_the_cache_give_the_uncached_serial_result(tmp_path):
    design = design_of(copy_bom(tmp_path, TWO_TPU))
    parallel = stress.run(design, jobs=2)          # both cases pending: two workers
    serial = stress.run(design, use_cache=False, jobs=1)
    cached = stress.run(design, jobs=1)            # both from the store
    for rep in (parallel, cached):
        assert [r.case for r in rep.rows] == [r.case for r in serial.rows] == ["sole", "knee_stop"]
        assert [r.detail for r in rep.rows] == [r.detail for r in serial.rows]
        assert [r.safety_factor for r in rep.rows] == [r.safety_factor for r in serial.rows]
    half = next(o for o in serial.outcomes if o.case.name == "knee_stop")
    assert half.magnitude_n == pytest.approx(0.5 * serial.load_n, rel=1e-15)


# ----------------------------------------------------------------------------- gate
def test_gate_fails_naming_the_weak_part(tmp_path):
    d = copy_bom(tmp_path, SMALL, (r"^stress_safety_factor:\s*[0-9.]+", "stress_safety_factor: 50"))
    value, limit, passed, detail = stress.gate_criterion(design_of(d))
    assert passed is False
    assert "hip_shaft_inner_flying" in detail and "knee_stop" in detail
    assert "outer_shank_shaft" not in detail     # SF ≈ 138 > 50
    assert limit == ">= 50"

    crit = stress_criterion(design_of(d))
    assert crit.passed is False and "hip_shaft_inner_flying" in crit.detail


def test_gate_fails_when_the_load_factor_is_raised_100x(tmp_path):
    d = copy_bom(tmp_path, SMALL, (r"^fall_load_factor:\s*[0-9.]+", "fall_load_factor: 300"))
    _, _, passed, detail = stress.gate_criterion(design_of(d))
    assert passed is False and "hip_shaft_inner_flying" in detail


def test_cli_writes_deterministic_json_and_exits_1_on_failure(tmp_path, capsys):
    d = copy_bom(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["stress", "--bom", str(d), "--out", str(out), "--jobs", "1"]) == 0
    first = (out / "stress.json").read_bytes()
    assert main(["stress", "--bom", str(d), "--out", str(out), "--json", "--jobs", "1"]) == 0
    assert (out / "stress.json").read_bytes() == first
    doc = json.loads(first)
    assert doc["passed"] is True and [r["case"] for r in doc["rows"]][0] == "outer_shank_shaft"
    d2 = copy_bom(tmp_path / "b", SMALL, (r"^stress_safety_factor:\s*[0-9.]+", "stress_safety_factor: 50"))
    capsys.readouterr()
    assert main(["stress", "--bom", str(d2), "--out", str(tmp_path / "o2")]) == 1
    assert "FAIL" in capsys.readouterr().out


# ----------------------------------------------------------------------------- validation
def _line_of(text: str, needle: str) -> int:
    return next(i for i, l in enumerate(text.splitlines(), 1) if needle in l)


def _problems(tmp_path, text) -> list[str]:
    d = copy_bom(tmp_path, text)
    with pytest.raises(ValidationError) as e:
        load_cases(load_bom(d))
    return e.value.problems


def test_unknown_region_gets_file_line_key_and_did_you_mean(tmp_path):
    text = SMALL.replace("knee_stop.contact_face]", "knee_stop.contact_fase]")
    probs = _problems(tmp_path, text)
    line = _line_of(text, "contact_fase")
    assert any(f"loads.yaml:{line}: fea.knee_stop.load.at[0]:" in p and "'knee_stop.contact_fase'" in p
               and "did you mean 'knee_stop.contact_face'" in p for p in probs), probs


def test_unknown_part_and_region_of_a_beam_point(tmp_path):
    text = SMALL.replace("part: hip_weight, region: origin, share: 0.35}",
                         "part: hip_wieght, region: origin, share: 0.35}", 1)
    text = text.replace("region: hip.shaft_passage, mirror", "region: hip.shaft_pasage, mirror")
    probs = _problems(tmp_path, text)
    assert any(f":{_line_of(text, 'hip_wieght')}: beams.hip_shaft_inner_flying.loads[0].part:" in p
               and "did you mean 'hip_weight'" in p for p in probs), probs
    assert any(f":{_line_of(text, 'shaft_pasage')}: beams.hip_shaft_inner_flying.supports[1].region:" in p
               and "did you mean 'hip.shaft_passage'" in p for p in probs), probs


@pytest.mark.parametrize("share", ["0", "1.5", "-0.2"])
def test_share_outside_0_1_is_rejected(tmp_path, share):
    text = SMALL.replace("direction: [0, 0, -1], share: 1.0", f"direction: [0, 0, -1], share: {share}")
    probs = _problems(tmp_path, text)
    line = _line_of(text, f"share: {share}")
    assert any(f"loads.yaml:{line}: fea.knee_stop.load.share:" in p and "outside (0, 1]" in p
               for p in probs), probs


def test_unknown_printed_part_and_key(tmp_path):
    text = SMALL.replace("part: knee_stop\n", "part: knee_stopp\n").replace("shaft: shaft_6x300\n    axial",
                                                                           "shaft: shaft_6x300\n    axal_share: 1\n    axial", 1)
    probs = _problems(tmp_path, text)
    assert any("fea.knee_stop.part:" in p and "did you mean 'knee_stop'" in p for p in probs), probs
    assert any("beams.outer_shank_shaft.axal_share: unknown key; did you mean 'axial_share'" in p
               for p in probs), probs


def test_default_load_file_is_valid_and_covers_table_4_1():
    bom = load_bom(BOM)
    lc = load_cases(bom)
    thesis = sorted(c.table.thesis_mpa for c in (*lc.fea, *lc.beams) if c.table.thesis_mpa)
    # Table 4-1: all 14 rows
    assert thesis == sorted([0.834, 1.692, 0.975, 1.670, 3.409, 11.742, 11.221, 1.494, 0.885,
                             0.933, 24.177, 10.515, 99.81, 178.073])


@pytest.mark.slow
def test_refinement_not_converged_is_reported(tmp_path):
    text = """\
settings: {refine_levels: 2, target_elements: 300, convergence_tolerance: 1.0e-9}
fea:
  outer_shank_upper:
    table: {part: outer shank, component: upper (PETG knee), thesis_mpa: 1.670}
    part: knee_joint_shank_outer
    fixed: [knee.shaft_bore]
    load: {at: [shank.bottom_face], direction: [0, -1, 0], share: 1.0}
"""
    d = copy_bom(tmp_path, text)
    rep = stress.run(design_of(d), jobs=1)
    row = rep.rows[0]
    assert row.detail["converged"] is (row.detail["relative_change"] < 1e-9)
    if not row.detail["converged"]:
        assert "NO" in stress.table(rep)
    assert len(row.detail["levels"]) == 2
    # robust peak <= peak, and the safety factor uses the knocked-down PETG strength
    assert row.value <= row.detail["peak_mpa"]
    assert row.strength == pytest.approx(55 * 0.6)
    assert row.safety_factor == pytest.approx(row.strength / row.value)

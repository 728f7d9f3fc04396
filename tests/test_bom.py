"""Tests of pipeline.design.bom: the default bom/ loads, SI conversion, quantity accounting
and one clear message (file, line, key) per bad input."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from parts.registry import GENERATORS
from pipeline.core.errors import ValidationError
from pipeline.design.bom import (BoxPrimitive, CylinderPrimitive, MassSource, PartKind,
                                 PointPrimitive, SegmentName, TubePrimitive, load_bom,
                                 rotation_from_axis, rotation_from_euler_deg)

BOM = Path(__file__).resolve().parents[1] / "bom"


@pytest.fixture(scope="module")
def bom():
    return load_bom(BOM)


# --------------------------------------------------------------------------- default BOM
def test_default_bom_loads(bom):
    assert set(bom.segments) == set(SegmentName)
    assert len(bom.hash) == 64
    assert bom.knee_stop.stiffness_nm_per_rad == 880.0
    assert bom.knee_stop.damping_nms_per_rad == 26.0
    assert bom.knee_stop.hyperextension_rad == pytest.approx(math.pi / 180)


# The thesis's parts list (its bill of materials), typed in independently of bom/*.yaml
THESIS_QUANTITIES = {
    "shaft_4x50": 2, "shaft_4x100": 2, "shaft_6x200": 8, "shaft_6x300": 5, "cf_tube_12p7x300": 1,
    "collar_4mm": 10, "collar_6mm": 24, "hub_6mm": 24, "bearing_604zz": 8, "bearing_mf126zz": 12,
    "pulley_gt2_16t_4mm": 1, "pulley_gt2_16t_6mm": 5, "idler_gt2_16t_smooth": 8,
    "idler_gt2_16t_toothed": 4, "belt_gt2_600": 2, "screw_nylon_m2p5x6": 16,
    "screw_nylon_m2p5x10": 12, "nut_nylon_m2p5": 28, "screw_m3x10": 64, "screw_m3x14": 8,
    "screw_m3x20": 32, "screw_m3x25": 12, "nut_m3": 116, "washer_m3": 128, "hip_weight": 2,
    "thigh_mass": 2,
    "imu_counterweight": 3, "clamp": 4, "hip_joint_thigh_outer": 2, "idler_base_smooth": 4,
    "idler_base_toothed": 2, "imu_base_outer": 2, "knee_joint_thigh_outer": 2,
    "hip_joint_thigh_inner": 1, "imu_base_inner": 1, "knee_joint_thigh_inner": 1,
    "knee_joint_shank_outer": 2, "foot_outer": 2, "knee_joint_shank_inner": 1, "foot_inner": 2,
    "spacer_id4_l3p45": 4, "spacer_id4_l21": 2, "spacer_id6_l2": 2, "spacer_id6_l3p45": 4,
    "spacer_id6_l10": 8, "spacer_id6_l11": 1, "spacer_id6_l21": 2, "spacer_id6_l34": 2,
    "spacer_id6_l15": 4, "sole": 4, "clamping_ring": 4, "knee_stop": 4,
}


def test_thesis_quantities(bom):
    for name, q in THESIS_QUANTITIES.items():
        assert bom.part(name).quantity == q, name
    # one BNO055 per foot (4) and per thigh (2 outer + 1 inner)
    assert bom.bought["imu_bno055"].quantity == 7


def test_every_part_accounted_for(bom):
    placed = {}
    for seg in bom.segments.values():
        for p in seg.placements:
            placed[p.part] = placed.get(p.part, 0) + p.quantity * (2 if p.mirror_z else 1)
    for name, part in {**bom.bought, **bom.printed}.items():
        assert placed.get(name, 0) + part.spare == part.quantity, name
    assert set(placed) <= set(bom.bought) | set(bom.printed)


def test_spacer_lengths_match_names(bom):
    for name, part in bom.printed.items():
        if part.generator == "spacer":
            id_mm, l_mm = name.split("_")[1:]
            assert part.params.inner_diameter_mm == float(id_mm[2:])
            assert part.params.length_mm == float(l_mm[1:].replace("p", "."))


def test_si_conversion(bom):
    shaft = bom.bought["shaft_6x200"]
    assert isinstance(shaft.geometry, CylinderPrimitive)
    assert shaft.geometry.diameter_m == pytest.approx(0.006)
    assert shaft.geometry.length_m == pytest.approx(0.2)
    assert shaft.mass_kg == pytest.approx(7930 * math.pi / 4 * 0.006 ** 2 * 0.2)   # from_density
    assert shaft.mass_source is MassSource.ESTIMATE
    b604 = bom.bought["bearing_604zz"]
    assert b604.mass_kg == pytest.approx(0.0021)
    assert isinstance(b604.geometry, TubePrimitive)
    assert (b604.geometry.outer_diameter_m, b604.geometry.inner_diameter_m,
            b604.geometry.length_m) == pytest.approx((0.012, 0.004, 0.004))
    assert isinstance(bom.bought["screw_m3x10"].geometry, PointPrimitive)
    assert isinstance(bom.bought["imu_bno055"].geometry, BoxPrimitive)
    ss = bom.materials["stainless_steel"]
    assert ss.yield_strength_pa == pytest.approx(530e6)
    assert bom.materials["petg"].tensile_strength_pa == pytest.approx(55e6)
    assert bom.materials["pet_thesis_fea"].tensile_strength_pa == pytest.approx(57.3e6)
    assert bom.materials["petg"].youngs_modulus_pa == pytest.approx(2.1e9)
    thigh = bom.segments[SegmentName.OUTER_THIGH]
    assert thigh.length_m == pytest.approx(0.276)
    assert bom.segments[SegmentName.OUTER_SHANK].length_m == pytest.approx(0.324)
    assert bom.segments[SegmentName.HIP].length_m is None
    foot = bom.segments[SegmentName.INNER_SHANK].foot
    assert foot.radius_m == pytest.approx(0.12) and foot.eps_rad == pytest.approx(0.3662)
    cx, cy, _ = foot.centre_m(0.324)
    assert math.hypot(0 - cx, 0.324 - cy) == pytest.approx(0.12)     # shank end on the circle
    shaft_line = next(p for p in thigh.placements if p.label == "rear thigh shaft")
    assert shaft_line.position_m == pytest.approx((-0.020, 0.140, 0.110))
    assert shaft_line.part_kind is PartKind.BOUGHT
    assert shaft_line.rotation_matrix @ np.array([0, 0, 1.0]) == pytest.approx([0, 1, 0])
    ps = bom.printed["foot_outer"].print
    assert ps.line_width_m == pytest.approx(0.00045) and ps.layer_height_m == pytest.approx(0.0002)


def test_printed_params_are_generator_dataclasses(bom):
    for part in bom.printed.values():
        assert isinstance(part.params, GENERATORS[part.generator].params_type), part.name
    assert bom.printed["foot_inner"].params.variant.value == "inner"
    assert bom.printed["foot_outer"].params.radius_mm == pytest.approx(120.0)


def test_targets(bom):
    t = bom.targets
    for name in ("m_U", "I_U", "L_U", "l_U", "m_B", "I_B", "L_B", "l_B", "l_BX", "k", "d",
                 "I_H", "M", "R", "eps"):
        assert name in t.parameters
    assert t.parameters["l_BX"].range == pytest.approx((0.0167, 0.0287))
    assert t.parameters["m_U"].margin == pytest.approx(0.1 * 0.2)
    assert t.parameters["M"].range is None and t.parameters["M"].margin == 0.0
    axis = t.map_incline.values_deg()
    assert len(axis) == 61 and axis[0] == 0.0 and axis[-1] == pytest.approx(-6.0)
    assert t.fall_load_factor == 3.0 and t.stress_safety_factor == 2.0
    assert t.walk_incline_rad[1] == pytest.approx(math.radians(-3.5))


def test_rotations_are_proper():
    for axis in ([0, 1, 0], [0.15, 0.99, 0], [0, 0, -1], [1, 1, 1], [0.01, 0, 1]):
        r = np.array(rotation_from_axis(axis))
        assert r @ r.T == pytest.approx(np.eye(3), abs=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)
        assert r[:, 2] == pytest.approx(np.array(axis) / np.linalg.norm(axis))
    r = np.array(rotation_from_euler_deg((0, -90, 0)))
    assert r @ np.array([0, 0, 1.0]) == pytest.approx([-1, 0, 0], abs=1e-12)


def test_mirror_pose(bom):
    line = next(p for p in bom.segments[SegmentName.OUTER_THIGH].placements if p.mirror_z)
    (p0, r0, m0), (p1, r1, m1) = line.poses()
    assert not m0 and m1
    assert p1 == pytest.approx(p0 * np.array([1, 1, -1]))


# --------------------------------------------------------------------------- bad inputs
def _copy(tmp_path: Path) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    return d


def _edit(d: Path, name: str, old: str, new: str, count: int = 1) -> int:
    """Replace ``old`` by ``new`` in ``d/name`` (must occur); return the 1-based line of the edit."""
    path = d / name
    text = path.read_text()
    assert old in text, old
    line = text[: text.index(old)].count("\n") + 1
    path.write_text(text.replace(old, new, count))
    return line


def _problems(d: Path) -> list[str]:
    with pytest.raises(ValidationError) as exc:
        load_bom(d)
    return exc.value.problems


def _one(problems: list[str], *must: str) -> str:
    hits = [p for p in problems if all(m in p for m in must)]
    assert len(hits) == 1, (must, problems)
    return hits[0]


def test_unknown_key_did_you_mean(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "    source_note: stainless density x solid cylinder D6 x 200",
                 "    sorce_note: stainless density x solid cylinder D6 x 200")
    probs = _problems(d)
    msg = _one(probs, f"bought.yaml:{line}:", "parts.shaft_6x200.sorce_note")
    assert "did you mean 'source_note'" in msg
    assert len(probs) == 1                      # no extra "missing source_note"


def test_unit_typo_mass_kg(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "    mass_g: 2.1\n", "    mass_kg: 0.0021\n")
    probs = _problems(d)
    msg = _one(probs, f"bought.yaml:{line}:", "parts.bearing_604zz.mass_kg")
    assert "wrong unit" in msg and "'mass_g'" in msg and "grams" in msg
    assert len(probs) == 1


def test_typo_lenght_mm(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "{kind: cylinder, diameter_mm: 4, length_mm: 50}",
                 "{kind: cylinder, diameter_mm: 4, lenght_mm: 50}")
    probs = _problems(d)
    msg = _one(probs, f"bought.yaml:{line}:", "parts.shaft_4x50.geometry.lenght_mm")
    assert "did you mean 'length_mm'" in msg
    assert len(probs) == 1


def test_wrong_type(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "materials.yaml", "    density_kg_m3: 1270", "    density_kg_m3: heavy")
    msg = _one(_problems(d), f"materials.yaml:{line}:", "materials.petg.density_kg_m3")
    assert "'heavy'" in msg and "finite number" in msg


def test_missing_key(tmp_path):
    d = _copy(tmp_path)
    text = (d / "materials.yaml").read_text()
    line = text[: text.index("  tpu:")].count("\n") + 1
    _edit(d, "materials.yaml", "    source: Typical TPU 95A", "    # Typical TPU 95A")
    msg = _one(_problems(d), f"materials.yaml:{line}:", "materials.tpu")
    assert "missing key 'source'" in msg


def test_negative_mass(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "    mass_g: 797", "    mass_g: -3")
    msg = _one(_problems(d), f"bought.yaml:{line}:", "parts.hip_weight.mass_g")
    assert "-3" in msg and "> 0" in msg


def test_zero_dimension(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "diameter_mm: 6, length_mm: 300}", "diameter_mm: 0, length_mm: 300}")
    msg = _one(_problems(d), f"bought.yaml:{line}:", "parts.shaft_6x300.geometry.diameter_mm")
    assert "> 0" in msg


def test_zero_generator_dimension(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printed.yaml", "{inner_diameter_mm: 6.0, length_mm: 11.0}",
                 "{inner_diameter_mm: 6.0, length_mm: 0}")
    msg = _one(_problems(d), f"printed.yaml:{line}:", "parts.spacer_id6_l11.params.length_mm")
    assert "> 0" in msg


def test_undefined_part(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "assembly.yaml", "{part: shaft_6x300, label: hip shaft",
                 "{part: shaft_6x3000, label: hip shaft")
    probs = _problems(d)
    msg = _one(probs, f"assembly.yaml:{line}:", "segments.hip.placements[0].part")
    assert "'shaft_6x3000'" in msg and "did you mean 'shaft_6x300'" in msg
    assert len(probs) == 1                      # no cascading quantity mismatch


def test_undefined_material(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printed.yaml", "    material: tpu\n    print: tpu_soft\n    quantity: 4\n    weighed_mass_g: null\n  clamping_ring:",
                 "    material: tpux\n    print: tpu_soft\n    quantity: 4\n    weighed_mass_g: null\n  clamping_ring:")
    msg = _one(_problems(d), f"printed.yaml:{line}:", "parts.sole.material")
    assert "'tpux'" in msg and "did you mean 'tpu'" in msg


def test_unknown_generator(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printed.yaml", "    generator: clamp\n", "    generator: clampp\n")
    msg = _one(_problems(d), f"printed.yaml:{line}:", "parts.clamp.generator")
    assert "did you mean 'clamp'" in msg and "knee_stop" in msg


def test_generator_param_not_in_dataclass(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printed.yaml", "params: {variant: outer, body_length_mm: 54.0,",
                 "params: {variant: outer, body_lenght_mm: 54.0,")
    msg = _one(_problems(d), f"printed.yaml:{line}:", "parts.knee_joint_thigh_outer.params.body_lenght_mm")
    assert "did you mean 'body_length_mm'" in msg


def test_enum_value_not_allowed(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", "    mass_source: catalogue\n", "    mass_source: weighed\n")
    msg = _one(_problems(d), f"bought.yaml:{line}:", "parts.bearing_604zz.mass_source")
    assert "measured, catalogue, estimate" in msg


def test_generator_enum_value_not_allowed(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printed.yaml", "params: {variant: toothed}", "params: {variant: geared}")
    msg = _one(_problems(d), f"printed.yaml:{line}:", "parts.idler_base_toothed.params.variant")
    assert "smooth" in msg and "toothed" in msg


def test_quantity_mismatch(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "assembly.yaml", "{part: spacer_id6_l11, label: centre spacer, position_mm: [0, 0, -5.5]}",
          "{part: spacer_id6_l11, label: centre spacer, quantity: 2, position_mm: [0, 0, -5.5]}")
    text = (d / "printed.yaml").read_text()
    block = text[text.index("  spacer_id6_l11:"):]
    line = text.count("\n", 0, text.index("  spacer_id6_l11:") + block.index("quantity:")) + 1
    probs = _problems(d)
    msg = _one(probs, f"printed.yaml:{line}:", "parts.spacer_id6_l11.quantity")
    assert "lists 1 but 2 are placed" in msg
    assert len(probs) == 1


def test_unplaced_part(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "assembly.yaml", "      - {part: belt_gt2_600, label: timing belt, position_mm: [0, 138, 134.5], mirror_z: true}\n", "")
    msg = _one(_problems(d), "bought.yaml:", "parts.belt_gt2_600.quantity")
    assert "0 are placed" in msg and "not placed" in msg


def test_adjustable_out_of_limits(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "assembly.yaml", "        position_mm: [0, 84, 8]", "        position_mm: [0, 250, 8]")
    msg = _one(_problems(d), f"assembly.yaml:{line}:", "segments.inner_thigh.placements")
    assert "position_mm" in msg and "outside its adjustable range" in msg and "[80.0, 200.0]" in msg


def test_yaml_syntax_error(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "targets.yaml", "fall_load_factor: 3 ", "fall_load_factor: [3 ")
    probs = _problems(d)
    assert len(probs) == 1
    assert "targets.yaml:" in probs[0] and "syntax error" in probs[0]
    reported = int(probs[0].split("targets.yaml:")[1].split(":")[0])
    assert line <= reported <= line + 2


def test_many_problems_collected(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "bought.yaml", "    mass_g: 797", "    mass_g: 0")
    _edit(d, "materials.yaml", "    poisson: 0.48", "    poisson: 0.7")
    _edit(d, "targets.yaml", "stress_safety_factor: 2 ", "stress_safty_factor: 2 ")
    probs = _problems(d)
    assert len(probs) == 3
    assert any("parts.hip_weight.mass_g" in p for p in probs)
    assert any("materials.tpu.poisson" in p and "0.7 (float) is outside [0, 0.5]" in p for p in probs)
    assert any("stress_safty_factor" in p and "did you mean 'stress_safety_factor'" in p for p in probs)


def test_duplicate_key(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "materials.yaml", "    poisson: 0.38\n", "    poisson: 0.38\n    poisson: 0.4\n")
    msg = _one(_problems(d), f"materials.yaml:{line + 1}:", "materials.petg.poisson")
    assert f"duplicate key (first at line {line})" in msg


def test_python_tag_rejected(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "targets.yaml", "total_mass_kg: 3.7", "total_mass_kg: !!python/object/apply:os.getcwd []")
    probs = _problems(d)
    assert len(probs) == 1 and "targets.yaml:" in probs[0] and "total_mass_kg" in probs[0]


def test_missing_file(tmp_path):
    d = _copy(tmp_path)
    (d / "targets.yaml").unlink()
    probs = _problems(d)
    assert len(probs) == 1 and "targets.yaml:1:" in probs[0] and "cannot be read" in probs[0]


def test_foot_arc_comes_from_the_foot_part(bom):
    for seg in (SegmentName.OUTER_SHANK, SegmentName.INNER_SHANK):
        foot = bom.segments[seg].foot
        part = "foot_outer" if seg is SegmentName.OUTER_SHANK else "foot_inner"
        assert foot.arc_half_rad == bom.printed[part].params.arc_half_angle_rad
        assert foot.arc_half_rad > foot.eps_rad


def test_feet_of_one_leg_must_share_their_arc(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "printed.yaml", "params: {variant: outer, shaft_offset_x_mm: 34.30,",
          "params: {variant: outer, arc_half_angle_rad: 0.55, shaft_offset_x_mm: 34.30,")
    _edit(d, "assembly.yaml", "- {part: foot_outer, label: foot, position_mm: [42.97, 211.96, 123.45], mirror_z: true}",
          "- {part: foot_outer, label: foot, position_mm: [42.97, 211.96, 120.0]}\n"
          "      - {part: foot_inner, label: foot, position_mm: [42.97, 211.96, -120.0]}")
    probs = _problems(d)
    assert any("different printed arcs" in p and "outer_shank" in p for p in probs), probs


def test_eps_must_lie_on_the_printed_arc(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "assembly.yaml", "    foot: {radius_mm: 120, eps_rad: 0.3662}",
                 "    foot: {radius_mm: 120, eps_rad: 0.52}")
    msg = _one(_problems(d), f"assembly.yaml:{line}:", "segments.outer_shank.foot.eps_rad")
    assert "not on the printed arc" in msg


@pytest.mark.parametrize("old, new, key, expected", [
    ("- {axis: y, diameter_mm: 6.2, at_mm: [-20, 0, 0]}",
     "- {axis: w, diameter_mm: 6.2, at_mm: [-20, 0, 0]}", "bores[0].axis", "'w'"),
    ("- {axis: y, diameter_mm: 6.2, at_mm: [-20, 0, 0]}",
     "- {axis: y, diameter_mm: 6.2, at_mm: [-20, 3, 0]}", "bores[0].at_mm",
     "its y component must be 0"),
    ("- {axis: y, diameter_mm: 6.2, at_mm: [-20, 0, 0]}",
     "- {axis: y, diameter_mm: 6.2, at_mm: [-23, 0, 0]}", "bores[0].at_mm",
     "must lie inside the box"),
    ("- {axis: y, diameter_mm: 6.2, at_mm: [-20, 0, 0]}",
     "- {axis: y, diameter_mm: .nan, at_mm: [-20, 0, 0]}", "bores[0].diameter_mm", ""),
    ("assembly_shape: {kind: belt_loop,", "assembly_shape: {kind: belt_lop,",
     "assembly_shape.kind", "must be 'belt_loop'"),
    ("centre_distance_mm: 276,", "centre_distance_mm: 10,",
     "assembly_shape.centre_distance_mm", "the two pulleys' loops overlap"),
])
def test_bad_box_bores_and_assembly_shapes_are_named(tmp_path, old, new, key, expected):
    d = _copy(tmp_path)
    line = _edit(d, "bought.yaml", old, new)
    msg = _one(_problems(d), f"bought.yaml:{line}:", key)
    assert expected in msg

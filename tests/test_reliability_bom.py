"""Hostile input files: names that are paths, implausible numbers, generator parameters a
generator cannot build, broken YAML and STL files, HTML in BOM text. Each is refused at its
``file:line: key`` (exit 2 through the CLI, nothing written, no traceback)."""

from __future__ import annotations

import json
import re
import shutil
import struct
import time
from dataclasses import replace
from pathlib import Path

import manifold3d as m3d
import pytest

from parts.registry import GENERATORS
from pipeline.cli import main
from pipeline.core.cache import PartCache
from pipeline.core.errors import ValidationError
from pipeline.design.bom import load_bom
from pipeline.design.build import build_parts
from pipeline.report.fmt import md_text
from pipeline.strength.loads import load_cases

REPO = Path(__file__).resolve().parents[1]
BOM = REPO / "bom"
BAD_NAMES = ["../x", "../../pwned_clamp", "a/b", "/abs", "..", "", "x y", "pärt", "x" * 65]


# --------------------------------------------------------------------------- helpers
@pytest.fixture
def bom_copy(tmp_path) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    return d


def line_of(path: Path, pattern: str) -> int:
    """1-based line of the first line of ``path`` matching the regex ``pattern``."""
    for i, text in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if re.search(pattern, text):
            return i
    raise AssertionError(f"{pattern!r} not in {path}")


def edit_line(path: Path, line: int, old: str, new: str) -> None:
    """Replace ``old`` by ``new`` on line ``line`` of ``path`` (it must be there)."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    assert old in lines[line - 1], (old, lines[line - 1])
    lines[line - 1] = lines[line - 1].replace(old, new, 1)
    path.write_text("".join(lines), encoding="utf-8")


def rename(bom: Path, files: tuple[str, ...], old: str, new: str) -> None:
    """Rename the name ``old`` to the YAML-quoted ``new`` in ``files``: as a mapping key
    and as a whole value (``part: old``, ``{material: old, ...}``), nowhere else."""
    quoted = json.dumps(new)
    name = re.escape(old)
    key = re.compile(r"^(\s*)" + name + r"(?=:)", re.M)
    value = re.compile(r"(?<=: )" + name + r"(?=\s*(,|\}|#|$))", re.M)
    for f in files:
        p = bom / f
        text = key.sub(lambda m: m[1] + quoted, p.read_text("utf-8"))
        p.write_text(value.sub(lambda m: quoted, text), encoding="utf-8")


def problems_of(bom: Path) -> list[str]:
    with pytest.raises(ValidationError) as exc:
        load_bom(bom)
    return exc.value.problems


def refused_by_cli(bom: Path, tmp_path: Path, capsys, where: str) -> str:
    """``pdw parts`` on ``bom``: exit 2, ``where`` in the message, no traceback, nothing
    written; returns stderr."""
    out = tmp_path / "out"
    assert main(["parts", "--bom", str(bom), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert where in err, err
    assert "Traceback" not in err
    assert not out.exists()
    return err


# --------------------------------------------------------------------------- names
# (file whose key is the name, key pattern of its line, other files naming it)
NAMED = {
    "printed part": ("printed.yaml", "spacer_id6_l2", ("printed.yaml", "assembly.yaml")),
    "bought part": ("bought.yaml", "bearing_604zz", ("bought.yaml", "assembly.yaml")),
    "material": ("materials.yaml", "petg", ("materials.yaml", "bought.yaml", "printed.yaml")),
    "print profile": ("printed.yaml", "petg_solid", ("printed.yaml",)),
    "segment": ("assembly.yaml", "hip", ("assembly.yaml",)),
}


@pytest.mark.parametrize("kind", sorted(NAMED))
@pytest.mark.parametrize("name", BAD_NAMES)
def test_a_name_that_is_not_a_plain_word_is_refused_at_its_line(bom_copy, kind, name):
    file, old, files = NAMED[kind]
    line = line_of(bom_copy / file, rf"^  {re.escape(old)}:")
    rename(bom_copy, files, old, name)
    problems = problems_of(bom_copy)
    hits = [p for p in problems if p.startswith(f"{bom_copy / file}:{line}: ")
            and f"the name {name!r} is not allowed" in p]
    assert hits, problems


@pytest.mark.parametrize("name", BAD_NAMES)
def test_a_load_case_name_that_is_not_a_plain_word_is_refused(bom_copy, name):
    line = line_of(bom_copy / "loads.yaml", r"^  outer_thigh_upper:")
    rename(bom_copy, ("loads.yaml",), "outer_thigh_upper", name)
    with pytest.raises(ValidationError) as exc:
        load_cases(load_bom(bom_copy))
    assert any(p.startswith(f"{bom_copy / 'loads.yaml'}:{line}: ")
               and f"the name {name!r} is not allowed" in p for p in exc.value.problems)


def test_path_traversal_part_is_refused_by_pdw_parts(bom_copy, tmp_path, capsys):
    line = line_of(bom_copy / "printed.yaml", r"^  clamp")
    old = re.match(r"\s*([\w-]+):", (bom_copy / "printed.yaml").read_text().splitlines()[line - 1])[1]
    rename(bom_copy, ("printed.yaml", "assembly.yaml"), old, "../../pwned_clamp")
    refused_by_cli(bom_copy, tmp_path, capsys, f"printed.yaml:{line}: parts['../../pwned_clamp']")
    assert not (tmp_path / "pwned_clamp.stl").exists()
    assert not (tmp_path.parent / "pwned_clamp.stl").exists()


def test_the_default_names_pass():
    bom = load_bom(BOM)
    assert bom.printed and bom.bought and bom.materials
    assert len(load_cases(bom).fea) > 0


# --------------------------------------------------------------------------- numbers
def test_a_huge_bought_dimension_is_refused_at_its_line(bom_copy):
    line = line_of(bom_copy / "bought.yaml", r"kind: tube, outer_diameter_mm: 12, inner_diameter_mm: 4, length_mm: 4}")
    edit_line(bom_copy / "bought.yaml", line, "length_mm: 4}", "length_mm: 1.0e+300}")
    problems = problems_of(bom_copy)
    assert problems == [f"{bom_copy / 'bought.yaml'}:{line}: parts.bearing_604zz.geometry."
                        "length_mm: 1e+300 is outside the plausible range [-2000, 2000] mm "
                        "(a walker of this kind is under 2 m in every direction)"]


def spacer_line(bom: Path) -> int:
    return line_of(bom / "printed.yaml", r"params: \{inner_diameter_mm: 6.0, length_mm: 2.0\}")


@pytest.mark.parametrize("length", ["1.0e+300", "10000"])
def test_a_huge_spacer_is_refused_before_it_is_built(bom_copy, tmp_path, capsys, monkeypatch,
                                                     length):
    def never(params):
        raise AssertionError("the generator must not run for an implausible parameter")

    monkeypatch.setitem(GENERATORS, "spacer", replace(GENERATORS["spacer"], build=never))
    line = spacer_line(bom_copy)
    edit_line(bom_copy / "printed.yaml", line, "length_mm: 2.0", f"length_mm: {length}")
    start = time.perf_counter()
    err = refused_by_cli(bom_copy, tmp_path, capsys,
                         f"printed.yaml:{line}: parts.spacer_id6_l2.params.length_mm: ")
    assert time.perf_counter() - start < 10.0
    assert "plausible range [-2000, 2000] mm" in err and "falls apart" not in err


@pytest.mark.parametrize("mass", ["1.0e+308", "1e9", "1e308"])
def test_an_implausible_mass_is_refused(bom_copy, tmp_path, capsys, mass):
    line = line_of(bom_copy / "bought.yaml", r"^    mass_g: 2\.1$")
    edit_line(bom_copy / "bought.yaml", line, "2.1", mass)
    err = refused_by_cli(bom_copy, tmp_path, capsys,
                         f"bought.yaml:{line}: parts.bearing_604zz.mass_g: ")
    assert "plausible range [-20000, 20000] g" in err


def test_exponent_floats_without_a_dot_are_numbers(bom_copy):
    line = line_of(bom_copy / "bought.yaml", r"^    mass_g: 2\.1$")
    edit_line(bom_copy / "bought.yaml", line, "2.1", "1e3")
    assert load_bom(bom_copy).bought["bearing_604zz"].mass_kg == pytest.approx(1.0)


def test_a_weighed_mass_far_from_the_model_is_refused(bom_copy):
    line = line_of(bom_copy / "printed.yaml", r"^    weighed_mass_g: null")
    edit_line(bom_copy / "printed.yaml", line, "null", "0.001")
    bom = load_bom(bom_copy)
    name = next(n for n, p in bom.printed.items() if p.weighed_mass_kg is not None)
    one = replace(bom, printed={name: bom.printed[name]})
    with pytest.raises(ValidationError) as exc:
        build_parts(one, PartCache(None), progress=False)
    (problem,) = exc.value.problems
    assert problem.startswith(f"{bom_copy / 'printed.yaml'}:{line}: parts.{name}.weighed_mass_g: "
                              "0.001 g is ")
    assert "outside [0.5, 2]" in problem


# --------------------------------------------------------------------------- generators
def test_a_spacer_parameter_error_names_the_bom_line(bom_copy, tmp_path, capsys):
    line = spacer_line(bom_copy)
    edit_line(bom_copy / "printed.yaml", line, "inner_diameter_mm: 6.0", "inner_diameter_mm: 20.0")
    err = refused_by_cli(bom_copy, tmp_path, capsys,
                         f"printed.yaml:{line}: parts.spacer_id6_l2.params.inner_diameter_mm: "
                         "20.0 is not allowed by generator 'spacer'")
    assert "part 'spacer'" not in err


def test_a_foot_shaft_offset_off_the_deck_blames_the_offset(bom_copy, tmp_path, capsys):
    line = line_of(bom_copy / "printed.yaml", r"shaft_offset_x_mm: 34.30")
    part = "foot_outer"
    edit_line(bom_copy / "printed.yaml", line, "shaft_offset_x_mm: 34.30", "shaft_offset_x_mm: 500")
    err = refused_by_cli(bom_copy, tmp_path, capsys,
                         f"printed.yaml:{line}: parts.{part}.params.shaft_offset_x_mm: 500")
    assert "eps_rad" not in err.split("shaft_offset_x_mm: 500", 1)[0]
    # the message gives the allowed range: R sin(eps) -/+ the deck's room for the hub
    low, high = map(float, re.search(r"must lie in \[([-\d.]+), ([-\d.]+)\] mm", err).groups())
    assert low < 34.30 < high < 500


# --------------------------------------------------------------------------- YAML files
def test_a_syntax_error_in_bought_yaml_is_one_message_and_a_note(bom_copy):
    line = line_of(bom_copy / "bought.yaml", r"^    mass_g: 2\.1$")
    edit_line(bom_copy / "bought.yaml", line, "mass_g: 2.1", "mass_g: [2.1")
    problems = problems_of(bom_copy)
    assert len(problems) == 2, problems
    assert problems[0].startswith(f"{bom_copy / 'bought.yaml'}:") and "syntax" in problems[0]
    assert problems[1].startswith(f"{bom_copy / 'assembly.yaml'}:1: <file>: not checked")
    assert not any("not defined" in p for p in problems)


def test_a_non_utf8_byte_is_reported_at_its_line(bom_copy):
    p = bom_copy / "bought.yaml"
    line = line_of(p, r"^    mass_g: 2\.1$")
    raw = p.read_bytes().splitlines(keepends=True)
    raw[line - 1] = raw[line - 1].replace(b"2.1", b"2.1 # \xff")
    p.write_bytes(b"".join(raw))
    problems = problems_of(bom_copy)
    assert problems[0].startswith(f"{p}:{line}: <file>: not UTF-8 text")


# --------------------------------------------------------------------------- STL
def test_a_truncated_binary_stl_is_named_as_truncated(tmp_path, capsys):
    stl = tmp_path / "cut.stl"
    stl.write_bytes(b"\0" * 80 + struct.pack("<I", 12) + b"\0" * (50 * 5))
    assert main(["inertia", str(stl), "--density", "1000"]) == 2
    err = capsys.readouterr().err
    assert "truncated" in err and "12 triangles" in err and "334 bytes" in err
    assert "No module" not in err and "charset" not in err and "Traceback" not in err


def test_a_text_file_that_is_not_stl_is_refused(tmp_path, capsys):
    stl = tmp_path / "junk.stl"
    stl.write_bytes("ceci n'est pas un maillage é\n".encode())
    assert main(["inertia", str(stl), "--density", "1000"]) == 2
    err = capsys.readouterr().err
    assert "not a readable STL" in err and "No module" not in err


# --------------------------------------------------------------------------- report
def test_bom_text_is_escaped_in_markdown():
    assert md_text("<script>alert(1)</script> & co") == \
        "&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"
    assert md_text("outer thigh") == "outer thigh"


def test_a_solid_that_cannot_be_built_is_reported_at_the_part_params(bom_copy, monkeypatch):
    """A generator whose parameters pass its rules but whose solid is empty: the build
    failure is reported at the part's params line, not as the generator's name only."""
    monkeypatch.setitem(GENERATORS, "spacer",
                        replace(GENERATORS["spacer"], build=lambda params: m3d.Manifold()))
    bom = load_bom(bom_copy)
    one = replace(bom, printed={"spacer_id6_l2": bom.printed["spacer_id6_l2"]})
    with pytest.raises(ValidationError) as exc:
        build_parts(one, PartCache(None), progress=False)
    (problem,) = exc.value.problems
    line = spacer_line(bom_copy)
    assert problem.startswith(f"{bom_copy / 'printed.yaml'}:{line}: parts.spacer_id6_l2.params: "
                              "cannot be built: part 'spacer': solid is empty")

"""``load_bom``: the five files read, each by its loader, then checked across files."""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from parts.registry import GENERATORS
from pipeline.core.errors import ValidationError
from pipeline.core.yamlsrc import YamlSource, load_yaml_source
from pipeline.design.bom.assembly import load_assembly
from pipeline.design.bom.bought import load_bought
from pipeline.design.bom.checks import check_feet, check_quantities, check_unique_names
from pipeline.design.bom.materials import load_materials
from pipeline.design.bom.printed import load_printed, load_printer
from pipeline.design.bom.targets import load_targets
from pipeline.design.bom.types import DEFAULT_PRINTER, Bom

BOM_FILES = ("materials.yaml", "bought.yaml", "printed.yaml", "assembly.yaml", "targets.yaml")
# The files whose names each file refers to: when one of them cannot be read at all (not
# UTF-8, a YAML syntax error), the file is not checked, since every reference would be
# reported as undefined.
REFERS_TO = {
    "materials.yaml": (),
    "bought.yaml": ("materials.yaml",),
    "printed.yaml": ("materials.yaml",),
    "assembly.yaml": ("bought.yaml", "printed.yaml"),
    "targets.yaml": (),
}


def _skipped(srcs: Mapping[str, YamlSource]) -> set[str]:
    """The files not checked because a file they refer to could not be read; a note is
    recorded in each."""
    out: set[str] = set()
    for name in BOM_FILES:
        failed = [f for f in REFERS_TO[name] if srcs[f].read_failed or f in out]
        if failed and not srcs[name].read_failed:
            out.add(name)
            srcs[name].problems.append(
                f"{srcs[name].display}:1: <file>: not checked: it refers to "
                + " and ".join(failed) + ", which could not be read (see above); "
                "fix that first")
    return out


def _entry_names(src: YamlSource, key: str) -> set[str]:
    """The names under ``key`` of a file, whether or not their entries are valid."""
    d = src.data.get(key) if isinstance(src.data, dict) else None
    return set(d) if isinstance(d, dict) else set()


def load_bom(bom_dir: Path | str, generators: Mapping[str, Any] = GENERATORS) -> Bom:
    """Load and validate ``bom_dir``'s five YAML files (:data:`BOM_FILES`).

    Parameters
    ----------
    bom_dir : directory holding :data:`BOM_FILES`.
    generators : name → ``parts.registry.Generator`` of the printed parts (its
        ``params_type`` reads each part's ``params``).

    Raises
    ------
    ValidationError
        with one message per problem, ``"<file>:<line>: <key path>: <problem>"``.
    """
    bom_dir = Path(bom_dir)
    srcs = {name: load_yaml_source(bom_dir / name, display=str(bom_dir / name))
            for name in BOM_FILES}
    mat_src, bought_src, printed_src, asm_src, tgt_src = (srcs[n] for n in BOM_FILES)
    skipped = _skipped(srcs)
    # A file is checked against the others only when it parsed; an entry that is declared
    # but invalid still counts as declared (so it is reported once, where it is).
    materials = load_materials(mat_src) if not mat_src.problems else {}
    declared_materials = _entry_names(mat_src, "materials")
    bought, bought_names = {}, _entry_names(bought_src, "parts")
    if not bought_src.problems and "bought.yaml" not in skipped:
        bought, bought_names = load_bought(bought_src, materials, declared_materials)
    printed, printed_names = {}, _entry_names(printed_src, "parts")
    printer = DEFAULT_PRINTER
    if not printed_src.problems and "printed.yaml" not in skipped:
        printer = load_printer(printed_src)
        printed, printed_names = load_printed(printed_src, materials, declared_materials,
                                              generators, printer)
    check_unique_names(bought_names, printed_names, printed_src)
    segments, knee, counts, skip, fits = {}, None, {}, None, ()
    placed_lines: dict[str, list[int]] = {}
    if not asm_src.problems and "assembly.yaml" not in skipped:
        segments, knee, counts, skip, placed_lines, fits = load_assembly(
            asm_src, bought_names, printed_names)
    targets = load_targets(tgt_src) if not tgt_src.problems else None
    check_quantities(bought, bought_src, counts, skip, placed_lines, asm_src)
    check_quantities(printed, printed_src, counts, skip, placed_lines, asm_src)
    check_feet(segments, printed, asm_src)
    problems = [p for n in BOM_FILES for p in srcs[n].problems]
    if problems:
        raise ValidationError(problems)
    digest = hashlib.sha256()
    for name in BOM_FILES:
        digest.update(name.encode() + b"\0" + srcs[name].raw + b"\0")
    return Bom(materials=MappingProxyType(materials), bought=MappingProxyType(bought),
               printed=MappingProxyType(printed), segments=MappingProxyType(segments),
               knee_stop=knee, targets=targets,
               source_files=tuple(bom_dir / n for n in BOM_FILES), hash=digest.hexdigest(),
               sources=MappingProxyType(srcs), fits=fits,
               printer=printer or DEFAULT_PRINTER)


__all__ = ["BOM_FILES", "load_bom"]

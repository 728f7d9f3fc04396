"""``build(bom_dir, out_dir)``: BOM → printed parts → mass properties → ``generated/``.

Outputs (all staged and committed together through :mod:`pipeline.core.atomic`; an error
anywhere leaves ``out_dir`` untouched):

- ``stl/<part>.stl``: binary STL of each printed part, mm, part frame (z = print direction),
  byte-identical between runs;
- ``massprops.json``: every part (one unit, part frame) and segment (segment frame): mass,
  CoM, inertia tensor about the CoM, frame, units; floats rounded to :data:`SIG` digits;
- ``params.yaml``: both planar legs' parameters, the hip and g (readable by
  ``pipeline.model.PlanarWalker.from_params_dict``), each with unit, Table 3-2 nominal and
  range (from ``bom/targets.yaml``), deviation and whether it is in range.

Built parts are cached (:mod:`pipeline.core.cache`): a re-run with nothing changed builds
nothing. STL files in ``out_dir/stl`` that no longer belong to a part are removed.
"""

from __future__ import annotations

import functools
import hashlib
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from tqdm import tqdm

from parts.mesh import stl_bytes
from parts.registry import GENERATORS, ParameterError, build_part
from pipeline.core.atomic import dumps_json, dumps_yaml
from pipeline.core.bounds import WEIGHED_TO_MODELLED
from pipeline.core.cache import (CACHE_VERSION, PartCache, digest, file_digest,
                                 generator_sources, jsonable, library_versions)
from pipeline.core.errors import GeometryError, ValidationError
from pipeline.core.executors import process_pool
from pipeline.core.numbers import round_sig
from pipeline.core.outputs import OutputSet, check_output_dir
from pipeline.core.units import GRAM_KG
from pipeline.design import massprops as mp
from pipeline.design.bom import Bom, PrintedPart, Segment, SegmentName, load_bom
from pipeline.design.planar import PlanarDerivation, planar_walker
from pipeline.design.segments import (Contribution, SegmentProps, bought_props, compose_segment,
                                     part_frame, segment_frame)
from pipeline.model import HIP_SPECS, LEG_NAMES, LEG_SPECS, SPECS, PlanarWalker

SIG = 9  # significant digits of every float written
PRINTED_FILE = "printed.yaml"
STL_DIR = "stl"
PARAMS_FILE = "params.yaml"
MASSPROPS_FILE = "massprops.json"
# Where `pdw parts` writes the files of a design that fails the gate (gitignored).
CANDIDATE_DIR = "candidate"


# -- one printed part -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class BuiltPart:
    """A printed part's STL (binary, mm) and FDM mass properties (one unit, part frame)."""

    name: str
    stl: bytes
    fdm: mp.FdmResult
    cached: bool


def _props_to_raw(p: mp.MassProps | None):
    if p is None:
        return None
    return {"mass_kg": p.mass_kg, "com_m": p.com_m.tolist(),
            "inertia_com_kg_m2": p.inertia_com_kg_m2.tolist(), "frame": p.frame}


def _props_from_raw(d) -> mp.MassProps | None:
    if d is None:
        return None
    return mp.MassProps(d["mass_kg"], np.array(d["com_m"]), np.array(d["inertia_com_kg_m2"]),
                        d["frame"])


def _fdm_to_raw(r: mp.FdmResult) -> dict:
    return {"props": _props_to_raw(r.props), "solid": _props_to_raw(r.solid),
            "shell": _props_to_raw(r.shell), "infill_volume_m3": r.infill_volume_m3,
            "predicted_mass_kg": r.predicted_mass_kg, "correction": r.correction,
            "weighed_mass_kg": r.weighed_mass_kg, "layers": r.layers}


def _fdm_from_raw(d: dict) -> mp.FdmResult:
    return mp.FdmResult(_props_from_raw(d["props"]), _props_from_raw(d["solid"]),
                        _props_from_raw(d["shell"]), d["infill_volume_m3"],
                        d["predicted_mass_kg"], d["correction"], d["weighed_mass_kg"],
                        d["layers"])


def part_cache_key(part: PrintedPart) -> str:
    """Cache key of a printed part (see :mod:`pipeline.core.cache`)."""
    gen = GENERATORS[part.generator]
    return digest({
        "cache_version": CACHE_VERSION,
        "generator": part.generator,
        "params": jsonable(part.params),
        "sources": generator_sources(gen, GENERATORS),
        "massprops_source": file_digest(mp.__file__),
        "density_kg_m3": part.material.density_kg_m3,
        "print": jsonable(part.print),
        "weighed_mass_kg": part.weighed_mass_kg,
        "libraries": library_versions(),
    })


def stl_of(solid) -> bytes:
    """Binary STL bytes of a Manifold (mm) via ``parts.mesh.stl_bytes``."""
    return stl_bytes(solid)


def make_part(part: PrintedPart) -> tuple[bytes, mp.FdmResult]:
    """Build one printed part (pure; runs in a worker process when parallel)."""
    solid = build_part(part.generator, part.params)
    fdm = mp.fdm_props(solid, part.material.density_kg_m3, part.print,
                       part.weighed_mass_kg, part_frame(part.name))
    return stl_of(solid), fdm


def geometry_problem(bom: Bom, name: str, exc: GeometryError) -> str:
    """The message of part ``name``'s build failure at its ``params`` line of printed.yaml
    (at the parameter's own line when the generator named it)."""
    path = ("parts", name, "params")
    if isinstance(exc, ParameterError):
        return bom.problem_at(PRINTED_FILE, path + (exc.param,),
                              f"{exc.value!r} is not allowed by generator "
                              f"{bom.printed[name].generator!r}: {exc.why}")
    return bom.problem_at(PRINTED_FILE, path, f"cannot be built: {exc}")


def weighed_problem(bom: Bom, name: str, fdm: mp.FdmResult) -> str | None:
    """Why part ``name``'s weighed mass cannot be right (its ratio to the modelled mass is
    outside :data:`pipeline.core.bounds.WEIGHED_TO_MODELLED`), or None."""
    if fdm.weighed_mass_kg is None or WEIGHED_TO_MODELLED.contains(fdm.correction):
        return None
    return bom.problem_at(
        PRINTED_FILE, ("parts", name, "weighed_mass_g"),
        f"{fdm.weighed_mass_kg / GRAM_KG:g} g is {fdm.correction:.3g} times the modelled "
        f"{fdm.predicted_mass_kg / GRAM_KG:.4g} g, outside {WEIGHED_TO_MODELLED.phrase()}: "
        "a wrong unit on the scale, a wrong material or a wrong part, not print variation",
        value_line=True)


def build_parts(bom: Bom, cache: PartCache, jobs: int = 1, progress: bool = True
                ) -> dict[str, BuiltPart]:
    """Every printed part of ``bom`` (sorted by name), from the cache where possible.

    Raises
    ------
    ValidationError
        at the part's line of printed.yaml: a generator cannot build its parameters, or a
        weighed mass is implausible for the part built (nothing is cached for it then).
    """
    names = sorted(bom.printed)
    keys = {n: part_cache_key(bom.printed[n]) for n in names}
    out: dict[str, BuiltPart] = {}
    problems: list[str] = []
    todo = []
    for n in names:
        hit = cache.get(keys[n])
        if hit is not None:
            out[n] = BuiltPart(n, hit[0], _fdm_from_raw(hit[1]["fdm"]), cached=True)
            problem = weighed_problem(bom, n, out[n].fdm)
            if problem is not None:
                problems.append(problem)
        else:
            todo.append(n)
    bar = _progress(len(todo), progress)
    try:
        def done(n, result):
            try:
                stl, fdm = result()
            except GeometryError as exc:
                problems.append(geometry_problem(bom, n, exc))
                return
            problem = weighed_problem(bom, n, fdm)
            if problem is not None:
                problems.append(problem)
                return
            cache.put(keys[n], stl, {"part": n, "fdm": _fdm_to_raw(fdm)})
            out[n] = BuiltPart(n, stl, fdm, cached=False)
            bar.set_postfix_str(n)
            bar.update(1)

        if jobs > 1 and len(todo) > 1:
            with process_pool(min(jobs, len(todo))) as pool:
                futures = {n: pool.submit(make_part, bom.printed[n]) for n in todo}
                for n in todo:
                    done(n, futures[n].result)
        else:
            for n in todo:
                done(n, functools.partial(make_part, bom.printed[n]))
    finally:
        bar.close()
    if problems:
        raise ValidationError(problems)
    return {n: out[n] for n in names}


def _progress(total: int, enabled: bool):
    return tqdm(total=total, desc="building parts", unit="part", file=sys.stderr,
                disable=not enabled or total == 0 or not sys.stderr.isatty(), leave=False)


# -- the report files -------------------------------------------------------------------
def _r(x: float) -> float:
    return round_sig(x, SIG)


def massprops_document(bom: Bom, built: Mapping[str, BuiltPart],
                       segments: Mapping[SegmentName, SegmentProps]) -> dict:
    """Content of ``massprops.json``."""
    parts: dict[str, dict] = {}
    for name, b in sorted(bom.bought.items()):
        parts[name] = {"kind": "bought", "quantity": b.quantity, "spare": b.spare,
                       "mass_source": b.mass_source.value, "geometry": b.geometry.kind.value,
                       "unit": bought_props(b).to_dict(SIG)}
    for name, b in sorted(built.items()):
        p = bom.printed[name]
        f = b.fdm
        parts[name] = {
            "kind": "printed", "generator": p.generator, "quantity": p.quantity,
            "spare": p.spare, "material": p.material.name,
            "unit": f.props.to_dict(SIG),
            "fdm": {
                "solid_mass_kg": _r(f.solid.mass_kg),
                "shell_mass_kg": _r(f.shell.mass_kg) if f.shell is not None else 0.0,
                "infill_volume_m3": _r(f.infill_volume_m3),
                "infill_fraction": p.print.infill_fraction,
                "predicted_mass_kg": _r(f.predicted_mass_kg),
                "weighed_mass_kg": f.weighed_mass_kg,
                "correction": _r(f.correction),
                "layers": f.layers,
            },
            "stl": f"{STL_DIR}/{name}.stl",
            "stl_sha256": hashlib.sha256(b.stl).hexdigest(),
        }
    segs = {}
    for name in SegmentName:
        if name not in segments:
            continue
        s = segments[name]
        segs[name.value] = {
            "length_m": None if s.length_m is None else _r(s.length_m),
            "total": s.props.to_dict(SIG),
            "contributions": [
                {"label": c.label, "part": c.part, "kind": c.kind.value, "copies": c.copies,
                 "mass_kg": _r(c.props.mass_kg), "com_m": mp.round_vec(c.props.com_m, SIG)}
                for c in s.contributions],
        }
    robot = sum(s.props.mass_kg for s in segments.values())
    return {
        "units": {"mass": "kg", "length": "m", "inertia": "kg*m^2",
                  "stl": "mm, part frame, z = print direction"},
        "frames": {
            "part:<name>": "the generator's part frame (z = print direction) or the bought "
                           "primitive's frame (axis = z, centred)",
            "segment:<name>": "origin on the proximal joint axis, x forward, y along the "
                              "segment (distal), z = x cross y (robot's left, joint axis)",
        },
        "inertia_convention": "tensor about the CoM, I = integral(|r|^2 E - r r^T) dm",
        "bom_sha256": bom.hash,
        "parts": parts,
        "segments": segs,
        "robot": {"mass_kg": _r(robot)},
    }


@dataclass(frozen=True)
class ParameterEntry:
    """One planar parameter of the design next to its Table 3-2 target (SI, ``unit``).

    ``nominal`` and ``range`` come from ``bom/targets.yaml`` where it names the parameter,
    else from :data:`pipeline.model.SPECS`; ``range`` None: the thesis gives none.
    """

    name: str
    unit: str
    value: float
    nominal: float
    range: tuple[float, float] | None

    @property
    def deviation(self) -> float:
        """value − nominal [unit]."""
        return self.value - self.nominal

    @property
    def deviation_pct(self) -> float | None:
        """100 (value − nominal) / nominal [%]; None for a zero nominal."""
        return None if self.nominal == 0 else 100 * self.deviation / self.nominal

    @property
    def in_range(self) -> bool | None:
        """The value lies in ``range`` (ends included); None without a range."""
        return None if self.range is None else bool(self.range[0] <= self.value <= self.range[1])


def parameter_entry(name: str, value: float, targets: Mapping) -> ParameterEntry:
    """:class:`ParameterEntry` of parameter ``name`` = ``value`` (``targets``: the BOM's
    ``targets.parameters``)."""
    spec = SPECS[name]
    t = targets.get(name)
    nominal = t.nominal if t is not None else spec.nominal
    rng = t.range if t is not None else spec.range
    return ParameterEntry(name, spec.unit, float(value), float(nominal),
                          None if rng is None else (float(rng[0]), float(rng[1])))


def entry_document(e: ParameterEntry) -> dict:
    """A parameter as ``params.yaml`` writes it (floats to :data:`SIG` digits)."""
    return {
        "value": _r(e.value),
        "unit": e.unit,
        "nominal": _r(e.nominal),
        "range": None if e.range is None else [_r(e.range[0]), _r(e.range[1])],
        "deviation": _r(e.deviation),
        "deviation_pct": None if e.deviation_pct is None else _r(e.deviation_pct),
        "in_range": e.in_range,
    }


def leg_parameters(bom: Bom, walker: PlanarWalker) -> dict[str, dict[str, ParameterEntry]]:
    """Both planar legs' parameters against their targets: leg → name → entry, in the
    order of :data:`pipeline.model.LEG_SPECS`."""
    targets = bom.targets.parameters
    return {leg: {s.name: parameter_entry(s.name, getattr(walker.leg(leg), s.name), targets)
                  for s in LEG_SPECS} for leg in LEG_NAMES}


def hip_parameters(bom: Bom, walker: PlanarWalker) -> dict[str, ParameterEntry]:
    """The hip's parameters (M, I_H; not g) against their targets."""
    targets = bom.targets.parameters
    return {s.name: parameter_entry(s.name, getattr(walker, s.name), targets)
            for s in HIP_SPECS if s.name != "g"}


PARAMS_HEADER = """\
# Planar walker parameters of the design in bom/, derived by `pdw parts` (do not edit:
# generated). SI units. Per leg: thigh (U) and shank+foot (B) mass, inertia about the
# segment CoM (sagittal axis), length, CoM offset along (l) and across (l_X, forward) the
# segment axis; R, eps: foot; k, d, knee_stop: knee stop. nominal/range: Table 3-2
# (bom/targets.yaml); deviation = value - nominal. Read with
# pipeline.model.PlanarWalker.from_params_dict.
"""


def params_document(bom: Bom, derivation: PlanarDerivation) -> dict:
    """Content of ``params.yaml``."""
    w: PlanarWalker = derivation.walker
    legs = {leg: {n: entry_document(e) for n, e in entries.items()}
            for leg, entries in leg_parameters(bom, w).items()}
    hip = {n: entry_document(e) for n, e in hip_parameters(bom, w).items()}
    target_mass = bom.targets.total_mass_kg
    return {
        "legs": legs,
        "hip": hip,
        "g": {"value": _r(w.g), "unit": "m/s^2"},
        "convention": {
            "value": derivation.convention.value,
            "note": "pair: a planar leg = both physical legs of a pair, M = the whole hip; "
                    "physical_leg: half robot (masses and inertias halved, k and d per stop)",
        },
        "total_mass": {"value": _r(derivation.total_mass_kg), "unit": "kg",
                       "note": "the whole physical robot",
                       "target": _r(target_mass),
                       "deviation": _r(derivation.total_mass_kg - target_mass)},
        "hip_com": {"value": mp.round_vec(derivation.hip_com_m, SIG), "unit": "m",
                    "note": "hip CoM in the hip frame; the planar model puts M on the hip axis"},
        "bom_sha256": bom.hash,
    }


# -- the whole build --------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Design:
    """The design as every later stage sees it: computed once from ``bom/``, never reloaded.

    Attributes
    ----------
    bom : Bom
        The validated BOM (SI units).
    parts : dict[str, BuiltPart]
        Every printed part: its STL (mm, part frame) and FDM mass properties (one unit,
        part frame).
    unit_props : dict[str, MassProps]
        One unit of every part (bought and printed, part frame) as the segments were
        composed from: a printed part's FDM properties unless :meth:`rebuilt` replaced them.
    segments : dict[SegmentName, SegmentProps]
        Each segment's mass properties (segment frame, inertia about the segment's CoM).
    derivation : PlanarDerivation
        Both planar legs and the hip (``walker``), and the numbers behind them.
    """

    bom: Bom
    parts: Mapping[str, BuiltPart]
    unit_props: Mapping[str, mp.MassProps]
    segments: Mapping[SegmentName, SegmentProps]
    derivation: PlanarDerivation

    @property
    def walker(self) -> PlanarWalker:
        """The planar kneed walker of this design (both legs, SI units)."""
        return self.derivation.walker

    @property
    def total_mass_kg(self) -> float:
        """The whole physical robot's mass [kg] (sum of the segments)."""
        return float(sum(s.props.mass_kg for s in self.segments.values()))

    @property
    def fall_load_n(self) -> float:
        """The peak fall load F = fall_load_factor × m × g [N] (``bom/targets.yaml``)."""
        return self.bom.targets.fall_load_factor * self.total_mass_kg * self.walker.g

    @property
    def printed_props(self) -> dict[str, mp.MassProps]:
        """Each printed part's mass properties as composed (one unit, part frame)."""
        return {n: self.unit_props[n] for n in self.parts}

    @property
    def leg_parameters(self) -> dict[str, dict[str, ParameterEntry]]:
        """Both planar legs' parameters against Table 3-2 (:func:`leg_parameters`)."""
        return leg_parameters(self.bom, self.walker)

    @property
    def hip_parameters(self) -> dict[str, ParameterEntry]:
        """The hip's parameters against Table 3-2 (:func:`hip_parameters`)."""
        return hip_parameters(self.bom, self.walker)

    @functools.cached_property
    def files(self) -> dict[str, bytes]:
        """What ``build`` writes: relative path (posix) → content (serialised on first
        use only; no later stage reads them back)."""
        files: dict[str, bytes] = {f"{STL_DIR}/{n}.stl": b.stl for n, b in self.parts.items()}
        files[MASSPROPS_FILE] = dumps_json(
            massprops_document(self.bom, self.parts, self.segments)).encode()
        files[PARAMS_FILE] = dumps_yaml(params_document(self.bom, self.derivation),
                                        PARAMS_HEADER).encode()
        return files

    def rebuilt(self, bom: Bom, printed_props: Mapping[str, mp.MassProps] | None = None
                ) -> "Design":
        """This design with another BOM (a mass, a position, a knee stop changed).

        No mesh is built and nothing is serialised: a printed part is rebuilt only if its
        generator, parameters, material or print settings changed (then it comes from the
        part cache, or is built). A placement line whose placement and part are unchanged
        keeps its composed mass properties, and a segment none of whose lines changed is
        kept as it is; the others are composed again, in the order :func:`compose_segments`
        uses, so the result equals a fresh composition exactly. ``printed_props`` replaces
        the mass properties of the printed parts it names (one unit, part frame), e.g. a
        printed part's mass scaled by a tolerance.
        """
        parts = dict(self.parts)
        changed = [n for n, p in bom.printed.items()
                   if n not in self.bom.printed or self.bom.printed[n] != p]
        if changed or set(bom.printed) != set(self.bom.printed):
            fresh = build_parts(bom, PartCache(), progress=False)
            parts = {n: (parts[n] if n in parts and n not in changed else fresh[n])
                     for n in sorted(bom.printed)}
        props: dict[str, mp.MassProps] = {}
        for n, b in bom.bought.items():
            same = n in self.bom.bought and self.bom.bought[n] == b and n in self.unit_props
            props[n] = self.unit_props[n] if same else bought_props(b)
        props.update({n: b.fdm.props for n, b in parts.items()})
        props.update(printed_props or {})
        segments = {name: _recomposed(seg, self.bom.segments.get(name),
                                      self.segments.get(name), props, self.unit_props)
                    for name, seg in bom.segments.items()}
        return Design(bom, parts, props, segments, planar_walker(bom, segments))


def _recomposed(segment: Segment, old: Segment | None, old_props: SegmentProps | None,
                unit_props: Mapping[str, mp.MassProps],
                old_unit_props: Mapping[str, mp.MassProps]) -> SegmentProps:
    """``segment`` composed again, keeping each line of ``old_props`` whose placement and
    part's unit properties (the same object) did not change."""
    if old is None or old_props is None:
        return compose_segment(segment, unit_props)
    lines: list[Contribution] = []
    for i, pl in enumerate(segment.placements):
        keep = (i < len(old.placements) and old.placements[i] == pl
                and unit_props.get(pl.part) is old_unit_props.get(pl.part))
        lines.append(old_props.contributions[i] if keep else
                     compose_segment(replace(segment, placements=(pl,)),
                                     unit_props).contributions[0])
    if (len(lines) == len(old_props.contributions) and segment.length_m == old.length_m
            and all(a is b for a, b in zip(lines, old_props.contributions))):
        return old_props
    frame = segment_frame(segment.name)
    return SegmentProps(segment.name, mp.total((c.props for c in lines), frame), tuple(lines),
                        segment.length_m)


def bom_dir_of(bom: Bom) -> Path:
    """The folder the BOM's files were read from."""
    return Path(bom.source_files[0]).parent


@dataclass(frozen=True, eq=False)
class BuildResult:
    """What ``build`` did: the design, and the files it changed and removed (relative)."""

    design: Design
    changed: tuple[str, ...] = ()
    removed: tuple[str, ...] = ()

    @property
    def built(self) -> list[str]:
        return [n for n, b in self.design.parts.items() if not b.cached]

    @property
    def cached(self) -> list[str]:
        return [n for n, b in self.design.parts.items() if b.cached]


def compute(bom_dir: Path, cache_dir: Path | None | bool = True, jobs: int = 1,
            progress: bool = True) -> Design:
    """The :class:`Design` of ``bom_dir`` (nothing is written except the part cache).

    ``cache_dir``: a directory, ``True`` for the default, ``None``/``False`` for no cache.
    """
    bom_dir = Path(bom_dir)
    bom = load_bom(bom_dir)
    cache = PartCache(cache_dir)
    built = build_parts(bom, cache, jobs=jobs, progress=progress)
    props = {n: bought_props(b) for n, b in bom.bought.items()}
    props.update({n: b.fdm.props for n, b in built.items()})
    segments = {name: compose_segment(seg, props) for name, seg in bom.segments.items()}
    return Design(bom, built, props, segments, planar_walker(bom, segments))


def _stale_stls(out_dir: Path, files: Mapping[str, bytes]) -> list[Path]:
    d = out_dir / STL_DIR
    if not d.is_dir():
        return []
    return sorted(p for p in d.glob("*.stl") if f"{STL_DIR}/{p.name}" not in files)


def release(design: Design, out_dir: Path | str, *, candidate: bool = False,
            extra_files: Mapping[str, bytes] | None = None, extra_owns: Sequence[str] = ()
            ) -> BuildResult:
    """Write the files of ``design`` into ``out_dir`` as one transaction.

    Released (``candidate=False``): ``stl/``, ``params.yaml`` and ``massprops.json`` become
    the design's (an STL no part produces any more is removed) and a former candidate folder
    goes in the same swap. Candidate: the same files go under ``<out_dir>/candidate/``
    (replacing a former candidate entirely) and the released ones stay as they are: what
    ``pdw parts`` writes for a design that fails the gate.

    ``extra_files``: more files of the release made by later stages from this design
    (relative path → bytes: the robot descriptions, slicer projects, the assembly model),
    released or held back with the rest; ``extra_owns``: their folders, owned completely.
    """
    prefix = f"{CANDIDATE_DIR}/" if candidate else ""
    owns = [CANDIDATE_DIR] if candidate else [STL_DIR, CANDIDATE_DIR, *extra_owns]
    outputs = OutputSet(out_dir, owns=owns)
    for rel, data in {**design.files, **(extra_files or {})}.items():
        outputs.put_bytes(prefix + rel, data)
    result = outputs.commit()
    return BuildResult(design, result.changed, result.removed)


def build(bom_dir: Path | str = "bom", out_dir: Path | str = "generated",
          cache_dir: Path | None | bool = True, jobs: int = 1, progress: bool = True
          ) -> BuildResult:
    """Build ``out_dir`` from ``bom_dir`` and release it (:func:`release`) without a gate;
    nothing is written if anything fails."""
    out_dir = Path(out_dir)
    check_output_dir(out_dir)
    return release(compute(Path(bom_dir), cache_dir, jobs, progress), out_dir)


def stale_files(bom_dir: Path | str, out_dir: Path | str, cache_dir: Path | None | bool = True,
                jobs: int = 1, progress: bool = True,
                extra_files_of: Callable[[Design], Mapping[str, bytes]] | None = None,
                extra_owns: Sequence[str] = ()) -> list[str]:
    """Files of ``out_dir`` that differ from a fresh build (missing, changed or extra);
    ``extra_files_of``/``extra_owns``: the later stages' files of the release
    (:func:`release`)."""
    out_dir = Path(out_dir)
    with tempfile.TemporaryDirectory(prefix="pdw-stale-") as tmp:
        fresh = build(bom_dir, Path(tmp) / "out", cache_dir, jobs, progress).design
    files = {**fresh.files, **(extra_files_of(fresh) if extra_files_of else {})}
    differ = []
    for rel, data in sorted(files.items()):
        p = out_dir / rel
        if not p.is_file():
            differ.append(f"{rel} (missing)")
        elif p.read_bytes() != data:
            differ.append(f"{rel} (differs)")
    differ += [f"{p.relative_to(out_dir).as_posix()} (not produced by the BOM)"
               for p in _stale_stls(out_dir, fresh.files)]
    for folder in extra_owns:
        differ += [f"{p.relative_to(out_dir).as_posix()} (not produced by the BOM)"
                   for p in sorted((out_dir / folder).rglob("*"))
                   if p.is_file() and p.relative_to(out_dir).as_posix() not in files]
    return differ


__all__ = ["CANDIDATE_DIR", "BuildResult", "BuiltPart", "Design", "ParameterEntry", "bom_dir_of",
           "build", "build_parts", "compute", "entry_document", "geometry_problem",
           "hip_parameters", "leg_parameters", "make_part", "massprops_document",
           "parameter_entry", "params_document", "part_cache_key", "release", "stale_files",
           "weighed_problem"]

"""Tolerances of the BOM-level inputs (``bom/tolerances.yaml``) and the designs they sample.

``load_tolerances(path, bom)`` reads and validates the file against the BOM: every problem
is reported as ``"<file>:<line>: <key path>: <what> (<allowed>)"`` (unknown keys with a
"did you mean", a negative or non-numeric spread, an unknown distribution or correlation, a
tolerance on a part, material, segment or placement the BOM does not have), all of them at
once, as :class:`pipeline.core.errors.ValidationError`.

:class:`ToleranceModel` turns the tolerances into *inputs* (one sampled number each: a mass
factor, a position shift [m], a length [m], ...) and evaluates sampled designs:

* Each printed or bought part's mass moves its segment's mass, CoM and inertia together:
  the sample scales the part's own mass properties (one unit, part frame) and places them
  exactly as :func:`pipeline.design.segments.compose_segment` does. A printed part's walls
  (perimeters and skins, :attr:`pipeline.design.massprops.FdmResult.shell`) and its infill
  (the rest) scale separately, and both with their material's filament factor.
* An adjustable placement moves along its ``adjustable.direction``; the mirrored copy of a
  mirrored line moves with the mirrored direction.
* Copies of one BOM line share one draw (``batch``: the two planar legs stay correlated
  through shared lines) or take one each (``unit``).
* Segment lengths, the feet (radius, angle) and the knee stops change the BOM's own
  entries; the planar legs then come from :func:`pipeline.design.planar.planar_walker`.

Segment mass properties are summed as raw moments about the segment origin (mass, first
moment [kg m], second moment tensor [kg m^2]), which is linear in the scaled bodies and
exact for shifted ones, so a sample costs about a millisecond instead of the 0.36 s of a
full :meth:`pipeline.design.build.Design.rebuilt` (265 placements). :meth:`ToleranceModel.
rebuild_args` gives the BOM and printed-part properties of the same sample for
``Design.rebuilt``; the two agree to rounding (``tests/test_tolerances.py``).

Sampling: a Latin hypercube (:mod:`scipy.stats.qmc`, seeded, deterministic) in
``(0, 1)^d``: each input's n values fall one in each of n equal-probability strata. (A
scrambled Sobol sequence is as even in each input, but its columns are structured among
themselves: the given-data sensitivity estimators of :mod:`pipeline.stability.robust` then
credit inputs with effects of others, indices up to 0.5 for inputs the outcome does not
depend on, at 99 inputs and 512 samples; a Latin hypercube's columns are independent
permutations.) The points are mapped through each input's inverse distribution function
(normal truncated at ±``truncate_sigma`` standard deviations and at the physical limit, or
uniform).
Inputs with a zero spread are constant and not sampled.

Units: every perturbation is SI (kg, m, rad) or, for ``relative`` spreads, a fraction of
the design value; masses are grams, lengths millimetres and angles degrees only in the YAML.
"""

from __future__ import annotations

import difflib
import enum
import hashlib
import math
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.stats import qmc, truncnorm

from pipeline.core.bounds import check_unit_value
from pipeline.core.errors import ValidationError
from pipeline.core.units import MM
from pipeline.core.yamlsrc import YamlSource, load_yaml_source
from pipeline.design.bom import Bom, BoughtPart, MassSource, Placement, SegmentName
from pipeline.design.massprops import MassProps
from pipeline.design.planar import planar_walker
from pipeline.design.segments import (SegmentProps, bought_props, place, segment_frame)
from pipeline.model import LEG_NAMES, SPECS, PlanarWalker, param_names

TOLERANCES_FILE = "tolerances.yaml"
DEFAULT_TRUNCATE_SIGMA = 3.0
G = 1e-3
MIRROR_Z = np.diag([1.0, 1.0, -1.0])


class Distribution(str, enum.Enum):
    """How a tolerance is distributed: normal (``sigma``, truncated) or uniform
    (``half_width``)."""

    NORMAL = "normal"
    UNIFORM = "uniform"


class Correlation(str, enum.Enum):
    """Whether the copies of one BOM line share one draw (``batch``) or take one each
    (``unit``)."""

    BATCH = "batch"
    UNIT = "unit"


class InputKind(str, enum.Enum):
    """What a sampled input perturbs (and in which unit, see :class:`ToleranceInput`)."""

    MASS = "mass"                          # a bought part's mass
    WALLS = "walls"                        # a printed part's perimeters and skins
    INFILL = "infill"                      # a printed part's infill region
    WEIGHED = "weighed"                    # a weighed printed part's mass
    FILAMENT = "filament"                  # every part printed from one material's spool
    POSITION = "position"                  # an adjustable placement along its direction
    LENGTH = "length"                      # a leg segment's length
    FOOT_RADIUS = "foot_radius"
    FOOT_EPS = "foot_eps"
    KNEE_STIFFNESS = "knee_stiffness"
    KNEE_DAMPING = "knee_damping"
    KNEE_HYPEREXTENSION = "knee_hyperextension"
    PLANAR = "planar"                      # a planar parameter (``pdw robust --sigma``)

    @property
    def scales_mass(self) -> bool:
        return self in (InputKind.MASS, InputKind.WALLS, InputKind.INFILL, InputKind.WEIGHED,
                        InputKind.FILAMENT)


# --------------------------------------------------------------------------- spreads
@dataclass(frozen=True)
class Spread:
    """One tolerance.

    ``value``: the standard deviation (normal) or half width (uniform), a fraction of the
    design value when ``relative``, else in the SI unit of the quantity (kg, m, rad).
    ``truncate_sigma``: a normal draw stays within ± that many standard deviations.
    ``source``: where the number comes from; ``origin``: ``"<file name>:<line>"`` of the
    entry.
    """

    distribution: Distribution
    value: float
    relative: bool
    correlation: Correlation = Correlation.BATCH
    truncate_sigma: float = DEFAULT_TRUNCATE_SIGMA
    source: str = ""
    origin: str = ""

    @property
    def standard_deviation(self) -> float:
        """Standard deviation of the untruncated distribution (same unit as ``value``)."""
        return self.value if self.distribution is Distribution.NORMAL else self.value / math.sqrt(3)

    def describe(self, unit: str) -> str:
        """``"normal sigma 7.5 %"``, ``"uniform +-1 g"`` (``unit``: the display unit of an
        absolute spread, the value converted by :data:`DISPLAY`)."""
        if self.relative:
            v, u = 100 * self.value, "%"
        else:
            scale, u = DISPLAY.get(unit, (1.0, unit))
            v = self.value / scale
        word = "sigma " if self.distribution is Distribution.NORMAL else "+-"
        return f"{self.distribution.value} {word}{v:.3g} {u}".rstrip()


# display unit of absolute spreads: SI unit → (SI per display unit, display unit)
DISPLAY = {"kg": (G, "g"), "m": (MM, "mm"), "rad": (math.pi / 180, "deg")}

# spread units per quantity: YAML suffix → (SI factor, relative)
_UNITS = {"pct": (0.01, True), "g": (G, False), "mm": (MM, False), "deg": (math.pi / 180, False),
          "rad": (1.0, False)}
_MASS_UNITS = ("pct", "g")
_FRACTION_UNITS = ("pct",)
_LENGTH_UNITS = ("mm",)
_ANGLE_UNITS = ("deg", "rad")


@dataclass(frozen=True)
class Tolerances:
    """The validated ``tolerances.yaml``.

    ``mass``: mass_source → Spread (bought parts); ``printed``: "filament", "walls",
    "infill", "weighed" → Spread; ``position``, ``segment`` ("length", "foot_radius",
    "foot_eps") and ``knee_stop`` ("stiffness", "damping", "hyperextension") defaults;
    overrides: ``parts`` (part → {"mass" | "walls" | "infill" | "weighed": Spread}),
    ``materials`` (material → filament Spread), ``positions`` ((segment, label) → Spread),
    ``segments`` (segment → {"length" | "foot_radius" | "foot_eps": Spread}).
    ``sha256``: of the file's bytes; ``path``: where it was read.
    """

    mass: Mapping[MassSource, Spread]
    printed: Mapping[str, Spread]
    position: Spread
    segment: Mapping[str, Spread]
    knee_stop: Mapping[str, Spread]
    parts: Mapping[str, Mapping[str, Spread]]
    materials: Mapping[str, Spread]
    positions: Mapping[tuple[SegmentName, str], Spread]
    segments: Mapping[SegmentName, Mapping[str, Spread]]
    sha256: str
    path: str

    def mass_spread(self, part: BoughtPart) -> Spread:
        return self.parts.get(part.name, {}).get("mass") or self.mass[part.mass_source]

    def printed_spread(self, part: str, what: str) -> Spread:
        return self.parts.get(part, {}).get(what) or self.printed[what]

    def filament_spread(self, material: str) -> Spread:
        return self.materials.get(material) or self.printed["filament"]

    def position_spread(self, segment: SegmentName, label: str) -> Spread:
        return self.positions.get((segment, label)) or self.position

    def segment_spread(self, segment: SegmentName, what: str) -> Spread:
        return self.segments.get(segment, {}).get(what) or self.segment[what]


def zero_tolerances(path: str = "<none>") -> Tolerances:
    """Tolerances that are all zero (nothing is sampled from the BOM)."""
    z = Spread(Distribution.NORMAL, 0.0, True, source="zero")
    return Tolerances(
        mass=MappingProxyType({s: z for s in MassSource}),
        printed=MappingProxyType({k: z for k in ("filament", "walls", "infill", "weighed")}),
        position=replace(z, relative=False, correlation=Correlation.UNIT),
        segment=MappingProxyType({k: replace(z, relative=False)
                                  for k in ("length", "foot_radius", "foot_eps")}),
        knee_stop=MappingProxyType({"stiffness": z, "damping": z,
                                    "hyperextension": replace(z, relative=False)}),
        parts=MappingProxyType({}), materials=MappingProxyType({}),
        positions=MappingProxyType({}), segments=MappingProxyType({}),
        sha256=hashlib.sha256(b"").hexdigest(), path=path)


# --------------------------------------------------------------------------- loading
def _describe(v: Any) -> str:
    if v is None:
        return "null (empty)"
    if isinstance(v, bool):
        return f"{v!r} (true/false)"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    text = repr(v)
    return (text[:57] + "..." if len(text) > 60 else text) + f" ({type(v).__name__})"


def _unknown(key: str, allowed: Sequence[str], what: str = "key") -> str:
    close = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"unknown {what} {key!r} ({hint}allowed: {', '.join(allowed)})"


class _Reader:
    """Validation of one tolerances file against a BOM (problems collected in ``src``)."""

    ENTRY_KEYS = ("distribution", "correlation", "truncate_sigma", "source")

    def __init__(self, src: YamlSource):
        self.src = src

    def mapping(self, path: tuple, value: Any, allowed: Sequence[str] | None, what: str
                ) -> dict | None:
        if not isinstance(value, dict):
            self.src.problem(path, f"expected {what}, found {_describe(value)}", value_line=True)
            return None
        if allowed is not None:
            for k in value:
                if k not in allowed:
                    self.src.problem(path + (k,), _unknown(k, allowed))
        return value

    def entry(self, path: tuple, body: Any, units: Sequence[str], base: Spread | None,
              correlation: bool) -> Spread | None:
        """One distribution entry; ``base`` (an override's default) fills the keys left
        out, else every key is required. ``correlation``: whether the entry may say batch
        or unit (quantities with one value per segment or robot may not)."""
        spread_keys = [f"{p}_{u}" for p in ("sigma", "half_width") for u in units]
        allowed = [k for k in self.ENTRY_KEYS if correlation or k != "correlation"] + spread_keys
        d = self.mapping(path, body, allowed, "a tolerance mapping (distribution, "
                         f"sigma_/half_width_<{'|'.join(units)}>, source)")
        if d is None:
            return None
        if not correlation and "correlation" in d:
            self.src.problem(path + ("correlation",), "correlation does not apply here: this "
                             "quantity has one value per segment or per robot")
        ok = True
        dist = base.distribution if base is not None else None
        if "distribution" in d:
            v = d["distribution"]
            try:
                dist = Distribution(v)
            except ValueError:
                close = difflib.get_close_matches(str(v), [x.value for x in Distribution], n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                self.src.problem(path + ("distribution",), f"{_describe(v)} is not allowed "
                                 f"(must be one of normal, uniform{hint})", value_line=True)
                ok = False
        elif base is None:
            self.src.problem(path, "missing key 'distribution' (normal or uniform)")
            ok = False
        corr = base.correlation if base is not None else Correlation.BATCH
        if correlation and "correlation" in d:
            v = d["correlation"]
            try:
                corr = Correlation(v)
            except ValueError:
                self.src.problem(path + ("correlation",), f"{_describe(v)} is not allowed "
                                 "(must be one of batch, unit)", value_line=True)
                ok = False
        elif correlation and base is None:
            self.src.problem(path, "missing key 'correlation' (batch or unit)")
            ok = False
        trunc = base.truncate_sigma if base is not None else DEFAULT_TRUNCATE_SIGMA
        if "truncate_sigma" in d:
            v = d["truncate_sigma"]
            if not self._finite(v) or not v > 0:
                self.src.problem(path + ("truncate_sigma",), f"{_describe(v)} is not allowed "
                                 "(must be a number > 0)", value_line=True)
                ok = False
            else:
                trunc = float(v)
        source = d.get("source")
        if "source" in d and (not isinstance(source, str) or not source.strip()):
            self.src.problem(path + ("source",), f"{_describe(source)} is not allowed (must "
                             "be non-empty text: where the number comes from)", value_line=True)
            ok = False
        elif "source" not in d:
            self.src.problem(path, "missing key 'source' (where the number comes from"
                             + (", and why this line differs from its default)" if base else ")"))
            ok = False
        given = [k for k in spread_keys if k in d]
        value, relative = (base.value, base.relative) if base is not None else (None, None)
        if len(given) > 1:
            self.src.problem(path + (given[1],), f"give one spread, not {' and '.join(given)}")
            ok = False
        elif given:
            key = given[0]
            v = d[key]
            prefix = "sigma" if key.startswith("sigma_") else "half_width"
            unit = key[len(prefix) + 1:]
            want = Distribution.NORMAL if prefix == "sigma" else Distribution.UNIFORM
            if not self._finite(v):
                self.src.problem(path + (key,), f"{_describe(v)} is not allowed (must be a "
                                 "finite number >= 0)", value_line=True)
                ok = False
            elif v < 0:
                self.src.problem(path + (key,), f"{_describe(v)} is not allowed (an "
                                 "uncertainty must be >= 0)", value_line=True)
                ok = False
            elif check_unit_value(key, v) is not None:
                self.src.problem(path + (key,), check_unit_value(key, v), value_line=True)
                ok = False
            else:
                factor, relative = _UNITS[unit]
                value = float(v) * factor
                if relative and want is Distribution.UNIFORM and value >= 1.0:
                    self.src.problem(path + (key,), f"{_describe(v)} is not allowed (a "
                                     "uniform relative spread must be < 100 %)", value_line=True)
                    ok = False
            if dist is not None and dist is not want:
                self.src.problem(path + (key,), f"{key} is a {want.value} spread but the "
                                 f"distribution is {dist.value} (a normal distribution takes "
                                 "sigma_*, a uniform one half_width_*)")
                ok = False
        elif base is None:
            self.src.problem(path, "missing the spread: one of " + ", ".join(spread_keys))
            ok = False
        elif dist is not base.distribution:
            self.src.problem(path + ("distribution",), f"the distribution changes to "
                             f"{dist.value}: give its spread too ("
                             + ("sigma_*" if dist is Distribution.NORMAL else "half_width_*") + ")")
            ok = False
        if not ok or dist is None or value is None:
            return None
        # the file's name, not its path: results must not depend on where the clone is
        line = self.src.line(path)
        return Spread(dist, value, bool(relative), corr, trunc, " ".join(source.split()),
                      f"{Path(self.src.path).name}:{line}")

    @staticmethod
    def _finite(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    def group(self, path: tuple, body: Any, spec: Mapping[str, tuple[Sequence[str], bool]],
              base: Mapping[str, Spread] | None = None) -> dict[str, Spread]:
        """A mapping of named entries (``spec``: name → (units, correlation allowed));
        without ``base`` every name is required."""
        d = self.mapping(path, body, tuple(spec), "a mapping of " + ", ".join(spec))
        out: dict[str, Spread] = {}
        if d is None:
            return out
        for name, (units, corr) in spec.items():
            if name not in d:
                if base is None:
                    self.src.problem(path, f"missing key {name!r}")
                continue
            s = self.entry(path + (name,), d[name], units, None if base is None else base.get(name),
                           corr)
            if s is not None:
                out[name] = s
        return out


_PRINTED_SPEC = {"filament": (_FRACTION_UNITS, False), "walls": (_FRACTION_UNITS, True),
                 "infill": (_FRACTION_UNITS, True), "weighed": (_MASS_UNITS, True)}
_SEGMENT_SPEC = {"length": (_LENGTH_UNITS, False), "foot_radius": (_LENGTH_UNITS, False),
                 "foot_eps": (_ANGLE_UNITS, False)}
_KNEE_SPEC = {"stiffness": (_FRACTION_UNITS, False), "damping": (_FRACTION_UNITS, False),
              "hyperextension": (_ANGLE_UNITS, False)}
_TOP_KEYS = ("defaults", "parts", "materials", "positions", "segments")
_DEFAULT_KEYS = ("mass", "printed", "position", "segment", "knee_stop")
_SHANKS = (SegmentName.OUTER_SHANK, SegmentName.INNER_SHANK)


def load_tolerances(path: Path | str, bom: Bom) -> Tolerances:
    """Read and validate ``path`` (``bom/tolerances.yaml``) against ``bom``.

    Raises
    ------
    ValidationError
        with one message per problem, ``"<file>:<line>: <key path>: <problem>"``.
    """
    path = Path(path)
    src = load_yaml_source(path, display=str(path))
    if src.problems:
        raise ValidationError(src.problems)
    r = _Reader(src)
    top = r.mapping((), src.data if src.data is not None else None, _TOP_KEYS,
                    "a mapping with keys " + ", ".join(_TOP_KEYS)) or {}
    defaults = {}
    if "defaults" not in top and src.data is not None and isinstance(src.data, dict):
        src.problem((), "missing key 'defaults'")
    if "defaults" in top:
        defaults = r.mapping(("defaults",), top["defaults"], _DEFAULT_KEYS,
                             "a mapping of " + ", ".join(_DEFAULT_KEYS)) or {}
        for k in _DEFAULT_KEYS:
            if isinstance(top["defaults"], dict) and k not in defaults:
                src.problem(("defaults",), f"missing key {k!r}")
    mass: dict[MassSource, Spread] = {}
    if "mass" in defaults:
        spec = {s.value: (_MASS_UNITS, True) for s in MassSource}
        got = r.group(("defaults", "mass"), defaults["mass"], spec)
        mass = {MassSource(k): v for k, v in got.items()}
    printed = r.group(("defaults", "printed"), defaults["printed"], _PRINTED_SPEC) \
        if "printed" in defaults else {}
    position = r.entry(("defaults", "position"), defaults["position"], _LENGTH_UNITS, None, True) \
        if "position" in defaults else None
    segment = r.group(("defaults", "segment"), defaults["segment"], _SEGMENT_SPEC) \
        if "segment" in defaults else {}
    knee = r.group(("defaults", "knee_stop"), defaults["knee_stop"], _KNEE_SPEC) \
        if "knee_stop" in defaults else {}

    # per-line overrides, checked against the BOM
    parts: dict[str, dict[str, Spread]] = {}
    body = top.get("parts")
    if body is not None and r.mapping(("parts",), body, None, "a mapping of parts by name"):
        names = sorted(set(bom.bought) | set(bom.printed))
        for name, entry in body.items():
            p = ("parts", name)
            if name in bom.bought:
                spec = {"mass": (_MASS_UNITS, True)}
                base = {"mass": mass.get(bom.bought[name].mass_source)}
            elif name in bom.printed:
                pp = bom.printed[name]
                spec = {k: v for k, v in _PRINTED_SPEC.items() if k != "filament"}
                if pp.weighed_mass_kg is None:
                    spec.pop("weighed")
                else:
                    spec = {"weighed": spec["weighed"]}
                base = printed
            else:
                src.problem(p, _unknown(name, names, "part"))
                continue
            if isinstance(entry, dict):
                for k in entry:
                    if k not in spec and k in ("mass", "walls", "infill", "weighed"):
                        what = ("a bought part has a mass" if name in bom.bought else
                                "a weighed printed part has only 'weighed'"
                                if bom.printed[name].weighed_mass_kg is not None else
                                "a printed part without weighed_mass_g has walls and infill")
                        src.problem(p + (k,), f"{k!r} does not apply to {name!r} ({what}; "
                                    f"allowed: {', '.join(spec)})")
                        entry = {kk: vv for kk, vv in entry.items() if kk != k}
            got = r.group(p, entry, spec, base)
            if got:
                parts[name] = got
    materials: dict[str, Spread] = {}
    body = top.get("materials")
    if body is not None and r.mapping(("materials",), body, None, "a mapping of materials"):
        used = sorted({pp.material.name for pp in bom.printed.values()})
        for name, entry in body.items():
            p = ("materials", name)
            if name not in used:
                src.problem(p, _unknown(name, used, "printed material"))
                continue
            got = r.group(p, entry, {"filament": _PRINTED_SPEC["filament"]}, printed)
            if "filament" in got:
                materials[name] = got["filament"]
    positions: dict[tuple[SegmentName, str], Spread] = {}
    body = top.get("positions")
    if body is not None and r.mapping(("positions",), body, None,
                                      "a mapping segment -> placement label -> tolerance"):
        segs = [s.value for s in SegmentName]
        for seg_name, labels in body.items():
            p = ("positions", seg_name)
            if seg_name not in segs:
                src.problem(p, _unknown(seg_name, segs, "segment"))
                continue
            seg = bom.segments[SegmentName(seg_name)]
            adjustable = [pl.label for pl in seg.placements if pl.adjustable is not None]
            if not r.mapping(p, labels, None, "a mapping of adjustable placement labels"):
                continue
            for label, entry in labels.items():
                if label not in adjustable:
                    src.problem(p + (label,), _unknown(label, adjustable,
                                                        f"adjustable placement of {seg_name}"))
                    continue
                s = r.entry(p + (label,), entry, _LENGTH_UNITS, position, True)
                if s is not None:
                    positions[(SegmentName(seg_name), label)] = s
    segments: dict[SegmentName, dict[str, Spread]] = {}
    body = top.get("segments")
    if body is not None and r.mapping(("segments",), body, None, "a mapping of segments"):
        legs = [s.value for s in SegmentName if s is not SegmentName.HIP]
        for seg_name, entry in body.items():
            p = ("segments", seg_name)
            if seg_name not in legs:
                src.problem(p, _unknown(seg_name, legs, "leg segment"))
                continue
            name = SegmentName(seg_name)
            spec = dict(_SEGMENT_SPEC) if name in _SHANKS else {"length": _SEGMENT_SPEC["length"]}
            if isinstance(entry, dict):
                for k in entry:
                    if k in ("foot_radius", "foot_eps") and k not in spec:
                        src.problem(p + (k,), f"{k!r} does not apply to {seg_name} (a thigh "
                                    "has no foot)")
                entry = {k: v for k, v in entry.items() if k in spec or k not in _SEGMENT_SPEC} \
                    if isinstance(entry, dict) else entry
            got = r.group(p, entry, spec, segment)
            if got:
                segments[name] = got
    if src.problems:
        raise ValidationError(src.problems)
    return Tolerances(
        mass=MappingProxyType(mass), printed=MappingProxyType(printed), position=position,
        segment=MappingProxyType(segment), knee_stop=MappingProxyType(knee),
        parts=MappingProxyType({k: MappingProxyType(v) for k, v in parts.items()}),
        materials=MappingProxyType(materials), positions=MappingProxyType(positions),
        segments=MappingProxyType({k: MappingProxyType(v) for k, v in segments.items()}),
        sha256=hashlib.sha256(src.raw).hexdigest(), path=str(path))


# --------------------------------------------------------------------------- planar --sigma
def parse_sigma(items: Sequence[str]) -> list[tuple[str, float]]:
    """``["m_U=0.01", "outer.k=50"]`` → ``[("m_U", 0.01), ("outer.k", 50.0)]`` (SI
    standard deviations of planar parameters by their ``--set`` names).

    Raises
    ------
    ValueError
        naming the argument: not NAME=VALUE, an unknown name, a non-numeric, negative or
        non-finite value, or a name given twice.
    """
    out: list[tuple[str, float]] = []
    allowed = param_names()
    for a in items:
        name, sep, raw = str(a).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"--sigma expects NAME=VALUE, got {a!r}")
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"--sigma {a}: unknown planar parameter {name!r}{hint}; see "
                             "`pdw gait --help` for the names")
        try:
            v = float(raw)
        except ValueError:
            raise ValueError(f"--sigma {a}: {raw!r} is not a number") from None
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"--sigma {a}: the standard deviation must be a finite number "
                             f">= 0 (SI units of {name}), got {raw!r}")
        if any(n == name for n, _ in out):
            raise ValueError(f"--sigma {name} is given twice")
        out.append((name, v))
    return out


def _planar_value(walker: PlanarWalker, name: str) -> float:
    if "." in name:
        leg, _, p = name.partition(".")
        return float(getattr(walker.leg(leg), p))
    if name in ("M", "I_H", "g"):
        return float(getattr(walker, name))
    return float(np.mean([getattr(walker.leg(l), name) for l in LEG_NAMES]))  # as the maps


def _planar_floor(walker: PlanarWalker, name: str) -> float | None:
    """The most negative shift the parameter allows (its value must stay > 0 or >= 0)."""
    base = name.partition(".")[2] or name
    if base not in ("m_U", "I_U", "L_U", "m_B", "I_B", "L_B", "R", "k", "d", "M", "I_H",
                    "knee_stop"):
        return None
    if "." in name or base in ("M", "I_H"):
        return -_planar_value(walker, name)
    return -min(float(getattr(walker.leg(l), base)) for l in LEG_NAMES)


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class ToleranceInput:
    """One sampled input.

    ``name``: a stable identifier (``"mass:hip_weight"``, ``"position:inner_thigh/MCU"``,
    ``"length:outer_thigh"``, ``"sigma:m_U"``); ``kind`` what it perturbs; ``target`` the
    part, material, segment or planar parameter; ``spread``; ``nominal`` the design value
    the spread refers to (SI: kg per unit, m, rad, N m/rad, ...); ``unit`` the SI unit of
    the perturbation (``"1"`` for a fraction of ``nominal``); ``floor`` the most negative
    perturbation that keeps the quantity physical (None: unbounded); ``copies`` how many
    physical units take this draw; ``description`` in words.
    """

    name: str
    kind: InputKind
    target: str
    spread: Spread
    nominal: float
    unit: str
    floor: float | None
    copies: int
    description: str

    @property
    def quantity_unit(self) -> str:
        """SI unit of the perturbed quantity."""
        if self.kind is InputKind.PLANAR:
            return SPECS[self.target.partition(".")[2] or self.target].unit
        return _QUANTITY_UNITS.get(self.kind, "kg")

    def transform(self, u: np.ndarray) -> np.ndarray:
        """Perturbations (same shape as ``u``, values in (0, 1)) in ``unit``: the inverse
        distribution function of the spread, truncated at ``floor``."""
        s = self.spread
        u = np.asarray(u, dtype=float)
        if s.value == 0:
            return np.zeros_like(u)
        if s.distribution is Distribution.NORMAL:
            a = -s.truncate_sigma
            if self.floor is not None:
                a = max(a, self.floor / s.value)
            return s.value * truncnorm.ppf(u, a, s.truncate_sigma)
        lo = -s.value if self.floor is None else max(-s.value, self.floor)
        return lo + u * (s.value - lo)

    def to_dict(self) -> dict:
        s = self.spread
        return {"name": self.name, "kind": self.kind.value, "target": self.target,
                "distribution": s.distribution.value,
                "spread": s.value, "relative": s.relative,
                "standard_deviation": s.standard_deviation,
                "correlation": s.correlation.value, "truncate_sigma": s.truncate_sigma,
                "nominal": self.nominal, "unit": self.unit,
                "quantity_unit": self.quantity_unit, "copies": self.copies,
                "description": self.description, "source": s.source, "origin": s.origin}


_QUANTITY_UNITS = {InputKind.POSITION: "m", InputKind.LENGTH: "m", InputKind.FOOT_RADIUS: "m",
                   InputKind.FOOT_EPS: "rad", InputKind.KNEE_HYPEREXTENSION: "rad",
                   InputKind.KNEE_STIFFNESS: "N*m/rad", InputKind.KNEE_DAMPING: "N*m*s/rad"}


def _side(z: float) -> str:
    """Segment z → the robot's side (z = x × y is the robot's left)."""
    return "left" if z > 1e-12 else "right" if z < -1e-12 else "middle"


# --------------------------------------------------------------------------- the model
@dataclass(frozen=True)
class _Term:
    """A body of one segment (raw moments about the segment origin, design pose),
    scaled by ``prod(1 + k_j δ_j)`` over ``factors`` ((column, k)) and shifted by
    ``δ_shift · direction`` [m]."""

    segment: int
    mass: float
    first: np.ndarray
    second: np.ndarray
    factors: tuple[tuple[int, float], ...]
    shift: tuple[int, np.ndarray] | None


@dataclass(frozen=True)
class _Piece:
    """Copies of one placement line that take the same draws: pose index (0 as given,
    1 mirrored), number of copies, and the indices of its mass, walls, infill, position
    inputs (None where not sampled)."""

    pose: int
    copies: int
    mass: int | None = None
    walls: int | None = None
    infill: int | None = None
    position: int | None = None
    unit_name: str = ""


class ToleranceModel:
    """The sampled inputs of a design and the walkers they give (module docstring).

    Parameters
    ----------
    bom : Bom
        The design's BOM (positions as placed: a tuned BOM gives the same inputs around its
        own positions).
    fdm : mapping part name → :class:`pipeline.design.massprops.FdmResult`
        Each printed part's mass properties and its walls (``shell``), one unit, part frame.
    tolerances : Tolerances or None
        None: no BOM tolerance is sampled (only ``sigma``).
    sigma : sequence of (planar name, standard deviation [SI])
        Normal perturbations of planar parameters added after the BOM (``m_U`` moves both
        legs by one draw, ``outer.m_U`` one leg), truncated at ±3 sigma and at the
        parameter's physical limit.
    """

    def __init__(self, bom: Bom, fdm: Mapping[str, Any], tolerances: Tolerances | None,
                 sigma: Sequence[tuple[str, float]] = ()):
        self.bom = bom
        self.tolerances = tolerances
        self.sigma = tuple((str(n), float(v)) for n, v in sigma)
        self._fdm = dict(fdm)
        self._segments = list(bom.segments)
        self.inputs: list[ToleranceInput] = []
        self._pieces: dict[tuple[SegmentName, int], list[_Piece]] = {}
        self._build_inputs()
        self._terms = self._build_terms()
        self.design_walker = self.walker(np.zeros(len(self.inputs)))
        for name, sd in self.sigma:      # planar perturbations act after the BOM
            spread = Spread(Distribution.NORMAL, sd, False, Correlation.BATCH,
                            DEFAULT_TRUNCATE_SIGMA, "pdw robust --sigma", "--sigma")
            self._add(f"sigma:{name}", InputKind.PLANAR, name, spread,
                      _planar_value(self.design_walker, name),
                      SPECS[name.partition(".")[2] or name].unit,
                      _planar_floor(self.design_walker, name), 1,
                      f"planar parameter {name} (--sigma, normal)")

    # -- inputs ------------------------------------------------------------------------
    def _add(self, name, kind, target, spread, nominal, unit, floor, copies, description
             ) -> int | None:
        if spread is None or spread.value == 0:
            return None
        if any(i.name == name for i in self.inputs):   # two lines with one label and side
            k = 2
            while any(i.name == f"{name} [{k}]" for i in self.inputs):
                k += 1
            name = f"{name} [{k}]"
        self.inputs.append(ToleranceInput(name, kind, target, spread, float(nominal), unit,
                                          floor, int(copies), description))
        return len(self.inputs) - 1

    def _mass_like(self, kind: InputKind, name: str, target: str, spread: Spread,
                   unit_mass_kg: float, copies: int, words: str) -> int | None:
        if spread.relative:
            return self._add(name, kind, target, spread, unit_mass_kg, "1", -1.0, copies, words)
        return self._add(name, kind, target, spread, unit_mass_kg, "kg", -unit_mass_kg, copies,
                         words)

    def _build_inputs(self) -> None:
        bom, tol = self.bom, self.tolerances
        placed = bom.placed_copies()
        if tol is not None:
            # one filament factor per printed material
            for mat in sorted({p.material.name for p in bom.printed.values()
                               if p.weighed_mass_kg is None}):
                n = sum(placed.get(p.name, 0) for p in bom.printed.values()
                        if p.material.name == mat and p.weighed_mass_kg is None)
                self._add(f"filament:{mat}", InputKind.FILAMENT, mat, tol.filament_spread(mat),
                          1.0, "1", -1.0, n, f"{mat} filament (every part printed from the "
                          "spool: its mean diameter)")
            batch: dict[tuple[str, str], int | None] = {}
            for seg_name, seg in bom.segments.items():
                for i, pl in enumerate(seg.placements):
                    self._pieces[(seg_name, i)] = self._line_pieces(seg_name, seg, i, pl, batch,
                                                                    placed)
            # leg segments, feet, knee stop
            for seg_name, seg in bom.segments.items():
                if seg.length_m is not None:
                    self._add(f"length:{seg_name.value}", InputKind.LENGTH, seg_name.value,
                              tol.segment_spread(seg_name, "length"), seg.length_m, "m",
                              -seg.length_m, 1, f"{seg_name.value} length (joint to joint)")
                if seg.foot is not None:
                    self._add(f"foot_radius:{seg_name.value}", InputKind.FOOT_RADIUS,
                              seg_name.value, tol.segment_spread(seg_name, "foot_radius"),
                              seg.foot.radius_m, "m", -seg.foot.radius_m, 1,
                              f"{seg_name.value} foot radius")
                    self._add(f"foot_eps:{seg_name.value}", InputKind.FOOT_EPS, seg_name.value,
                              tol.segment_spread(seg_name, "foot_eps"), seg.foot.eps_rad, "rad",
                              None, 1, f"{seg_name.value} foot angle eps")
            ks = bom.knee_stop
            pads = placed.get("knee_stop", 0)
            self._add("knee_stop.stiffness", InputKind.KNEE_STIFFNESS, "knee_stop",
                      tol.knee_stop["stiffness"], ks.stiffness_nm_per_rad, "1", -1.0, pads,
                      "knee-stop stiffness k (TPU pads)")
            self._add("knee_stop.damping", InputKind.KNEE_DAMPING, "knee_stop",
                      tol.knee_stop["damping"], ks.damping_nms_per_rad, "1", -1.0, pads,
                      "knee-stop damping d (TPU pads)")
            self._add("knee_stop.hyperextension", InputKind.KNEE_HYPEREXTENSION, "knee_stop",
                      tol.knee_stop["hyperextension"], ks.hyperextension_rad, "rad",
                      -ks.hyperextension_rad, pads, "knee-stop angle (hyperextension)")
        else:
            for seg_name, seg in bom.segments.items():
                for i, pl in enumerate(seg.placements):
                    self._pieces[(seg_name, i)] = [_Piece(k, pl.quantity)
                                                   for k in range(len(pl.poses()))]

    def _line_pieces(self, seg_name: SegmentName, seg, i: int, pl: Placement,
                     batch: dict, placed: Mapping[str, int]) -> list[_Piece]:
        """The pieces of one placement line and their inputs (created on first use)."""
        tol = self.tolerances
        bom = self.bom
        poses = pl.poses()
        part = pl.part
        where = f"{seg_name.value}/{pl.label}"
        specs: dict[str, Spread] = {}
        if part in bom.bought:
            specs["mass"] = tol.mass_spread(bom.bought[part])
        else:
            pp = bom.printed[part]
            if pp.weighed_mass_kg is not None:
                specs["weighed"] = tol.printed_spread(part, "weighed")
            else:
                specs["walls"] = tol.printed_spread(part, "walls")
                if self._infill_split(part) is not None:
                    specs["infill"] = tol.printed_spread(part, "infill")
        pos_spread = tol.position_spread(seg_name, pl.label) if pl.adjustable is not None else None
        unit_mass = any(s.correlation is Correlation.UNIT and s.value > 0 for s in specs.values())
        unit_pos = pos_spread is not None and pos_spread.correlation is Correlation.UNIT \
            and pos_spread.value > 0
        pieces = []
        per_copy = unit_mass or (unit_pos and pl.quantity > 1)
        line_pos = None
        if pos_spread is not None and not unit_pos:
            line_pos = self._add(f"position:{where}", InputKind.POSITION, where, pos_spread,
                                 float(pl.position @ np.asarray(pl.adjustable.direction)), "m",
                                 None, pl.copies, f"position of {pl.label} ({seg_name.value}) "
                                 "along its adjustable direction, all copies together")
        for k, (p, _r, _m) in enumerate(poses):
            side = _side(p[2]) if len(poses) > 1 or abs(p[2]) > 1e-12 else ""
            copies = range(pl.quantity) if per_copy else [None]
            pose_pos = line_pos
            if unit_pos and not per_copy:
                pose_pos = self._add(f"position:{where} ({side})", InputKind.POSITION, where,
                                     pos_spread, float(p @ self._direction(pl, k)), "m", None, 1,
                                     f"position of the {side} {pl.label} ({seg_name.value}) "
                                     "along its adjustable direction")
            for c in copies:
                tag = (f" ({side}{'' if c is None or pl.quantity == 1 else f' #{c + 1}'})"
                       if side or (c is not None and pl.quantity > 1) else "")
                unit_name = f"{part}@{where}{tag}"
                piece_inputs: dict[str, int | None] = {}
                for what, spread in specs.items():
                    kind = InputKind(what)
                    unit_kg = self._unit_mass(part, what)
                    if spread.correlation is Correlation.UNIT and spread.value > 0:
                        col = self._mass_like(kind, f"{what}:{unit_name}", part, spread, unit_kg,
                                              1 if c is not None else pl.quantity,
                                              f"{self._what(what, part)} of one copy: {unit_name}")
                    else:
                        key = (what, part)
                        if key not in batch:
                            batch[key] = self._mass_like(
                                kind, f"{what}:{part}", part, spread, unit_kg, placed.get(part, 0),
                                f"{self._what(what, part)} ({placed.get(part, 0)} units, one "
                                "batch)")
                        col = batch[key]
                    piece_inputs[what] = col
                pos = pose_pos
                if unit_pos and per_copy:
                    pos = self._add(f"position:{where}{tag}", InputKind.POSITION, where, pos_spread,
                                    float(p @ self._direction(pl, k)), "m", None, 1,
                                    f"position of {unit_name} along its adjustable direction")
                pieces.append(_Piece(k, 1 if c is not None else pl.quantity,
                                     piece_inputs.get("mass", piece_inputs.get("weighed")),
                                     piece_inputs.get("walls"), piece_inputs.get("infill"), pos,
                                     unit_name))
        return pieces

    @staticmethod
    def _what(what: str, part: str) -> str:
        return {"mass": f"mass of {part}", "weighed": f"weighed mass of {part}",
                "walls": f"walls (perimeters, skins) of printed {part}",
                "infill": f"infill of printed {part}"}[what]

    def _unit_mass(self, part: str, what: str) -> float:
        if part in self.bom.bought:
            return self.bom.bought[part].mass_kg
        f = self._fdm[part]
        split = self._infill_split(part)
        if what == "infill" and split is not None:
            return split[1].mass_kg
        if what == "walls" and split is not None:
            return split[0].mass_kg
        return f.props.mass_kg

    def _infill_split(self, part: str) -> tuple[MassProps, MassProps] | None:
        """(walls, infill) mass properties of one unit (part frame), or None when the part
        is one body for the tolerances (printed solid, no infill, weighed)."""
        pp = self.bom.printed[part]
        f = self._fdm[part]
        if (pp.weighed_mass_kg is not None or pp.print.infill_fraction >= 1.0
                or pp.print.infill_fraction <= 0.0 or f.shell is None):
            return None
        if f.props.mass_kg - f.shell.mass_kg <= 1e-9 * f.props.mass_kg:
            return None
        return f.shell, f.props - f.shell

    @staticmethod
    def _direction(pl: Placement, pose: int) -> np.ndarray:
        d = np.asarray(pl.adjustable.direction, dtype=float)
        return MIRROR_Z @ d if pose == 1 else d

    # -- terms -------------------------------------------------------------------------
    def _bodies(self, part: str) -> list[tuple[MassProps, str]]:
        """One unit's bodies (part frame) and which tolerance scales each."""
        if part in self.bom.bought:
            return [(bought_props(self.bom.bought[part]), "mass")]
        split = self._infill_split(part)
        if split is None:
            return [(self._fdm[part].props, "walls")]
        return [(split[0], "walls"), (split[1], "infill")]

    def _build_terms(self) -> list[_Term]:
        terms: list[_Term] = []
        filament = {i.target: j for j, i in enumerate(self.inputs) if i.kind is InputKind.FILAMENT}
        for s, (seg_name, seg) in enumerate(self.bom.segments.items()):
            frame = segment_frame(seg_name)
            for i, pl in enumerate(seg.placements):
                poses = pl.poses()
                bodies = self._bodies(pl.part)
                weighed = pl.part in self.bom.printed and \
                    self.bom.printed[pl.part].weighed_mass_kg is not None
                for piece in self._pieces[(seg_name, i)]:
                    p, r, mirrored = poses[piece.pose]
                    for body, what in bodies:
                        placed = place(body, r, p, mirrored, piece.copies, frame)
                        m, first, second = placed.moments()
                        cols = []
                        col = {"mass": piece.mass, "walls": piece.walls if not weighed else
                               piece.mass, "infill": piece.infill}[what]
                        if col is not None:
                            cols.append(col)
                        if pl.part in self.bom.printed and not weighed:
                            mat = self.bom.printed[pl.part].material.name
                            if filament.get(mat) is not None:
                                cols.append(filament[mat])
                        factors = tuple((c, self._fraction(c)) for c in cols)
                        shift = None
                        if piece.position is not None:
                            shift = (piece.position, self._direction(pl, piece.pose))
                        terms.append(_Term(s, m, np.array(first), np.array(second), factors,
                                           shift))
        return terms

    def _fraction(self, col: int) -> float:
        """Factor per unit of a mass-like input's perturbation (1 for a fraction, 1/nominal
        for an absolute mass)."""
        i = self.inputs[col]
        return 1.0 if i.unit == "1" else 1.0 / i.nominal

    # -- sampling ----------------------------------------------------------------------
    @property
    def dimension(self) -> int:
        return len(self.inputs)

    @property
    def names(self) -> list[str]:
        return [i.name for i in self.inputs]

    def sample_unit(self, n: int, seed: int) -> np.ndarray:
        """``n`` points of a seeded Latin hypercube in (0, 1)^d (:func:`lhs_points`)."""
        if n < 1:
            raise ValueError(f"the number of samples must be >= 1, got {n}")
        return lhs_points(self.dimension, n, seed)

    def perturbations(self, u: np.ndarray) -> np.ndarray:
        """(n, d) perturbations (each input's ``unit``) of (n, d) points in (0, 1)^d."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if u.shape[1] != self.dimension:
            raise ValueError(f"expected {self.dimension} columns, got {u.shape[1]}")
        out = np.zeros_like(u)
        for j, inp in enumerate(self.inputs):
            out[:, j] = inp.transform(u[:, j])
        return out

    # -- evaluation --------------------------------------------------------------------
    def segment_props(self, delta: np.ndarray) -> list[dict[SegmentName, MassProps]]:
        """Each sample's segment mass properties (segment frames) for (n, d) perturbations."""
        delta = np.atleast_2d(np.asarray(delta, dtype=float))
        n = delta.shape[0]
        k = len(self._segments)
        m = np.zeros((n, k))
        f = np.zeros((n, k, 3))
        S = np.zeros((n, k, 3, 3))
        for t in self._terms:
            c = np.ones(n)
            for col, frac in t.factors:
                c = c * (1.0 + frac * delta[:, col])
            if t.shift is None:
                m[:, t.segment] += c * t.mass
                f[:, t.segment] += c[:, None] * t.first
                S[:, t.segment] += c[:, None, None] * t.second
            else:
                col, d = t.shift
                sh = delta[:, col][:, None] * d[None, :]                 # (n, 3) [m]
                ff = t.first[None, :] + t.mass * sh
                ss = (t.second[None] + t.first[None, :, None] * sh[:, None, :]
                      + sh[:, :, None] * t.first[None, None, :]
                      + t.mass * sh[:, :, None] * sh[:, None, :])
                m[:, t.segment] += c * t.mass
                f[:, t.segment] += c[:, None] * ff
                S[:, t.segment] += c[:, None, None] * ss
        out = []
        for i in range(n):
            out.append({name: MassProps.from_moments(m[i, s], f[i, s], S[i, s],
                                                     segment_frame(name))
                        for s, name in enumerate(self._segments)})
        return out

    def _scalar(self, delta_row: np.ndarray, kind: InputKind, target: str) -> float:
        for j, inp in enumerate(self.inputs):
            if inp.kind is kind and inp.target == target:
                return float(delta_row[j])
        return 0.0

    def sampled_bom(self, delta_row: np.ndarray) -> Bom:
        """The BOM's segment lengths, feet and knee stop of one sample (placements and
        masses as designed: they enter through :meth:`segment_props`)."""
        bom = self.bom
        segs = {}
        for name, seg in bom.segments.items():
            length = seg.length_m
            if length is not None:
                length = length + self._scalar(delta_row, InputKind.LENGTH, name.value)
            foot = seg.foot
            if foot is not None:
                dr = self._scalar(delta_row, InputKind.FOOT_RADIUS, name.value)
                de = self._scalar(delta_row, InputKind.FOOT_EPS, name.value)
                foot = replace(foot, radius_m=foot.radius_m + dr, eps_rad=foot.eps_rad + de)
            segs[name] = replace(seg, length_m=length, foot=foot)
        ks = bom.knee_stop
        knee = replace(
            ks,
            stiffness_nm_per_rad=ks.stiffness_nm_per_rad * (
                1 + self._scalar(delta_row, InputKind.KNEE_STIFFNESS, "knee_stop")),
            damping_nms_per_rad=ks.damping_nms_per_rad * (
                1 + self._scalar(delta_row, InputKind.KNEE_DAMPING, "knee_stop")),
            hyperextension_rad=ks.hyperextension_rad + self._scalar(
                delta_row, InputKind.KNEE_HYPEREXTENSION, "knee_stop"))
        return replace(bom, segments=MappingProxyType(segs), knee_stop=knee)

    def _with_sigma(self, w: PlanarWalker, delta_row: np.ndarray) -> PlanarWalker:
        if not self.sigma:
            return w
        values = {}
        for j, inp in enumerate(self.inputs):
            if inp.kind is not InputKind.PLANAR:
                continue
            name, dv = inp.target, float(delta_row[j])
            if "." in name or name in ("M", "I_H", "g"):
                values[name] = _planar_value(w, name) + dv
            else:
                for leg in LEG_NAMES:
                    values[f"{leg}.{name}"] = float(getattr(w.leg(leg), name)) + dv
        return w.with_values(values)

    def walker(self, delta_row: np.ndarray) -> PlanarWalker:
        """The planar walker of one sample (perturbations ``delta_row`` (d,))."""
        return self.walkers(np.atleast_2d(delta_row))[0]

    def walkers(self, delta: np.ndarray) -> list[PlanarWalker]:
        """The planar walker of each sample of (n, d) perturbations."""
        delta = np.atleast_2d(np.asarray(delta, dtype=float))
        props = self.segment_props(delta)
        out = []
        for i, seg_props in enumerate(props):
            b = self.sampled_bom(delta[i])
            segs = {n: SegmentProps(n, p, (), b.segments[n].length_m) for n, p in seg_props.items()}
            w = planar_walker(b, segs).walker
            out.append(self._with_sigma(w, delta[i]))
        return out

    def total_mass_kg(self, delta: np.ndarray) -> np.ndarray:
        """(n,) robot mass [kg] of each sample."""
        return np.array([sum(p.mass_kg for p in s.values()) for s in self.segment_props(delta)])

    # -- the same sample for Design.rebuilt --------------------------------------------
    def rebuild_args(self, delta_row: np.ndarray) -> tuple[Bom, dict[str, MassProps]]:
        """``(bom, printed_props)`` of one sample for :meth:`pipeline.design.build.Design.
        rebuilt` (without the ``--sigma`` planar perturbations, which act after the BOM).

        Every placement line is split into its pieces (the copies that take the same
        draws), each a placement of its own part ``<part>#<k>`` with the piece's mass; a
        mirrored copy becomes the placement with rotation ``diag(1, 1, -1) R`` of the
        unreflected part, which places the same body.
        """
        delta_row = np.asarray(delta_row, dtype=float)
        base = self.sampled_bom(delta_row)
        bought = dict(base.bought)
        printed_props: dict[str, MassProps] = {}
        filament = {i.target: j for j, i in enumerate(self.inputs) if i.kind is InputKind.FILAMENT}

        def factor(col):
            return 1.0 if col is None else 1.0 + self._fraction(col) * float(delta_row[col])

        serial = 0
        segs = {}
        for seg_name, seg in base.segments.items():
            placements = []
            for i, pl in enumerate(seg.placements):
                poses = pl.poses()
                for pc in self._pieces[(seg_name, i)]:
                    p, r, mirrored = poses[pc.pose]
                    rot = r @ MIRROR_Z if mirrored else r
                    pos = np.array(p, dtype=float)
                    if pc.position is not None:
                        pos = pos + delta_row[pc.position] * self._direction(pl, pc.pose)
                    name = f"{pl.part}#{serial}"
                    serial += 1
                    if pl.part in self.bom.bought:
                        src = self.bom.bought[pl.part]
                        bought[name] = replace(src, name=name,
                                               mass_kg=src.mass_kg * factor(pc.mass))
                    else:
                        pp = self.bom.printed[pl.part]
                        split = self._infill_split(pl.part)
                        if pp.weighed_mass_kg is not None:
                            props = self._fdm[pl.part].props.scaled(factor(pc.mass))
                        else:
                            ff = factor(filament.get(pp.material.name))
                            if split is None:
                                props = self._fdm[pl.part].props.scaled(ff * factor(pc.walls))
                            else:
                                props = (split[0].scaled(ff * factor(pc.walls))
                                         + split[1].scaled(ff * factor(pc.infill)))
                        printed_props[name] = props
                    placements.append(Placement(
                        part=name, part_kind=pl.part_kind, quantity=pc.copies,
                        position_m=tuple(float(x) for x in pos),
                        rotation=tuple(tuple(float(v) for v in row) for row in rot),
                        mirror_z=False, adjustable=None, label=pl.label))
            segs[seg_name] = replace(seg, placements=tuple(placements))
        return (replace(base, bought=MappingProxyType(bought), segments=MappingProxyType(segs)),
                printed_props)

    # -- key ---------------------------------------------------------------------------
    def key_data(self) -> dict:
        """Everything the sampled walkers depend on (for cache keys): the inputs and the
        segment bodies (moments rounded to 12 digits)."""
        def r(x):
            return [float(f"{v:.12g}") for v in np.ravel(x)]
        return {"inputs": [i.to_dict() for i in self.inputs],
                "terms": [[t.segment, float(f"{t.mass:.12g}"), r(t.first), r(t.second),
                           [[c, float(f"{k:.12g}")] for c, k in t.factors],
                           None if t.shift is None else [t.shift[0], r(t.shift[1])]]
                          for t in self._terms],
                "design_bom": {"lengths": {n.value: s.length_m
                                           for n, s in self.bom.segments.items()},
                               "feet": {n.value: None if s.foot is None else
                                        [s.foot.radius_m, s.foot.eps_rad, s.foot.arc_half_rad]
                                        for n, s in self.bom.segments.items()},
                               "knee_stop": [self.bom.knee_stop.stiffness_nm_per_rad,
                                             self.bom.knee_stop.damping_nms_per_rad,
                                             self.bom.knee_stop.hyperextension_rad]},
                "sigma": [list(s) for s in self.sigma]}


def lhs_points(d: int, n: int, seed: int) -> np.ndarray:
    """``n`` points of a Latin hypercube in (0, 1)^d (``scipy.stats.qmc.LatinHypercube``,
    scrambled within its strata, seeded): each column holds one point in each of the ``n``
    strata [k/n, (k+1)/n). d = 0 gives an (n, 0) array."""
    if d == 0:
        return np.zeros((n, 0))
    pts = qmc.LatinHypercube(d, rng=np.random.default_rng(int(seed))).random(n)
    return np.clip(pts, 1e-12, 1.0 - 1e-12)


def tolerance_model(design, tolerances: Tolerances | None,
                    sigma: Sequence[tuple[str, float]] = (), bom: Bom | None = None
                    ) -> ToleranceModel:
    """The :class:`ToleranceModel` of a :class:`pipeline.design.build.Design` (``bom``: the
    design's BOM with other positions, e.g. a tuning candidate; the printed parts are the
    design's)."""
    return ToleranceModel(bom if bom is not None else design.bom,
                          {n: b.fdm for n, b in design.parts.items()}, tolerances, sigma)


def default_tolerances_path(bom_dir: Path | str) -> Path:
    return Path(bom_dir) / TOLERANCES_FILE


__all__ = ["Correlation", "Distribution", "InputKind", "Spread", "TOLERANCES_FILE",
           "ToleranceInput", "ToleranceModel", "Tolerances", "default_tolerances_path",
           "load_tolerances", "parse_sigma", "lhs_points", "tolerance_model",
           "zero_tolerances"]

"""``targets.yaml``: the design targets.

Its ``parameters`` are Table 3-2 (read by :func:`pipeline.model.read_table_row`, the
module docstring of :mod:`pipeline.model` says why the table lives in this file) with
each parameter's ``margin`` from the edge of its stable interval; then the incline the
robot must walk, the maps' incline axis, the fall-load factor, the stress safety factor,
the total-mass target, optionally the least 3D clearances along the gait
(``min_leg_clearance_mm`` between the inner and the outer legs,
``min_foot_ground_clearance_mm`` of the swing foot at mid-swing; :mod:`pipeline.assembly
.clearance`), optionally the least disturbances survived on every required incline
(``min_step_down_mm``, ``min_push_ns``; :mod:`pipeline.stability.disturbance`) and,
optionally, ``in_range_required``: the parameters whose design
value must lie inside their Table 3-2 range (none by default: the ranges are the thesis's
sweep ranges around its nominal, not requirements; :mod:`pipeline.design.ranges` checks
them).
"""

from __future__ import annotations

import math
from types import MappingProxyType

from pipeline.core.validate import YamlMap, top_mapping, unknown_name
from pipeline.core.yamlsrc import YamlSource
from pipeline.design.bom.types import InclineAxis, ParameterTarget, Targets
from pipeline.model import SPECS, TABLE_3_2, TABLE_3_2_KEYS, read_table_row

PARAMETER_KEYS = TABLE_3_2_KEYS + ("margin",)
# the largest spacing of the required inclines [deg]
REQUIRED_STEP_DEG = 0.5
TARGET_KEYS = ("parameters", "margin_fraction_of_range", "walk_incline_deg", "map_incline_deg",
               "fall_load_factor", "stress_safety_factor", "total_mass_kg", "in_range_required",
               "min_walk_probability", "min_leg_clearance_mm", "min_foot_ground_clearance_mm",
               "min_step_down_mm", "min_push_ns")


def _parameters(src: YamlSource, top: YamlMap, frac: float | None
                ) -> tuple[dict[str, ParameterTarget], bool]:
    params: dict[str, ParameterTarget] = {}
    ok = True
    entries = top.entries("parameters", "parameter")
    for name, body in entries.items():
        path = ("parameters", name)
        if name not in SPECS:
            src.problem(path, unknown_name("parameter", name, sorted(SPECS)))
            ok = False
            continue
        m = YamlMap(src, path, body, PARAMETER_KEYS, what="a parameter mapping")
        if not m.ok:
            ok = False
            continue
        row = read_table_row(m, SPECS[name])
        margin = m.number("margin", required=False, nonneg=True)
        if row is None or (margin is None and m.has("margin")):
            ok = False
            continue
        if margin is None:
            margin = (frac or 0.0) * (row.range[1] - row.range[0]) if row.range is not None else 0.0
        params[name] = ParameterTarget(name, SPECS[name].unit, row.nominal, row.range, row.step,
                                       margin)
    if top.ok and top.has("parameters") and isinstance(top.d["parameters"], dict):
        missing = [n for n in TABLE_3_2 if n not in entries]
        if missing:
            src.problem(("parameters",), "missing parameters: " + ", ".join(missing))
            ok = False
    return params, ok


def _in_range_required(src: YamlSource, top: YamlMap, entries: dict
                       ) -> tuple[str, ...] | None:
    """The names of ``in_range_required`` (each a parameter of ``parameters`` with a
    range), ``()`` when absent, None after a problem."""
    present, names = top.get("in_range_required", required=False)
    if not present or names is None:
        return ()
    if not isinstance(names, list):
        top.reject("in_range_required", names, "must be a list of parameter names")
        return None
    ranged = [n for n in entries if n in SPECS and isinstance(entries[n], dict)
              and entries[n].get("range") is not None]
    out, ok = [], True
    for i, name in enumerate(names):
        path = ("in_range_required", i)
        if isinstance(name, str) and name in entries and name not in ranged:
            src.problem(path, f"parameter {name!r} has no range in parameters (it is not "
                        "swept), so it cannot be required to lie inside one", value_line=True)
            ok = False
        elif not isinstance(name, str) or name not in ranged:
            src.problem(path, unknown_name("parameter", name, ranged), value_line=True)
            ok = False
        elif name in out:
            src.problem(path, f"parameter {name!r} is listed twice", value_line=True)
            ok = False
        else:
            out.append(name)
    return tuple(out) if ok else None


def load_targets(src: YamlSource) -> Targets | None:
    """The targets of ``src`` (None after recording the problems in ``src``)."""
    top = top_mapping(src, TARGET_KEYS)
    frac = top.number("margin_fraction_of_range", lo=0.0, hi=0.5)
    params, ok = _parameters(src, top, frac)
    required = _in_range_required(src, top, top.d.get("parameters") if isinstance(
        top.d.get("parameters"), dict) else {})
    walk = top.vector("walk_incline_deg", n=2)
    if walk is not None and not (walk[0] <= 0 and walk[1] < walk[0]):
        top.reject("walk_incline_deg", list(walk),
                   "must be [gentlest, steepest] in degrees with 0 >= gentlest > steepest")
        walk = None
    axis = None
    present, ab = top.get("map_incline_deg")
    if present:
        a = YamlMap(src, ("map_incline_deg",), ab, ("start", "stop", "step"),
                    what="a mapping with start, stop, step (deg)")
        if a.ok:
            st, sp, dt = a.number("start", hi=0.0), a.number("stop", hi=0.0), a.number("step")
            if None not in (st, sp, dt):
                n = (sp - st) / dt if dt != 0 else -1
                if dt == 0 or n < 1 or abs(n - round(n)) > 1e-6 * max(1.0, abs(n)):
                    a.reject("step", dt, f"must go from start {st} to stop {sp} in a whole "
                             "number of steps")
                else:
                    axis = InclineAxis(st, sp, dt)
    if axis is not None and walk is not None:
        lo, hi = min(axis.start_deg, axis.stop_deg), max(axis.start_deg, axis.stop_deg)
        if not (lo <= walk[1] and walk[0] <= hi):
            top.reject("walk_incline_deg", list(walk),
                       f"must lie inside the map axis [{lo}, {hi}] deg")
            walk = None
    fall = top.number("fall_load_factor", positive=True)
    sf = top.number("stress_safety_factor", lo=1.0, hi=100.0)
    total = top.number("total_mass_kg", positive=True)
    # the probability-of-walking gate (optional)
    p_walk = top.number("min_walk_probability", required=False, lo=0.0, hi=1.0, nullable=True)
    if p_walk is None and top.d.get("min_walk_probability") is not None:
        return None
    # the 3D clearance criteria (optional; pipeline.assembly.clearance)
    clear = {}
    for key in ("min_leg_clearance_mm", "min_foot_ground_clearance_mm"):
        clear[key] = top.number(key, required=False, lo=0.0, hi=1000.0, nullable=True)
        if clear[key] is None and top.d.get(key) is not None:
            return None
    # the disturbance criteria (optional; pipeline.stability.disturbance)
    disturb = {}
    for key, hi in (("min_step_down_mm", 1000.0), ("min_push_ns", 1000.0)):
        disturb[key] = top.number(key, required=False, lo=0.0, hi=hi, nullable=True)
        if disturb[key] is None and top.d.get(key) is not None:
            return None
    if not ok or None in (frac, walk, axis, fall, sf, total, required):
        return None
    return Targets(parameters=MappingProxyType(params), walk_incline_deg=walk, map_incline=axis,
                   fall_load_factor=fall, stress_safety_factor=sf, total_mass_kg=total,
                   in_range_required=required, min_walk_probability=p_walk,
                   min_leg_clearance_mm=clear["min_leg_clearance_mm"],
                   min_foot_ground_clearance_mm=clear["min_foot_ground_clearance_mm"],
                   min_step_down_mm=disturb["min_step_down_mm"],
                   min_push_ns=disturb["min_push_ns"])


def required_inclines_deg(targets: Targets) -> tuple[float, ...]:
    """The required inclines [deg], gentlest first: ``walk_incline_deg`` on a grid of at
    most :data:`REQUIRED_STEP_DEG` with both ends (where the assembly's gait poses and
    clearances and the disturbance figures are computed)."""
    lo, hi = sorted(targets.walk_incline_deg, reverse=True)   # gentlest, steepest
    n = max(1, math.ceil(round(abs(hi - lo) / REQUIRED_STEP_DEG, 9)))
    return tuple(float(round(lo + (hi - lo) * i / n, 9)) for i in range(n + 1)) \
        if hi != lo else (float(lo),)


__all__ = ["PARAMETER_KEYS", "REQUIRED_STEP_DEG", "TARGET_KEYS", "load_targets",
           "required_inclines_deg"]

"""Section 2, what changed since the previous report: the report's flat values
(parameters, masses, BOM quantities, stress, margins, criteria) against those of the
previous report's ``report_data.json``."""

from __future__ import annotations

import math
from typing import Mapping

from pipeline.design.build import Design
from pipeline.report.fmt import na, passed_word, stored
from pipeline.report.inputs import NotAvailable, PreviousValues, StoredStress
from pipeline.report.sections.stress import row_label
from pipeline.stability.envelope import CheckReport

GROUP_ORDER = {"check": 0, "margin": 1, "parameter": 2, "stress": 3, "mass": 4, "bom": 5}


def values(design: Design, check: CheckReport, stress: StoredStress | NotAvailable
           ) -> dict[str, dict]:
    """``{"group: key": {"group", "value", "unit"}}`` of the numbers "what changed"
    compares (floats as the generated files carry them)."""
    out: dict[str, dict] = {}

    def put(group, key, value, unit=""):
        out[f"{group}: {key}"] = {"group": group, "value": value, "unit": unit}

    for leg, entries in design.leg_parameters.items():
        for name, e in entries.items():
            put("parameter", f"{leg}.{name}", stored(e.value), e.unit)
    for name, e in design.hip_parameters.items():
        put("parameter", name, stored(e.value), e.unit)
    put("mass", "robot total", stored(design.derivation.total_mass_kg), "kg")
    bom = design.bom
    for name in sorted([*bom.bought, *bom.printed]):
        part = bom.printed.get(name) or bom.bought[name]
        put("mass", f"part {name} (one unit)", stored(design.unit_props[name].mass_kg), "kg")
        put("bom", f"part {name} quantity", part.quantity, "")
    for s in design.segments.values():
        put("mass", f"segment {s.name.value}", stored(s.props.mass_kg), "kg")
    if not isinstance(stress, NotAvailable):
        for r in stress.report.rows:
            if r.unit == "MPa":
                put("stress", row_label(r), r.value, "MPa")
            put("stress", f"{row_label(r)} safety factor", r.safety_factor, "")
    for m in check.margins:
        put("margin", m.parameter, m.margin, m.unit)
    for c in check.criteria:
        put("check", c.name, f"{c.value} ({passed_word(c.passed)})", "")
    return out


def diff_values(old: Mapping[str, dict], new: Mapping[str, dict], rel_tol: float = 1e-9
                ) -> list[dict]:
    """Rows of the "what changed" table: every key whose value moved, appeared or vanished
    (keys of a group the old record lacks entirely are not listed as added)."""
    rows = []
    old_groups = {e.get("group") for e in old.values()}
    for key in sorted(set(old) | set(new)):
        o, n = old.get(key), new.get(key)
        if o is None and n.get("group") not in old_groups:
            continue   # the previous record did not cover this group at all
        ov = None if o is None else o.get("value")
        nv = None if n is None else n.get("value")
        if isinstance(ov, (int, float)) and isinstance(nv, (int, float)) \
                and not isinstance(ov, bool) and not isinstance(nv, bool):
            if math.isclose(ov, nv, rel_tol=rel_tol, abs_tol=1e-15):
                continue
            delta = nv - ov
            pct = None if ov == 0 else 100.0 * delta / abs(ov)
        else:
            if ov == nv:
                continue
            delta = pct = None
        e = n or o
        rows.append({"group": e["group"], "quantity": key.split(": ", 1)[1], "old": ov,
                     "new": nv, "delta": delta, "delta_pct": pct, "unit": e.get("unit", ""),
                     "status": "added" if o is None else ("removed" if n is None else "changed")})
    rows.sort(key=lambda r: (GROUP_ORDER.get(r["group"], 9), r["quantity"]))
    return rows


def section(now: Mapping[str, dict], previous: PreviousValues | NotAvailable) -> dict:
    """The table of changes of ``now`` against ``previous``."""
    if isinstance(previous, NotAvailable):
        return {"available": False, "status": na(previous.reason), "rows": []}
    rows = diff_values(previous.values, now)
    return {"available": True, "source": previous.source, "rows": rows,
            "status": f"{len(rows)} value(s) changed since {previous.source}"}

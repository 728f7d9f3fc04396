"""Section 1, the verdict: the gate's criteria exactly as ``pdw check`` prints them (the
:class:`~pipeline.stability.envelope.CheckReport`), its answers (walking envelope,
stress, probability of walking), the design's walking incline range, and a few figures reported for information
(not criteria)."""

from __future__ import annotations

from typing import Mapping

from pipeline.stability.envelope import CheckReport, Gate


def section(check: CheckReport, targets, params: Mapping, gait: Mapping, maps: Mapping,
            threed: Mapping) -> dict:
    """``params``, ``gait``, ``maps``, ``threed``: the data of sections 4, 5 and 7."""
    lo, hi = sorted(targets.walk_incline_deg)
    info = []
    if threed.get("available"):
        r3 = threed.get("mujoco_range_deg")
        info.append({"what": "3D (MuJoCo) walks" + ("" if threed["fresh"] else " (stale)"),
                     "value": ("nowhere" if r3 is None else f"{r3[0]:g} … {r3[1]:g} deg")
                     + f" ({threed['steps']} steps)",
                     "reference": f"thesis Adams {threed['thesis_range_deg'][0]:g} … "
                                  f"{threed['thesis_range_deg'][1]:g} deg",
                     "detail": "see section 7"})
    info.append({"what": "parameters inside the Table 3-2 ranges",
                 "value": f"{len(params['out_of_range'])} outside", "reference": "0",
                 "detail": ", ".join(params["out_of_range"])})
    tm = params["total_mass"]
    info.append({"what": "robot mass", "value": f"{tm['value']:.4g} kg",
                 "reference": f"target {tm['target']:.4g} kg", "detail": ""})
    return {"envelope": check.verdict(Gate.ENVELOPE).value,
            "stress": check.verdict(Gate.STRESS).value,
            "robust": check.verdict(Gate.ROBUST).value,
            "criteria": [c.to_dict() for c in check.criteria],
            "failed": [c.to_dict() for c in check.failed],
            "info": info,
            "range_deg": gait.get("range_deg"),
            "range_source": "design gait sweep, see section 5" if gait.get("range_deg") else None,
            "range_maps_deg": maps.get("design_range_deg"),
            "range_maps_source": maps.get("design_range_map"),
            "target_deg": [hi, lo]}

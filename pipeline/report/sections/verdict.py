"""Section 1, the verdict: the gate's criteria exactly as ``pdw check`` prints them (the
:class:`~pipeline.stability.envelope.CheckReport`), its answers (walking envelope,
stress, probability of walking), the design's walking incline range, and a few figures reported for information
(not criteria)."""

from __future__ import annotations

from typing import Mapping

from pipeline.report.inputs import Release
from pipeline.stability.envelope import CheckReport, Gate


RELEASE_TEXT = {
    (Release.RELEASED, True): "released: generated/ holds the STL files, "
                              "params.yaml and massprops.json of this design",
    (Release.RELEASED, False): "released WITHOUT the gate (pdw parts --no-check): generated/ "
                               "holds the files of this design, "
                               "but the design was not checked",
    (Release.CANDIDATE, True): "NOT released: the gate failed, so generated/stl/, params.yaml "
                               "and massprops.json are still those of the last passing "
                               "design; the files of this design are in generated/candidate/ "
                               "(print them only deliberately)",
    (Release.CANDIDATE, False): "NOT released: the files of this design are in "
                                "generated/candidate/",
    (Release.NOT_BUILT, True): "not built: the files in generated/ are not those of this "
                               "design (run `make parts`)",
    (Release.NOT_BUILT, False): "not built: the files in generated/ are not those of "
                                "this design (run `make parts`)",
}


def section(check: CheckReport, targets, params: Mapping, gait: Mapping, maps: Mapping,
            threed: Mapping, release: Release = Release.RELEASED, checked: bool = True
            ) -> dict:
    """``params``, ``gait``, ``maps``, ``threed``: the data of sections 4, 5 and 7;
    ``release``, ``checked``: where the design's files are and whether the gate ran."""
    lo, hi = sorted(targets.walk_incline_deg)
    info = []
    if threed.get("available"):
        r3 = threed.get("mujoco_range_deg")
        info.append({"what": "3D (MuJoCo) walks" + ("" if threed["fresh"] else " (stale)"),
                     "value": ("nowhere" if r3 is None else f"{r3[0]:g} … {r3[1]:g} deg")
                     + f" ({threed['steps']} steps)",
                     "reference": f"thesis Adams {threed['thesis_range_deg'][0]:g} … "
                                  f"{threed['thesis_range_deg'][1]:g} deg",
                     "detail": "see section 8"})
    info.append({"what": "parameters inside the Table 3-2 ranges",
                 "value": f"{len(params['out_of_range'])} outside", "reference": "0",
                 "detail": ", ".join(params["out_of_range"])})
    tm = params["total_mass"]
    info.append({"what": "robot mass", "value": f"{tm['value']:.4g} kg",
                 "reference": f"target {tm['target']:.4g} kg", "detail": ""})
    return {"release": {"state": release.value, "checked": checked,
                        "text": RELEASE_TEXT[release, checked]},
            "envelope": check.verdict(Gate.ENVELOPE).value,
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

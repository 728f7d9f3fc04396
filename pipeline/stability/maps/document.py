"""The maps' results and ``generated/maps/maps.json``: :class:`MapResult` (one map, its
JSON entry and back), :func:`maps_document` (the file's content) and
:func:`dumps_maps_json` (its deterministic text)."""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from pipeline.core.cache import jsonable
from pipeline.core.numbers import round_floats
from pipeline.dynamics.outcomes import Outcome
from pipeline.stability.maps.axes import ParameterAxis
from pipeline.stability.maps.classify import CellResult
from pipeline.stability.maps.options import MapOptions

# What each cell label means, written into maps.json.
_LABEL_DOC = {
    Outcome.WALKS: "stable period-one gait, confirmed by a forward walk",
    Outcome.UNSTABLE: "period-one gait with max|lambda| >= 1 (the walk from it survived)",
    Outcome.NO_GAIT: "survived the walk but no period-one gait found",
    Outcome.FALL: "fell (hip too low / contact past the foot arc)",
    Outcome.FLIGHT: "stance foot unloaded",
    Outcome.SLIP: "friction ratio above mu",
    Outcome.SCUFF: "swing foot hit the ground early",
    Outcome.KNEE_BUCKLE: "stance knee left its stop / touchdown with the swing knee unlocked",
    Outcome.TIMEOUT: "no heel strike in time",
    Outcome.NONFINITE: "the integration failed",
}


@dataclass
class MapResult:
    """A computed map: axes, cells (n_param, n_slope), options and its cache key;
    ``cached``: read from a cache; ``seconds``: wall time of its computation."""

    axis: ParameterAxis
    slopes: tuple[float, ...]
    cells: list[list[CellResult]]
    options: MapOptions
    key: str
    cached: bool = False
    seconds: float = 0.0

    @property
    def name(self) -> str:
        return self.axis.name

    def walk_mask(self) -> np.ndarray:
        """(n_param, n_slope) bool: the cell walks."""
        return np.array([[c.walks for c in col] for col in self.cells], dtype=bool)

    def metric(self, name: str) -> np.ndarray:
        """(n_param, n_slope) float array of a cell metric (NaN where absent)."""
        return np.array([[np.nan if getattr(c, name) is None else getattr(c, name)
                          for c in col] for col in self.cells], dtype=float)

    def to_dict(self) -> dict:
        """The map's entry in ``maps.json`` (and in the cache)."""
        a = self.axis
        return {
            "parameter": {"name": a.name, "unit": a.unit, "values": list(a.values),
                          "design": a.design, "nominal": a.nominal, "width": a.width,
                          "target_range": list(a.target_range), "step": a.step},
            "incline": {"slope_rad": list(self.slopes),
                        "incline_deg": [math.degrees(s) for s in self.slopes]},
            "options": jsonable(self.options),
            "cache_key": self.key,
            "labels": [[c.label.value for c in col] for col in self.cells],
            "walks": self.walk_mask().tolist(),
            "max_abs_eigenvalue": [[c.to_dict()["max_abs_eigenvalue"] for c in col]
                                   for col in self.cells],
            "step_length": [[c.to_dict()["step_length"] for c in col] for col in self.cells],
            "speed": [[c.to_dict()["speed"] for c in col] for col in self.cells],
            "walk_steps": [[c.walk_steps for c in col] for col in self.cells],
            "detail": [[c.detail for c in col] for col in self.cells],
        }

    @classmethod
    def from_dict(cls, d: Mapping, options: MapOptions, cached: bool = True) -> "MapResult":
        p = d["parameter"]
        axis = ParameterAxis(p["name"], p["unit"], tuple(p["values"]), p["design"],
                             p["nominal"], p["width"], tuple(p["target_range"]), p["step"])
        cells = []
        for i in range(len(axis.values)):
            col = []
            for j in range(len(d["incline"]["slope_rad"])):
                col.append(CellResult(Outcome(d["labels"][i][j]), d["max_abs_eigenvalue"][i][j],
                                      d["step_length"][i][j], d["speed"][i][j],
                                      int(d["walk_steps"][i][j]), d["detail"][i][j]))
            cells.append(col)
        return cls(axis, tuple(d["incline"]["slope_rad"]), cells, options, d["cache_key"], cached)


def maps_document(results: Mapping[str, MapResult], targets=None) -> dict:
    """Content of ``generated/maps/maps.json``."""
    doc = {
        "labels": {l.value: d for l, d in _LABEL_DOC.items()},
        "units": {"slope_rad": "rad, negative downhill", "incline_deg": "deg",
                  "step_length": "m", "speed": "m/s along the slope",
                  "max_abs_eigenvalue": "largest Floquet multiplier modulus of the stride map"},
        "maps": {n: r.to_dict() for n, r in results.items()},
    }
    if targets is not None:
        doc["walk_incline_deg"] = list(targets.walk_incline_deg)
    return doc


def dumps_maps_json(doc: Mapping) -> str:
    """Deterministic JSON of ``maps_document``: floats to 9 significant digits, sorted keys,
    lists of scalars on one line (one map column per line), trailing newline."""
    text = json.dumps(round_floats(doc), indent=1, sort_keys=True, allow_nan=False)
    flat = re.compile(r"\[\n\s*([^\[\]{}\n]*(?:,\n\s*[^\[\]{}\n]*)*)\n\s*\]")
    text = flat.sub(lambda m: "[" + re.sub(r",\n\s*", ", ", m.group(1)) + "]", text)
    return text + "\n"


__all__ = ["MapResult", "dumps_maps_json", "maps_document"]

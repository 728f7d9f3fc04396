"""A map spec (:class:`pipeline.stability.maps.MapSpec`) of Garcia's simplest walker, whose
stable period-one gait region is known, for testing the map machinery.

Importable by the tests (``tests/`` is on ``sys.path``) and by their worker processes.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from pipeline.dynamics import simplest
from pipeline.dynamics.outcomes import StepResult
from pipeline.dynamics.simplest import GARCIA_LONG, SimplestWalker
from pipeline.stability.maps import Legs


class OffsetSimplest:
    """Garcia's simplest walker on slope ``scale·slope + offset`` [rad] (a StepModel)."""

    def __init__(self, offset: float, scale: float = 1.0):
        self.base = SimplestWalker()
        self.offset = float(offset)
        self.scale = float(scale)
        self.state_names = self.base.state_names
        self.symmetric = True
        self.n_trivial_multipliers = 0
        self.min_step_length = self.base.min_step_length

    def step(self, x0, slope, *, stance="outer", record=False) -> StepResult:
        return self.base.step(x0, self.scale * slope + self.offset, stance=stance,
                              record=record)

    def default_guess(self, slope):
        return self.base.default_guess(self.scale * slope + self.offset)


class SimplestSpec:
    """The simplest walker (dimensionless, slope γ > 0 downhill) with two map parameters,
    ``slope_offset`` [rad] and ``slope_scale`` [-]: it walks on the effective slope
    scale·γ + offset, so a stable gait exists where 0 < scale·γ + offset < ≈0.0151
    (Garcia et al. 1998)."""

    PARAMETERS = {"slope_offset": 0.0, "slope_scale": 1.0}

    kind = "simplest"
    walker = None

    def model(self, assign: Mapping[str, float] | None = None) -> OffsetSimplest:
        assign = dict(assign or {})
        unknown = set(assign) - set(self.PARAMETERS)
        if unknown:
            raise ValueError(f"the simplest walker maps have only {sorted(self.PARAMETERS)}, "
                             f"got {sorted(unknown)}")
        return OffsetSimplest(assign.get("slope_offset", 0.0), assign.get("slope_scale", 1.0))

    def guess(self, slope: float) -> np.ndarray:
        return SimplestWalker().default_guess(slope)

    def thesis_state(self, slope: float) -> np.ndarray:
        return np.array(GARCIA_LONG)

    def design_value(self, name: str, legs: Legs) -> float:
        return self.PARAMETERS[name]

    def assignment(self, name: str, value: float, legs: Legs) -> dict[str, float]:
        return {name: float(value)}

    def leg_values(self, name: str, value: float, legs: Legs) -> list[float]:
        return [float(value)]

    def cache_key(self) -> Any:
        return {"kind": self.kind}

    def version(self) -> dict[str, int]:
        return {"simplest_engine": simplest.ENGINE_VERSION}

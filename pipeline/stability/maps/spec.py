"""Model adapters of the maps: a *spec* builds the step model of a map column and names
its parameters (:class:`MapSpec`); :class:`KneedSpec` is the kneed walker's."""

from __future__ import annotations

from typing import Any, Mapping, Protocol

import numpy as np

from pipeline.core.cache import jsonable
from pipeline.dynamics import kneed
from pipeline.dynamics.kneed import KneedWalker, table_3_1_state
from pipeline.model import LEG_NAMES, PlanarWalker
from pipeline.stability.maps.options import Legs

# The kneed walker's options in the maps (``KneedSpec``; given options override them): the
# stiff engaged-stop phase on the BDF after its first 12 decay times of the stop's fast
# mode on DOPRI5 (the knee's deceleration, which the BDF resolves only in ~190 small
# steps), at rtol 1e-7. The multipliers come from replayed steps
# (gait.local_stride_map), whose finite differences are exact for that discretisation,
# so the tolerance need not be tight for them: the fixed points are within ~3e-7 of
# DOPRI5's at rtol 1e-9 and max |λ| within ~2e-5 (docs/kneed_model.md), and a stride
# costs about a quarter. The decays stay below ln(1/rtol) ≈ 16: beyond, DOPRI5's last
# steps reach its stability limit, where its Jacobian no longer damps the fast mode
# (20 decays: max |λ| off by 5.5e-4 at -3°). rtol 1e-6 (10 decays) is 20 % faster with
# the graze check's labels, but its max |λ| is wrong at some shallow cells (m_B = 0.315,
# -1°: 0.574 against 0.282 from DOPRI5 at rtol 1e-9 and 0.272 at 1e-7; k = 1172.5,
# -1.5°: 0.173 against 0.140) and one label moves from walks to no_gait (L_B = 0.3615,
# -0.7°, where DOPRI5 at rtol 1e-9 walks).
MAP_ENGINE_OPTIONS = {"stiff_bdf": True, "stiff_start_decays": 12.0, "rtol": 1e-7,
                      "atol": 1e-9}
# Parameters of the whole walker (the hip's); every other map parameter is a leg's.
HIP_PARAMETERS = ("M", "I_H", "g")


class MapSpec(Protocol):
    """What the maps need of a model: a picklable description of the walker at the design,
    the step model at a column's parameter values, and the parameters' design values.

    Slopes are in the model's own convention [rad].
    """

    kind: str

    def model(self, assign: Mapping[str, float] | None = None):
        """The step model (a ``pipeline.dynamics.gait.StepModel``) with ``assign``'s
        parameter values (none: the design)."""

    def guess(self, slope: float) -> np.ndarray:
        """A start state for the gait search at ``slope`` (section state)."""

    def thesis_state(self, slope: float) -> np.ndarray:
        """The start state of the thesis method's walk at ``slope`` (section state)."""

    def design_value(self, name: str, legs: Legs) -> float:
        """The design's value of map parameter ``name`` (SI)."""

    def assignment(self, name: str, value: float, legs: Legs) -> dict[str, float]:
        """The parameter values of the column at axis value ``value`` (for ``model``)."""

    def leg_values(self, name: str, value: float, legs: Legs) -> list[float]:
        """The values ``assignment`` gives each leg (or the one value of a hip parameter)."""

    def cache_key(self) -> Any:
        """JSON-able data of everything the model's behaviour depends on but its version."""

    def version(self) -> dict[str, int]:
        """Behaviour versions of the model's engine (part of the maps' cache key)."""


class KneedSpec:
    """The kneed walker (:mod:`pipeline.dynamics.kneed`) at ``walker`` with options.

    ``assign`` maps pass ``pipeline.model`` names (``"m_U"`` both legs, ``"outer.m_U"``).
    Slopes: rad, negative downhill (the kneed model's convention)."""

    kind = "kneed"

    def __init__(self, walker: PlanarWalker, engine: str = "fast",
                 options: Mapping[str, Any] | None = None):
        self.walker = walker
        self.engine = str(getattr(engine, "value", engine))
        self.options = dict(sorted({**MAP_ENGINE_OPTIONS, **(options or {})}.items()))

    def __getstate__(self):
        return {"walker": self.walker, "engine": self.engine, "options": self.options}

    def __setstate__(self, s):
        self.__dict__.update(s)

    def model(self, assign: Mapping[str, float] | None = None) -> KneedWalker:
        w = self.walker.with_values(dict(assign)) if assign else self.walker
        return KneedWalker(w, engine=self.engine, **self.options)

    def guess(self, slope: float) -> np.ndarray:
        """The walker's default guess at ``slope`` (nominal fixed points of its heel-strike
        convention; a bilateral state such as Table 3-1 does not start a unilateral gait)."""
        return np.asarray(self.model().default_guess(slope), dtype=float)

    def thesis_state(self, slope: float) -> np.ndarray:
        """Table 3-1 (the thesis's start for its walk-N-steps classification)."""
        return np.asarray(table_3_1_state(), dtype=float)

    def design_value(self, name: str, legs: Legs) -> float:
        """The design's value of ``name``: the hip's, one leg's, or the mean of both legs."""
        if name in HIP_PARAMETERS:
            return float(getattr(self.walker, name))
        if legs is Legs.BOTH:
            return 0.5 * sum(float(getattr(self.walker.leg(l), name)) for l in LEG_NAMES)
        return float(getattr(self.walker.leg(legs.value), name))

    def assignment(self, name: str, value: float, legs: Legs) -> dict[str, float]:
        """Parameter values of the column at axis value ``value``. ``BOTH`` shifts both legs
        by the same amount (value − mean design value), keeping any leg mismatch."""
        if name in HIP_PARAMETERS:
            return {name: float(value)}
        if legs is Legs.BOTH:
            delta = float(value) - self.design_value(name, legs)
            return {f"{l}.{name}": float(getattr(self.walker.leg(l), name)) + delta
                    for l in LEG_NAMES}
        return {f"{legs.value}.{name}": float(value)}

    def leg_values(self, name: str, value: float, legs: Legs) -> list[float]:
        return list(self.assignment(name, value, legs).values())

    def cache_key(self) -> Any:
        return {"kind": self.kind, "walker": self.walker.to_flat(), "engine": self.engine,
                "options": jsonable(self.options)}

    def version(self) -> dict[str, int]:
        """Behaviour versions the maps depend on (not source digests: an edit that keeps
        behaviour keeps the cache; tests/test_engine_version.py guards the versions)."""
        return {"kneed_engine": kneed.ENGINE_VERSION}


__all__ = ["HIP_PARAMETERS", "KneedSpec", "MAP_ENGINE_OPTIONS", "MapSpec"]

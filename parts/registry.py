"""Registry of the printed-part generators: GENERATORS[name] and a validating build_part.

Every generator is pure: params (frozen dataclass, mm, defaults = the thesis robot's part)
-> manifold3d.Manifold in the part's own frame (mm, z = print direction, bed z = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass
from typing import Any, Callable

import manifold3d as m3d

from pipeline.core.errors import GeometryError

from . import (clamp, clamping_ring, foot, hip_joint_thigh, idler_base, imu_base,
               imu_counterweight, knee_joint_shank, knee_joint_thigh, knee_stop, sole, spacer)
from ._geom import ParameterError
from .regions import Region


@dataclass(frozen=True)
class Generator:
    name: str                                      # e.g. "foot"
    params_type: type                              # frozen dataclass: float (mm), int, bool, Enum
    build: Callable[[Any], m3d.Manifold]           # pure, mm, z = print direction
    regions: Callable[[Any], dict[str, Region]]    # named regions (bom/loads.yaml)
    description: str
    suspect_params: tuple[str, ...] = ()           # named when the built solid is invalid
    validate: Callable[[Any], None] | None = None  # ParameterError for a bad parameter

    def check(self, params: Any) -> None:
        """Raise :class:`ParameterError` (naming the field) when ``params`` cannot be
        built, without building (the generator's own parameter rules)."""
        if self.validate is not None:
            self.validate(params)


def _gen(module, params_type) -> Generator:
    doc = (module.__doc__ or "").strip().splitlines()[0]
    return Generator(module.NAME, params_type, module.build, module.regions, doc,
                     tuple(module.SUSPECTS), module.validate)


GENERATORS: dict[str, Generator] = {g.name: g for g in [
    _gen(foot, foot.FootParams),
    _gen(knee_joint_thigh, knee_joint_thigh.KneeJointThighParams),
    _gen(knee_joint_shank, knee_joint_shank.KneeJointShankParams),
    _gen(hip_joint_thigh, hip_joint_thigh.HipJointThighParams),
    _gen(clamp, clamp.ClampParams),
    _gen(idler_base, idler_base.IdlerBaseParams),
    _gen(imu_base, imu_base.ImuBaseParams),
    _gen(imu_counterweight, imu_counterweight.ImuCounterweightParams),
    _gen(spacer, spacer.SpacerParams),
    _gen(sole, sole.SoleParams),
    _gen(clamping_ring, clamping_ring.ClampingRingParams),
    _gen(knee_stop, knee_stop.KneeStopParams),
]}


__all__ = ["GENERATORS", "Generator", "ParameterError", "build_part", "default_params",
           "generator", "part_regions"]


def generator(name: str) -> Generator:
    """The generator called ``name``; GeometryError listing the known names if unknown."""
    try:
        return GENERATORS[name]
    except KeyError:
        raise GeometryError(f"unknown part generator '{name}' (known: {', '.join(sorted(GENERATORS))})") from None


def default_params(name: str):
    """The thesis-robot defaults of generator ``name``."""
    return generator(name).params_type()


def build_part(name: str, params=None) -> m3d.Manifold:
    """Build part ``name`` (defaults if ``params`` is None) and validate the solid.

    Raises
    ------
    GeometryError
        Bad parameters (names the parameter), or a result that is empty, not manifold
        (status not NoError) or in several disjoint pieces (names the likely parameters).
    """
    g = generator(name)
    if params is None:
        params = g.params_type()
    if not (is_dataclass(params) and isinstance(params, g.params_type)):
        raise GeometryError(f"part '{name}': params must be a {g.params_type.__name__}, "
                            f"got {type(params).__name__}")
    solid = g.build(params)
    suspects = ", ".join(g.suspect_params) or ", ".join(f.name for f in fields(params))
    status = solid.status()
    if status != m3d.Error.NoError:
        raise GeometryError(f"part '{name}': solid is not manifold ({status.name}); "
                            f"check parameters {suspects}")
    if solid.is_empty() or solid.volume() <= 0.0:
        raise GeometryError(f"part '{name}': solid is empty; check parameters {suspects}")
    pieces = solid.decompose()
    if len(pieces) != 1:
        raise GeometryError(f"part '{name}': solid falls apart into {len(pieces)} pieces "
                            f"(a cut separates it); check parameters {suspects}")
    return solid


def part_regions(name: str, params=None) -> dict[str, Region]:
    """Named regions of part ``name`` (defaults if ``params`` is None)."""
    g = generator(name)
    return g.regions(g.params_type() if params is None else params)

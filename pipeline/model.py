"""The neutral planar walker model: the contract between the BOM pipeline and the dynamics.

Everything here is SI (kg, m, s, rad). A planar walker has two planar legs, ``outer``
(the outer pair of physical legs, thighs joined by the CF rod, shanks belt-coupled) and
``inner`` (the rigidly joined inner pair), and a hip. The symbols follow the thesis
(FACTS section 2 and Table 3-2):

Per leg (``PlanarLeg``), in the segment's own frame, sagittal plane:
  m_U   thigh mass [kg]
  I_U   thigh moment of inertia about the thigh CoM, sagittal axis [kg m^2]
  L_U   thigh length, hip axis to knee axis [m]
  l_U   thigh CoM offset from the hip axis along the thigh axis (towards the knee) [m]
  l_UX  thigh CoM offset across the thigh axis, positive forward (walking direction) [m]
  m_B   shank+foot mass [kg]
  I_B   shank+foot moment of inertia about its CoM, sagittal axis [kg m^2]
  L_B   shank length, knee axis to the shank end point on the foot circle [m]
  l_B   shank CoM offset from the knee axis along the shank axis (towards the foot) [m]
  l_BX  shank CoM offset across the shank axis, positive forward [m]
  R     foot circle radius [m]
  eps   foot angle: the shank end lies on the foot circle eps behind its lowest point [rad]
  foot_arc  half-angle of the printed contact arc about the foot axis (through the circle
        centre, parallel to the shank); contact beyond ±foot_arc is a fall [rad];
        0 when constructing means ±eps (the arc ends at the shank end)
  k     knee-stop stiffness [N m/rad]
  d     knee-stop damping [N m s/rad]
  knee_stop  knee angle at which the stop engages (hyperextension designed in) [rad]

Hip (``PlanarWalker``): M hip point mass [kg], I_H hip moment of inertia about the hip
axis [kg m^2], g gravity [m/s^2].

Parameter names as used by ``--set`` and ``generated/params.yaml``: ``outer.m_U`` sets one
leg, ``m_U`` sets both, ``M``, ``I_H`` and ``g`` set the hip and gravity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Iterable, Mapping

LEG_NAMES = ("outer", "inner")


class ParameterError(ValueError):
    """A planar parameter name or value is not acceptable."""


@dataclass(frozen=True)
class ParamSpec:
    """Metadata of one planar parameter: unit, description, thesis nominal, map sweep."""

    name: str
    unit: str
    description: str
    nominal: float
    range: tuple[float, float] | None = None
    step: float | None = None


# Table 3-2 of the thesis (FACTS section 2); knee_stop and l_UX are ours (FACTS section 7).
LEG_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("m_U", "kg", "thigh mass", 0.42, (0.32, 0.52), 0.005),
    ParamSpec("I_U", "kg*m^2", "thigh inertia about its CoM", 0.0028, (0.0015, 0.0078), 0.00025),
    ParamSpec("L_U", "m", "thigh length", 0.2760, (0.226, 0.326), 0.0025),
    ParamSpec("l_U", "m", "thigh CoM offset along axis from hip", 0.12, (0.10, 0.14), 0.001),
    ParamSpec("l_UX", "m", "thigh CoM offset across axis (forward)", 0.0),
    ParamSpec("m_B", "kg", "shank+foot mass", 0.26, (0.1804, 0.3404), 0.004),
    ParamSpec("I_B", "kg*m^2", "shank+foot inertia about its CoM", 0.0032, (0.0012, 0.0052), 0.0001),
    ParamSpec("L_B", "m", "shank length knee to foot-circle point", 0.3240, (0.274, 0.374), 0.0025),
    ParamSpec("l_B", "m", "shank CoM offset along axis from knee", 0.1411, (0.1211, 0.1611), 0.001),
    ParamSpec("l_BX", "m", "shank CoM offset across axis (forward)", 0.0227, (0.0167, 0.0287), 0.0003),
    ParamSpec("R", "m", "foot radius", 0.12),
    ParamSpec("eps", "rad", "foot angle", 0.3662),
    ParamSpec("foot_arc", "rad", "half-angle of the printed foot arc (thesis: assumed eps)", 0.3662),
    ParamSpec("k", "N*m/rad", "knee-stop stiffness", 880.0, (490.0, 1270.0), 19.5),
    ParamSpec("d", "N*m*s/rad", "knee-stop damping", 26.0, (16.0, 36.0), 0.5),
    ParamSpec("knee_stop", "rad", "knee hyperextension at the stop", math.radians(1.0)),
)
HIP_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("M", "kg", "hip mass", 2.839),
    ParamSpec("I_H", "kg*m^2", "hip inertia about the hip axis", 0.0, (0.0, 1.0), 0.05),
    ParamSpec("g", "m/s^2", "gravity", 9.81),
)
SPECS: dict[str, ParamSpec] = {s.name: s for s in LEG_SPECS + HIP_SPECS}

# Table 3-1: initial state (rad, rad/s) of the thesis, right leg = stance.
TABLE_3_1 = {
    "theta_U": (0.1240, -0.8775),
    "theta_K": (0.0198, -0.0037),
    "psi_U": (-0.3141, 1.9556),
    "psi_K": (0.0057, -5.0567),
}


@dataclass(frozen=True)
class PlanarLeg:
    """One planar leg's parameters (see the module docstring for symbols and units)."""

    m_U: float
    I_U: float
    L_U: float
    l_U: float
    m_B: float
    I_B: float
    L_B: float
    l_B: float
    l_BX: float
    R: float
    eps: float
    k: float
    d: float
    knee_stop: float = math.radians(1.0)
    l_UX: float = 0.0
    foot_arc: float = 0.0

    def __post_init__(self) -> None:
        if self.foot_arc == 0.0:   # default: the printed arc ends at the shank end (±ε)
            object.__setattr__(self, "foot_arc", abs(float(self.eps)))
        for name in ("m_U", "L_U", "m_B", "L_B", "R"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"{name} must be a finite positive number, got {v!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v):
                raise ParameterError(f"{f.name} must be finite, got {v!r}")
        for name in ("I_U", "I_B", "k", "d"):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not (abs(self.eps) - 1e-12 <= self.foot_arc < 0.5 * math.pi):
            raise ParameterError(f"foot_arc must lie in [|eps|, pi/2) (the printed arc must "
                                 f"reach the shank end), got {self.foot_arc!r}")

    @property
    def mass_kg(self) -> float:
        return self.m_U + self.m_B


@dataclass(frozen=True)
class PlanarWalker:
    """Both planar legs and the hip. ``outer`` is the thesis's right leg (θ), ``inner`` the left (ψ)."""

    outer: PlanarLeg
    inner: PlanarLeg
    M: float
    I_H: float = 0.0
    g: float = 9.81

    def __post_init__(self) -> None:
        if not (math.isfinite(self.M) and self.M >= 0):
            raise ParameterError(f"M must be finite and >= 0, got {self.M!r}")
        if not (math.isfinite(self.I_H) and self.I_H >= 0):
            raise ParameterError(f"I_H must be finite and >= 0, got {self.I_H!r}")
        if not (math.isfinite(self.g) and self.g > 0):
            raise ParameterError(f"g must be finite and > 0, got {self.g!r}")

    @property
    def total_mass_kg(self) -> float:
        return self.M + self.outer.mass_kg + self.inner.mass_kg

    @property
    def symmetric(self) -> bool:
        return self.outer == self.inner

    def leg(self, name: str) -> PlanarLeg:
        if name not in LEG_NAMES:
            raise ParameterError(f"unknown leg {name!r}; allowed: {', '.join(LEG_NAMES)}")
        return getattr(self, name)

    # -- flat names -------------------------------------------------------------------
    def to_flat(self) -> dict[str, float]:
        """``{"outer.m_U": ..., "inner.m_U": ..., "M": ..., "I_H": ..., "g": ...}``."""
        out: dict[str, float] = {}
        for leg in LEG_NAMES:
            for f in fields(PlanarLeg):
                out[f"{leg}.{f.name}"] = float(getattr(self.leg(leg), f.name))
        out.update(M=float(self.M), I_H=float(self.I_H), g=float(self.g))
        return out

    def with_values(self, values: Mapping[str, float]) -> "PlanarWalker":
        """A copy with parameters replaced; a name without a leg prefix sets both legs."""
        leg_names = {f.name for f in fields(PlanarLeg)}
        legs = {leg: {} for leg in LEG_NAMES}
        hip: dict[str, float] = {}
        for name, value in values.items():
            value = float(value)
            if "." in name:
                leg, _, pname = name.partition(".")
                if leg not in LEG_NAMES or pname not in leg_names:
                    raise ParameterError(_unknown(name))
                legs[leg][pname] = value
            elif name in leg_names:
                for leg in LEG_NAMES:
                    legs[leg][name] = value
            elif name in ("M", "I_H", "g"):
                hip[name] = value
            else:
                raise ParameterError(_unknown(name))
        return replace(
            self,
            outer=replace(self.outer, **legs["outer"]),
            inner=replace(self.inner, **legs["inner"]),
            **hip,
        )

    def with_overrides(self, assignments: Iterable[str]) -> "PlanarWalker":
        """Apply ``NAME=VALUE`` strings (the ``--set`` syntax)."""
        values: dict[str, float] = {}
        for a in assignments:
            name, sep, raw = a.partition("=")
            if not sep:
                raise ParameterError(f"--set expects NAME=VALUE, got {a!r}")
            try:
                values[name.strip()] = float(raw)
            except ValueError:
                raise ParameterError(f"--set {name}: {raw!r} is not a number") from None
        return self.with_values(values)

    # -- generated/params.yaml ---------------------------------------------------------
    @classmethod
    def from_params_dict(cls, data: Mapping) -> "PlanarWalker":
        """Read the structure of ``generated/params.yaml``.

        ``{"legs": {"outer": {"m_U": {"value": ...}, ...}, "inner": {...}},
        "hip": {"M": {"value": ...}, "I_H": {...}}, "g": {"value": ...}}``; a bare number
        is accepted in place of ``{"value": ...}``.
        """

        def val(x):
            return float(x["value"] if isinstance(x, Mapping) else x)

        try:
            legs = {
                leg: PlanarLeg(**{k: val(v) for k, v in data["legs"][leg].items()})
                for leg in LEG_NAMES
            }
            hip = data["hip"]
            g = val(data.get("g", 9.81))
            return cls(outer=legs["outer"], inner=legs["inner"], M=val(hip["M"]),
                       I_H=val(hip.get("I_H", 0.0)), g=g)
        except (KeyError, TypeError) as e:
            raise ParameterError(f"params file is missing or mistypes {e}") from None


def _unknown(name: str) -> str:
    import difflib

    allowed = sorted(param_names())
    hint = difflib.get_close_matches(name, allowed, n=1)
    msg = f"unknown parameter {name!r}"
    if hint:
        msg += f" (did you mean {hint[0]!r}?)"
    return msg + f"; allowed: {', '.join(allowed)}"


def param_names() -> list[str]:
    """Every name ``--set`` accepts."""
    leg = [f.name for f in fields(PlanarLeg)]
    return leg + [f"{l}.{n}" for l in LEG_NAMES for n in leg] + ["M", "I_H", "g"]


def thesis_leg() -> PlanarLeg:
    """Table 3-2 nominal leg (both thesis legs are equal)."""
    return PlanarLeg(**{s.name: s.nominal for s in LEG_SPECS})


def thesis_nominal() -> PlanarWalker:
    """Table 3-2 nominal walker: equal legs, M = 2.839 kg, I_H = 0, g = 9.81."""
    leg = thesis_leg()
    return PlanarWalker(outer=leg, inner=leg, M=SPECS["M"].nominal, I_H=SPECS["I_H"].nominal,
                        g=SPECS["g"].nominal)


__all__ = [
    "HIP_SPECS", "LEG_NAMES", "LEG_SPECS", "ParamSpec", "ParameterError", "PlanarLeg",
    "PlanarWalker", "SPECS", "TABLE_3_1", "param_names", "thesis_leg", "thesis_nominal",
]

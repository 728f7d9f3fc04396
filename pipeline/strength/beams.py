"""Shafts and tubes by beam theory: axial, bending and shear stresses, von Mises,
safety factor. SI throughout (m, N, Pa).

Euler–Bernoulli bending of straight prismatic beams with circular sections:

- axial stress σ_a = N / A;
- bending stress at the extreme fibre σ_b = M c / I (c = outer radius);
- largest transverse shear stress (Jourawski, at the neutral axis), hollow circle of radii
  r_o, r_i:  τ = (4V / 3A)·(r_o² + r_o r_i + r_i²)/(r_o² + r_i²); a solid circle gives
  4V/3A, a thin tube 2V/A;
- combined σ_vm = sqrt(σ² + 3τ²), taking σ = |σ_a| + |σ_b| and the largest τ together: an
  upper bound (bending peaks at the fibre, shear at the neutral axis), i.e. conservative.

Every load, internal force and stress here is proportional to the applied load (σ_vm is
homogeneous of degree one), so a case solved at unit load scales to any load:
:meth:`BeamLoads.scaled`, :meth:`ShaftStress.scaled` (safety factor = strength / (σ_vm,unit · F)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pipeline.core.errors import ValidationError


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValidationError([f"{name} = {value!r} is not allowed (must be > 0)"])


@dataclass(frozen=True)
class CircularSection:
    """A solid (inner_diameter_m = 0) or hollow circular section.

    Attributes
    ----------
    outer_diameter_m, inner_diameter_m : float
        m; 0 <= inner < outer.
    """

    outer_diameter_m: float
    inner_diameter_m: float = 0.0

    def __post_init__(self):
        _positive("outer diameter (m)", self.outer_diameter_m)
        if not (0 <= self.inner_diameter_m < self.outer_diameter_m):
            raise ValidationError([f"inner diameter {self.inner_diameter_m!r} m must be in"
                                   f" [0, outer diameter {self.outer_diameter_m!r} m)"])

    @property
    def area_m2(self) -> float:
        return math.pi / 4 * (self.outer_diameter_m ** 2 - self.inner_diameter_m ** 2)

    @property
    def second_moment_m4(self) -> float:
        """I about a diameter, m⁴: π (D⁴ − d⁴) / 64."""
        return math.pi / 64 * (self.outer_diameter_m ** 4 - self.inner_diameter_m ** 4)

    @property
    def extreme_fibre_m(self) -> float:
        """c = outer radius, m."""
        return self.outer_diameter_m / 2

    @property
    def section_modulus_m3(self) -> float:
        """Z = I / c, m³."""
        return self.second_moment_m4 / self.extreme_fibre_m

    @property
    def shear_factor(self) -> float:
        """k in τ_max = k V / A (4/3 solid, → 2 thin tube)."""
        ro, ri = self.outer_diameter_m / 2, self.inner_diameter_m / 2
        return 4.0 / 3.0 * (ro ** 2 + ro * ri + ri ** 2) / (ro ** 2 + ri ** 2)


def solid_shaft(diameter_m: float) -> CircularSection:
    return CircularSection(diameter_m, 0.0)


def tube(outer_diameter_m: float, inner_diameter_m: float) -> CircularSection:
    return CircularSection(outer_diameter_m, inner_diameter_m)


def axial_stress_pa(force_n: float, section: CircularSection) -> float:
    """σ = N / A, Pa (sign of N kept: tension > 0)."""
    return force_n / section.area_m2


def bending_stress_pa(moment_nm: float, section: CircularSection) -> float:
    """Extreme-fibre bending stress |M| c / I, Pa."""
    return abs(moment_nm) * section.extreme_fibre_m / section.second_moment_m4


def shear_stress_pa(shear_n: float, section: CircularSection) -> float:
    """Largest transverse shear stress k |V| / A at the neutral axis, Pa."""
    return section.shear_factor * abs(shear_n) / section.area_m2


def thin_tube_shear_stress_pa(shear_n: float, section: CircularSection) -> float:
    """Thin-walled approximation 2 |V| / A, Pa."""
    return 2.0 * abs(shear_n) / section.area_m2


def von_mises_pa(normal_pa: float, shear_pa: float) -> float:
    """σ_vm = sqrt(σ² + 3τ²) for one normal and one shear stress component, Pa."""
    return math.hypot(normal_pa, math.sqrt(3.0) * shear_pa)


@dataclass(frozen=True)
class BeamLoads:
    """Largest internal loads of a beam case: bending moment M (N·m), shear force V (N)."""

    max_moment_nm: float
    max_shear_n: float

    def scaled(self, factor: float) -> "BeamLoads":
        """The internal loads with every applied load × ``factor`` (>= 0)."""
        s = _scale(factor)
        return BeamLoads(self.max_moment_nm * s, self.max_shear_n * s)


def _scale(factor: float) -> float:
    s = float(factor)
    if not (math.isfinite(s) and s >= 0):
        raise ValidationError([f"load scale {factor!r} is not allowed (must be finite, >= 0)"])
    return s


def simply_supported_point_load(span_m: float, load_n: float, position_m: float) -> BeamLoads:
    """Point load P at distance a from the left support of a simply supported span L.

    Reactions R_left = P b / L, R_right = P a / L (b = L − a); M_max = P a b / L under the
    load; V_max = max(R_left, R_right).
    """
    _positive("span (m)", span_m)
    if not (0 <= position_m <= span_m):
        raise ValidationError([f"load position {position_m!r} m must lie on the span [0, {span_m!r}] m"])
    a, b = position_m, span_m - position_m
    p = abs(load_n)
    return BeamLoads(p * a * b / span_m, p * max(a, b) / span_m)


def cantilever_end_load(length_m: float, load_n: float) -> BeamLoads:
    """Cantilever of length L with a transverse end load P: M_max = P L at the root, V = P."""
    _positive("length (m)", length_m)
    return BeamLoads(abs(load_n) * length_m, abs(load_n))


def cantilever_tip_deflection_m(length_m: float, load_n: float, youngs_modulus_pa: float,
                                second_moment_m4: float) -> float:
    """Euler–Bernoulli tip deflection P L³ / (3 E I), m."""
    _positive("Young's modulus (Pa)", youngs_modulus_pa)
    _positive("second moment (m^4)", second_moment_m4)
    return abs(load_n) * length_m ** 3 / (3 * youngs_modulus_pa * second_moment_m4)


def simply_supported_centre_deflection_m(span_m: float, load_n: float, youngs_modulus_pa: float,
                                         second_moment_m4: float) -> float:
    """Euler–Bernoulli mid-span deflection P L³ / (48 E I) for a centre point load, m."""
    return abs(load_n) * span_m ** 3 / (48 * youngs_modulus_pa * second_moment_m4)


@dataclass(frozen=True)
class ShaftStress:
    """Stresses of one shaft case, Pa, and the safety factor strength / σ_vm."""

    axial_pa: float
    bending_pa: float
    shear_pa: float
    von_mises_pa: float
    strength_pa: float
    safety_factor: float

    def scaled(self, factor: float) -> "ShaftStress":
        """The stresses with every load × ``factor`` (>= 0); safety factor = strength /
        (σ_vm · factor)."""
        s = _scale(factor)
        vm = self.von_mises_pa * s
        return ShaftStress(self.axial_pa * s, self.bending_pa * s, self.shear_pa * s, vm,
                           self.strength_pa, self.strength_pa / vm if vm > 0 else math.inf)


def shaft_stress(section: CircularSection, strength_pa: float, axial_n: float = 0.0,
                 loads: BeamLoads | None = None) -> ShaftStress:
    """Combined stress of a shaft: σ = |N|/A + M_max c/I, τ = k V_max/A,
    σ_vm = sqrt(σ² + 3τ²) (conservative, see the module docstring), SF = strength / σ_vm."""
    _positive("strength (Pa)", strength_pa)
    sa = abs(axial_stress_pa(axial_n, section))
    sb = bending_stress_pa(loads.max_moment_nm, section) if loads else 0.0
    tau = shear_stress_pa(loads.max_shear_n, section) if loads else 0.0
    vm = von_mises_pa(sa + sb, tau)
    return ShaftStress(sa, sb, tau, vm, strength_pa, strength_pa / vm if vm > 0 else math.inf)

"""Physical plausibility bounds of every number that enters the pipeline, declared once.

A number reaches the pipeline from two places: a value of an input file (``bom/*.yaml``,
whose keys end in their unit: ``mass_g``, ``length_mm``, ``density_kg_m3``) and an argument
of the command line (``--slope-deg``, ``--force``, ``--steps``). Both are checked where
they enter against the bounds below: finite, and inside a range no real walker of this
kind leaves. The ranges are wide (a part of 20 kg, a dimension of 2 m, a density of osmium)
so that they never judge a design, only catch a typo (a mass in mg written as g, a length
in µm written as mm, ``1e300``) before it reaches a generator, the dynamics or an output
file, where it would surface as a traceback, a NaN or a 68-second mesh.

- :data:`UNIT_BOUNDS`: the magnitude bound of each unit suffix of the input files' keys;
  :func:`unit_bound` finds the bound of a key, :func:`check_unit_value` checks a value.
- :data:`CLI_BOUNDS`: the range of each kind of command-line number
  (:class:`Quantity`), used by :func:`pipeline.cli.args` to build argparse types.
- :data:`WEIGHED_TO_MODELLED` is the allowed ratio of a printed part's weighed mass to its
  modelled mass: outside it the scale or the model is wrong, not the print.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Bound:
    """A closed range ``[lo, hi]`` of plausible values, in the unit of the key or argument."""

    lo: float
    hi: float
    unit: str
    why: str = ""

    def contains(self, value: float) -> bool:
        return math.isfinite(value) and self.lo <= value <= self.hi

    def phrase(self) -> str:
        """``"[-2000, 2000] mm"``: the range as a message shows it."""
        unit = f" {self.unit}" if self.unit else ""
        return f"[{self.lo:g}, {self.hi:g}]{unit}"


# Magnitude bounds by the unit suffix of an input file's key (see
# :data:`pipeline.core.validate.UNIT_SUFFIXES`). Signed quantities (positions, angles)
# get the symmetric range; a key's own sign rule (``positive=True``) is checked as well.
UNIT_BOUNDS: dict[str, Bound] = {
    "mm": Bound(-2000.0, 2000.0, "mm", "a walker of this kind is under 2 m in every direction"),
    "m": Bound(-2.0, 2.0, "m", "a walker of this kind is under 2 m in every direction"),
    "cm": Bound(-200.0, 200.0, "cm", "a walker of this kind is under 2 m in every direction"),
    "um": Bound(-2.0e6, 2.0e6, "µm", "a walker of this kind is under 2 m in every direction"),
    "g": Bound(-2.0e4, 2.0e4, "g", "no part of a walker of this kind weighs 20 kg"),
    "mg": Bound(-2.0e7, 2.0e7, "mg", "no part of a walker of this kind weighs 20 kg"),
    "kg": Bound(-100.0, 100.0, "kg", "a walker of this kind weighs a few kilograms"),
    "kg_m3": Bound(-2.3e4, 2.3e4, "kg/m³", "no material is denser than osmium"),
    "g_cm3": Bound(-23.0, 23.0, "g/cm³", "no material is denser than osmium"),
    "mpa": Bound(-1.2e6, 1.2e6, "MPa", "no material is stiffer than diamond"),
    "gpa": Bound(-1.2e3, 1.2e3, "GPa", "no material is stiffer than diamond"),
    "kpa": Bound(-1.2e9, 1.2e9, "kPa", "no material is stiffer than diamond"),
    "pa": Bound(-1.2e12, 1.2e12, "Pa", "no material is stiffer than diamond"),
    "deg": Bound(-360.0, 360.0, "deg", "an angle is within one turn"),
    "rad": Bound(-2.0 * math.pi, 2.0 * math.pi, "rad", "an angle is within one turn"),
    "n": Bound(-1.0e5, 1.0e5, "N", "a load on a walker of this kind is under 100 kN"),
    "nm_per_rad": Bound(-1.0e6, 1.0e6, "N·m/rad", "a joint stiffness under 1 MN·m/rad"),
    "nms_per_rad": Bound(-1.0e5, 1.0e5, "N·m·s/rad", "a joint damping under 100 kN·m·s/rad"),
}

# The weighed mass of a printed part over its modelled mass: a ratio outside this range
# means a wrong unit on the scale, a wrong material or a wrong part, not print variation.
WEIGHED_TO_MODELLED = Bound(0.5, 2.0, "", "weighed mass over modelled mass")


class Quantity(enum.Enum):
    """The kinds of number a command line takes, each with one range in :data:`CLI_BOUNDS`."""

    SLOPE_DEG = "slope_deg"
    SLOPE_RAD = "slope_rad"
    ANGLE_STEP_DEG = "angle_step_deg"
    STATE = "state"
    STEPS = "steps"
    SETTLE_STEPS = "settle_steps"
    SAMPLES = "samples"
    JOBS = "jobs"
    SEED = "seed"
    EVALUATIONS = "evaluations"
    FORCE_N = "force_n"
    DENSITY_KG_M3 = "density_kg_m3"
    YOUNGS_MODULUS_MPA = "youngs_modulus_mpa"
    POISSON = "poisson"
    VOLUME_MM3 = "volume_mm3"
    REFINE_LEVELS = "refine_levels"
    TOLERANCE = "tolerance"
    SIGMA_PCT = "sigma_pct"
    PARAMETER = "parameter"
    SWEEP_POINTS = "sweep_points"
    GRID = "grid"
    PHASE = "phase"
    FLOOR_SIGMA = "floor_sigma"
    BASIN_EXTENT = "basin_extent"


CLI_BOUNDS: dict[Quantity, Bound] = {
    # A passive walker walks down shallow slopes; 30 degrees is far past any gait.
    Quantity.SLOPE_DEG: Bound(-30.0, 30.0, "deg", "an incline within ±30°"),
    Quantity.SLOPE_RAD: Bound(-math.radians(30.0), math.radians(30.0), "rad",
                              "an incline within ±30°"),
    Quantity.ANGLE_STEP_DEG: Bound(1.0e-3, 30.0, "deg", "an incline step of 0.001° to 30°"),
    Quantity.STATE: Bound(-100.0, 100.0, "rad or rad/s", "a state within ±100"),
    Quantity.STEPS: Bound(1, 10_000, "steps", "up to 10,000 steps"),
    Quantity.SETTLE_STEPS: Bound(0, 1_000, "steps", "up to 1,000 settling steps"),
    Quantity.SAMPLES: Bound(1, 1_000_000, "samples", "up to a million samples"),
    Quantity.JOBS: Bound(1, 1024, "processes", "1 to 1024 worker processes"),
    Quantity.SEED: Bound(0, 2**32 - 1, "", "a 32-bit unsigned seed"),
    Quantity.EVALUATIONS: Bound(1, 10_000, "evaluations", "up to 10,000 evaluations"),
    Quantity.FORCE_N: Bound(-1.0e5, 1.0e5, "N", "a load component within ±100 kN"),
    Quantity.DENSITY_KG_M3: Bound(1.0, 2.3e4, "kg/m³", "no material is denser than osmium"),
    Quantity.YOUNGS_MODULUS_MPA: Bound(1.0e-3, 1.2e6, "MPa", "no material is stiffer than diamond"),
    Quantity.POISSON: Bound(0.0, 0.4999, "", "an isotropic solid's ratio in [0, 0.5)"),
    Quantity.VOLUME_MM3: Bound(1.0e-6, 1.0e9, "mm³", "an element under a cubic metre"),
    Quantity.REFINE_LEVELS: Bound(1, 6, "levels", "1 to 6 meshes of halving size"),
    # 0 is a real choice: "always walk all steps" (--confirm-tol), "never converged" (fea)
    Quantity.TOLERANCE: Bound(0.0, 1.0, "", "a relative tolerance in [0, 1]"),
    Quantity.SIGMA_PCT: Bound(0.0, 100.0, "%", "a standard deviation of 0 to 100 %"),
    # a planar parameter (--set, --sigma) in its SI unit: kg, m, kg m², N m/rad, rad, m/s²
    Quantity.PARAMETER: Bound(-1.0e6, 1.0e6, "SI", "a planar parameter within ±1e6 SI units"),
    # the inclines of one continuation sweep: ±30° at 0.05° apart
    Quantity.SWEEP_POINTS: Bound(1, 1201, "inclines", "up to 1201 inclines in one sweep"),
    # a basin slice of N x N walks: 2 to 401 a side (161,601 walks)
    Quantity.GRID: Bound(2, 401, "points", "2 to 401 grid points a side"),
    # the time of a push as a fraction of the step
    Quantity.PHASE: Bound(0.0, 0.999, "", "a fraction of the step in [0, 1)"),
    # a rough floor's standard deviation in the model's length unit (m, or leg lengths)
    Quantity.FLOOR_SIGMA: Bound(0.0, 0.5, "m or leg lengths", "a roughness of 0 to 0.5"),
    # a basin slice's half-width along a section direction (rad, rad/s or m)
    Quantity.BASIN_EXTENT: Bound(1e-9, 100.0, "state units", "a half-width in (0, 100]"),
}

INTEGER_QUANTITIES = frozenset({Quantity.STEPS, Quantity.SETTLE_STEPS, Quantity.SAMPLES,
                                Quantity.JOBS, Quantity.SEED, Quantity.EVALUATIONS,
                                Quantity.REFINE_LEVELS, Quantity.SWEEP_POINTS,
                                Quantity.GRID})


def unit_bound(key: str) -> Bound | None:
    """The bound of an input file's key by its unit suffix (``"length_mm"`` → the mm
    bound); None for a key without a known unit."""
    key = str(key).lower()
    for suffix in sorted(UNIT_BOUNDS, key=len, reverse=True):  # "kg_m3" before "m3"
        if key.endswith("_" + suffix) and len(key) > len(suffix) + 1:
            return UNIT_BOUNDS[suffix]
    return None


def check_unit_value(key: str, value: float) -> str | None:
    """A problem phrase when ``value`` of ``key`` is outside its unit's bound, else None."""
    bound = unit_bound(key)
    if bound is None or bound.contains(value):
        return None
    return f"{value:g} is outside the plausible range {bound.phrase()} ({bound.why})"


def check_quantity(quantity: Quantity, value: float) -> str | None:
    """A problem phrase when a command-line number is non-finite or out of its range."""
    bound = CLI_BOUNDS[quantity]
    if not math.isfinite(value):
        return f"{value!r} is not a finite number"
    if quantity in INTEGER_QUANTITIES and float(value) != int(value):
        return f"{value!r} is not a whole number"
    if not bound.contains(value):
        return f"{value:g} is outside {bound.phrase()} ({bound.why})"
    return None


__all__ = ["Bound", "CLI_BOUNDS", "INTEGER_QUANTITIES", "Quantity", "UNIT_BOUNDS",
           "WEIGHED_TO_MODELLED", "check_quantity", "check_unit_value", "unit_bound"]

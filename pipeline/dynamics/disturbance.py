"""What one step meets besides its slope: the floor heights around it and a push at the hip.

Every walker model's ``step`` takes a :class:`Disturbance` (``disturbance=None`` is the
undisturbed step, bit for bit). The gait layer builds them from a walk's floor profile
(:func:`step_disturbances`) and a push (:mod:`pipeline.dynamics.gait_disturb`).

Floor heights
-------------
Heights are along the slope normal, relative to the floor of the step's stance foot,
positive up [m; leg lengths for the dimensionless simplest walker]:

* ``floor_ahead``: the floor the swing foot lands on (a step *down* of h at this step's
  heel strike is ``floor_ahead = −h``);
* ``floor_behind``: the floor the trailing foot stands on at the step's start (after a
  step down of h at the last heel strike it is ``+h``).

Where the edge between two floors is: at the contact of the foot on the higher floor
(that foot stands at its platform's edge), the convention that disturbs the swing foot
least. So a step down is met as a floor that drops just ahead of the stance foot (the swing
foot is over the lower floor once it has passed the stance foot), and after it the
trailing foot leaves the upper floor from its edge; a step up rises just behind the
landing point, and in the next step the trailing foot must clear it by the time it passes
the stance foot. How each model applies it (the simplest and compass walkers ignore
scuffing near mid-stance, so only the landing height matters for them; the kneed walker's
swing foot must also clear a step up when it passes the stance foot) is in its docstring.

Push
----
``push_impulse`` [N s; the simplest walker: units of hip mass × √(g l)] is a horizontal
impulse on the hip (world horizontal, positive in the walking direction) at
``push_time`` [s; √(l/g)] after the step's start, with the stance foot held: the walker's
velocities jump by the constrained response to it. A push time at or beyond the step's
heel strike is not met in that step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Sequence


class DisturbanceError(ValueError):
    """A disturbance value that no step can meet (not finite, or a negative push time)."""


@dataclass(frozen=True)
class Disturbance:
    """The floor heights around one step and a push at the hip (module docstring)."""

    floor_ahead: float = 0.0
    floor_behind: float = 0.0
    push_impulse: float = 0.0
    push_time: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise DisturbanceError(f"disturbance {f.name} must be a finite number, "
                                       f"got {v!r}")
        if self.push_time < 0:
            raise DisturbanceError(f"disturbance push_time must be >= 0, got {self.push_time!r}")

    @property
    def is_none(self) -> bool:
        """No floor offset and no push: the undisturbed step."""
        return (self.floor_ahead == 0.0 and self.floor_behind == 0.0
                and self.push_impulse == 0.0)

    @property
    def has_push(self) -> bool:
        return self.push_impulse != 0.0


NONE = Disturbance()


def active(d: Disturbance | None) -> Disturbance | None:
    """``d`` unless it disturbs nothing (then None: the undisturbed step's code path)."""
    return None if d is None or d.is_none else d


def step_disturbances(floor_heights: Sequence[float]) -> list[Disturbance]:
    """The floor part of the disturbances of a walk over footstep floors.

    ``floor_heights`` (n + 1,) are the absolute heights [m] of the floors under footsteps
    0 … n along the slope normal (footstep k is the stance foot of step k; footstep 0's
    trailing foot stands on footstep 0's floor). Step k meets ``floor_ahead = z[k+1] −
    z[k]`` and ``floor_behind = z[k−1] − z[k]`` (0 for step 0). Returns n disturbances.
    """
    z = [float(v) for v in floor_heights]
    for i, v in enumerate(z):
        if not math.isfinite(v):
            raise DisturbanceError(f"floor height {i} must be finite, got {v!r}")
    out = []
    for k in range(len(z) - 1):
        behind = z[k - 1] - z[k] if k > 0 else 0.0
        out.append(Disturbance(floor_ahead=z[k + 1] - z[k], floor_behind=behind))
    return out


__all__ = ["Disturbance", "DisturbanceError", "NONE", "active", "step_disturbances"]

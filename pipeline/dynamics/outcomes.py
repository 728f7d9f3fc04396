"""Named outcomes of one simulated step, and the result every walker model returns.

Every model (``simplest``, ``compass``, ``kneed``) implements ``StepModel``: ``step`` maps a
Poincaré-section state (just after heel strike) to the next one, or ends with a failure
outcome. A simulation never hangs and never returns NaN silently: it ends with one of these.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


class Outcome(str, enum.Enum):
    """Every named ending in the walker models, one enum for all of them.

    A step ends with ``STEP`` or one of the failures (:data:`FAILURES`). A gait search
    (:func:`pipeline.dynamics.gait.find_gait`) ends with ``CONVERGED``, ``PERIOD_TWO``,
    ``NO_FIXED_POINT`` or the failure of the step that ended it. A stability-map cell
    (:mod:`pipeline.stability.maps`) is ``WALKS``, ``UNSTABLE``, ``NO_GAIT`` or the failure
    that ended its walk. A disturbed walk (:mod:`pipeline.dynamics.gait_disturb`) is
    ``WALKS`` (survived), ``NO_RETURN`` or the failure that ended it. The values are what
    the JSON outputs hold.
    """

    # how a step ends
    STEP = "step"                # heel strike reached: x_next is valid
    FALL = "fall"                # hip too low, or contact point past the foot arc
    FLIGHT = "flight"            # stance foot unloaded (normal force < 0)
    SLIP = "slip"                # required friction ratio above mu
    SCUFF = "scuff"              # swing foot hit the ground before passing the stance foot
    KNEE_BUCKLE = "knee_buckle"  # stance knee left its stop (flexed)
    TIMEOUT = "timeout"          # no heel strike within the time limit
    NONFINITE = "nonfinite"      # the integration produced inf/NaN
    # how a gait search ends (else: the failure of its step)
    CONVERGED = "converged"              # period-one fixed point found
    PERIOD_TWO = "period_two"            # no period-one gait; a period-two gait found
    NO_FIXED_POINT = "no_fixed_point"    # Newton did not converge (see ``reason``)
    # how a stability-map cell is classified (else: the failure that ended its walk)
    WALKS = "walks"            # stable period-one gait, confirmed by a forward walk
    UNSTABLE = "unstable"      # period-one gait with max |λ| ≥ 1, the walk from it survived
    NO_GAIT = "no_gait"        # the walk survived but no period-one gait was found
    # how a disturbed walk ends (else WALKS, or the failure that ended it)
    NO_RETURN = "no_return"    # no failure in the steps walked, but not back at its gait

    @property
    def failed(self) -> bool:
        """A step failure (the walker fell, flew, slipped, ...)."""
        return self in FAILURES

    @property
    def walks(self) -> bool:
        """A gait was found (``CONVERGED``, ``PERIOD_TWO``) or a map cell walks (``WALKS``)."""
        return self in (Outcome.CONVERGED, Outcome.PERIOD_TWO, Outcome.WALKS)


FAILURES = frozenset({Outcome.FALL, Outcome.FLIGHT, Outcome.SLIP, Outcome.SCUFF,
                      Outcome.KNEE_BUCKLE, Outcome.TIMEOUT, Outcome.NONFINITE})
"""How a step can fail."""

CELL_OUTCOMES = frozenset({Outcome.WALKS, Outcome.UNSTABLE, Outcome.NO_GAIT}) | FAILURES
"""What a stability-map cell can be labelled."""


@dataclass
class Trajectory:
    """Time series of one step. ``t`` (n,), ``q`` (n, nq), ``qd`` (n, nq) in the model's coordinates."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    names: tuple[str, ...]


@dataclass
class StepResult:
    """One step from a section state.

    Attributes
    ----------
    outcome : Outcome
    x_next : (n,) ndarray or None
        Section state after heel strike with the legs relabelled (new stance leg in the
        stance slot); None unless outcome is STEP.
    t_step : float
        Duration of the step [s] (dimensionless for the simplest walker).
    metrics : dict
        ``step_length`` [m], ``min_clearance`` [m], ``peak_knee_torque`` [N m],
        ``friction_ratio`` [-], ``double_stance_time`` [s], and ``detail`` (str) where a
        model has them.
    trajectory : Trajectory or None
        Filled when the step was run with ``record=True``.
    """

    outcome: Outcome
    x_next: np.ndarray | None
    t_step: float
    metrics: dict = field(default_factory=dict)
    trajectory: Trajectory | None = None


class StepModel(Protocol):
    """``slope`` is the incline angle in rad (model's own sign convention documented per
    model). ``stance`` names the leg in the stance slot of ``x0`` (``"outer"`` or
    ``"inner"``); models whose legs are equal ignore it. ``x_next`` has the other leg in the
    stance slot. For unequal legs a period-one gait is a fixed point of two steps
    (outer stance, then inner stance)."""

    state_names: tuple[str, ...]
    symmetric: bool

    def step(self, x0: np.ndarray, slope: float, *, stance: str = "outer",
             record: bool = False) -> StepResult: ...

"""The gait layer, generic over ``StepModel``: Poincaré maps, fixed points, Floquet
multipliers, continuation in slope or a parameter, and forward walks.

Poincaré section: just after heel strike (the model's section state). The *stride map*
``P`` is one step for a model with equal legs (``model.symmetric``), otherwise two steps,
``stance="outer"`` then ``stance="inner"``; a period-one gait is a fixed point x* = P(x*).
Fixed points are found by damped Newton iterations on F(x) = P(x) − x with a
finite-difference Jacobian; the Floquet multipliers are the eigenvalues of the central
finite-difference Jacobian ∂P/∂x at x*. Models whose section state carries a constraint
(e.g. the compass gait's θ_ns + θ_s = −2φ) declare ``n_trivial_multipliers``: that many
eigenvalues are identically 0 and are set aside (the smallest in modulus) before judging
stability; they are still reported as ``trivial_eigenvalues``.

Times and lengths are in the model's units (s and m, or dimensionless for the simplest
walker: ``model.time_unit``).

Modules: the stride map and its Jacobian (:mod:`pipeline.dynamics.gait_map`), Newton with
Broyden updates (:mod:`~pipeline.dynamics.gait_newton`), Floquet multipliers
(:mod:`~pipeline.dynamics.gait_floquet`), gait searches at one slope
(:mod:`~pipeline.dynamics.gait_search`), continuation (:mod:`~pipeline.dynamics
.gait_continuation`) and forward walks (:mod:`~pipeline.dynamics.gait_walk`); their
public names are importable from here.
"""

from pipeline.dynamics.gait_continuation import (Continuation, SlopeRange, continuation,
                                                 continue_in_parameter, continue_in_slope,
                                                 find_slope_range)
from pipeline.dynamics.gait_floquet import floquet, floquet_jacobian
from pipeline.dynamics.gait_map import (REPLAY_RADIUS, REPLAY_REL_STEP,
                                        REPLAY_REL_STEP_CENTRAL, REPLAY_STALL_TOL, LocalMap,
                                        MapResult, can_replay, fd_rel_step, local_stride_map,
                                        map_jacobian, stances, stride_map)
from pipeline.dynamics.gait_newton import (NOISE_STALL_FACTOR, NewtonResult, NewtonStop,
                                           newton_fixed_point)
from pipeline.dynamics.gait_search import (Gait, find_gait, find_period_two, gait_at,
                                           summarize_steps)
from pipeline.dynamics.gait_walk import Walk, walk, walks
from pipeline.dynamics.outcomes import Outcome

__all__ = ["Continuation", "Gait", "LocalMap", "MapResult", "NOISE_STALL_FACTOR",
           "NewtonResult", "NewtonStop", "Outcome", "REPLAY_RADIUS", "REPLAY_REL_STEP",
           "REPLAY_REL_STEP_CENTRAL", "REPLAY_STALL_TOL", "SlopeRange", "Walk", "can_replay",
           "continuation", "continue_in_parameter", "continue_in_slope", "fd_rel_step",
           "find_gait", "find_period_two", "find_slope_range", "floquet", "floquet_jacobian",
           "gait_at", "local_stride_map", "map_jacobian", "newton_fixed_point", "stances",
           "stride_map", "summarize_steps", "walk", "walks"]

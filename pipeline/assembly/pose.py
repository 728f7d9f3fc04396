"""The whole robot at a planar state: every segment's world transform and the ground plane.

World frame (that of the MuJoCo model, :mod:`pipeline.sim3d.mjcf`): X forward (walking
direction, horizontal), Z up, Y the robot's left; **mm**. The ground is the slope plane
through the world origin, its normal ``n = (−sin α, 0, cos α)`` and its downhill tangent
``t = (cos α, 0, sin α)`` for the incline α [rad] (negative downhill, the kneed model's
``slope``).

Planar state (:mod:`pipeline.dynamics.kneed`): q = [xH, yH, θ1U, θ1K, θ2U, θ2K] in the slope
frame [m, rad], slot 1 the stance leg (``stance`` names the planar leg in it, ``"outer"``
or ``"inner"``), thigh angles from the slope normal, knee angles relative (shank angle
φ = θU + θK), positive = distal end forward. The slope frame's point (x, y) is the world
point x t + y n: the planar ground y = 0 is the world ground plane.

Segment frames (:mod:`pipeline.design.bom.types`): origin on the proximal joint axis, x
forward, y distal, z = left = joint axis. A segment at world angle β = θ + α from the
downward vertical (the MJCF's hinge about segment −z, distal end forward for β > 0) has
x → (cos β, 0, sin β), y → (sin β, 0, −cos β), z → (0, 1, 0) in the world: at zero angles
segment x → X, y → −Z, z → Y. Thigh frames sit on the hip, shank frames on the knee
K = H + L_U a(θU) (a(β) = (sin β, −cos β) in the slope frame); the hip segment has no
rotation coordinate in the planar model and stays upright (β = 0, the MJCF's hip pitch 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.design.bom import SegmentName
from pipeline.model import LEG_NAMES, PlanarWalker

M_TO_MM = 1e3
# the segments of each planar leg: (thigh, shank)
LEG_SEGMENTS = {"outer": (SegmentName.OUTER_THIGH, SegmentName.OUTER_SHANK),
                "inner": (SegmentName.INNER_THIGH, SegmentName.INNER_SHANK)}


@dataclass(frozen=True)
class GroundPlane:
    """The slope plane through the world origin: points P [mm] with ``normal · P = 0``;
    ``normal`` (3,) unit, pointing up out of the ground; ``tangent`` (3,) unit, downhill
    walking direction; ``slope_rad`` the incline α (negative downhill)."""

    slope_rad: float

    @property
    def normal(self) -> np.ndarray:
        a = self.slope_rad
        return np.array([-math.sin(a), 0.0, math.cos(a)])

    @property
    def tangent(self) -> np.ndarray:
        a = self.slope_rad
        return np.array([math.cos(a), 0.0, math.sin(a)])

    def height_mm(self, points_mm: np.ndarray) -> np.ndarray:
        """Signed height above the plane [mm] of points (..., 3) [mm]."""
        return np.asarray(points_mm, dtype=float) @ self.normal

    def transform_mm(self) -> np.ndarray:
        """4×4 world transform of the plane's frame (x = tangent, y = lateral Y, z = normal;
        origin the world origin) [mm]."""
        T = np.eye(4)
        T[:3, 0], T[:3, 1], T[:3, 2] = self.tangent, (0.0, 1.0, 0.0), self.normal
        return T


@dataclass(frozen=True, eq=False)
class RobotPose:
    """The robot at one planar state.

    Attributes
    ----------
    slope_rad : float
        Incline α [rad], negative downhill.
    stance : str
        The planar leg in stance (slot 1 of ``q``): ``"outer"`` or ``"inner"``.
    q : ndarray, shape (6,)
        [xH, yH, θ1U, θ1K, θ2U, θ2K] in the slope frame [m, rad].
    transforms_mm : dict SegmentName → ndarray (4, 4)
        T_world_segment: segment frame → world frame, translation in mm.
    ground : GroundPlane
    """

    slope_rad: float
    stance: str
    q: np.ndarray
    transforms_mm: dict
    ground: GroundPlane

    @property
    def swing(self) -> str:
        """The planar leg in swing (slot 2)."""
        return "inner" if self.stance == "outer" else "outer"

    def T(self, segment: SegmentName) -> np.ndarray:
        """T_world_segment (4, 4) [mm] of ``segment``."""
        return self.transforms_mm[segment]


def segment_transform_mm(beta_rad: float, origin_world_mm) -> np.ndarray:
    """T_world_segment (4, 4) of a segment at world angle ``beta_rad`` from the downward
    vertical (distal end forward positive) with its origin at ``origin_world_mm`` (3,)."""
    c, s = math.cos(beta_rad), math.sin(beta_rad)
    T = np.eye(4)
    T[:3, 0] = (c, 0.0, s)
    T[:3, 1] = (s, 0.0, -c)
    T[:3, 2] = (0.0, 1.0, 0.0)
    T[:3, 3] = np.asarray(origin_world_mm, dtype=float)
    return T


def slope_to_world_mm(slope_rad: float, xy_m) -> np.ndarray:
    """The world point [mm] (3,) of the slope-frame point (x, y) [m]."""
    g = GroundPlane(slope_rad)
    x, y = float(xy_m[0]), float(xy_m[1])
    return (x * g.tangent + y * g.normal) * M_TO_MM


def robot_pose(walker: PlanarWalker, slope_rad: float, stance: str, q) -> RobotPose:
    """Every segment's world transform at the planar configuration ``q`` (module docstring).

    Parameters
    ----------
    walker : PlanarWalker
        The legs' thigh lengths L_U [m] place the knees.
    slope_rad : float
        Incline [rad], negative downhill.
    stance : str
        ``"outer"`` or ``"inner"``: the planar leg in slot 1 of ``q``.
    q : array_like, shape (6,)
        [xH, yH, θ1U, θ1K, θ2U, θ2K] [m, rad], slope frame.

    Raises
    ------
    ValueError
        ``stance`` is not a leg name, ``q`` has the wrong shape or is not finite.
    """
    if stance not in LEG_NAMES:
        raise ValueError(f"stance must be one of {LEG_NAMES}, got {stance!r}")
    q = np.asarray(q, dtype=float)
    if q.shape != (6,) or not np.all(np.isfinite(q)) or not math.isfinite(slope_rad):
        raise ValueError(f"q must be 6 finite numbers and the slope finite, got {q!r}, "
                         f"{slope_rad!r}")
    swing = "inner" if stance == "outer" else "outer"
    hip = slope_to_world_mm(slope_rad, q[:2])
    out = {SegmentName.HIP: segment_transform_mm(0.0, hip)}
    for leg, (tu, tk) in ((stance, q[2:4]), (swing, q[4:6])):
        thigh, shank = LEG_SEGMENTS[leg]
        L_U = walker.leg(leg).L_U
        knee_xy = q[:2] + L_U * np.array([math.sin(tu), -math.cos(tu)])
        out[thigh] = segment_transform_mm(tu + slope_rad, hip)
        out[shank] = segment_transform_mm(tu + tk + slope_rad,
                                          slope_to_world_mm(slope_rad, knee_xy))
    return RobotPose(float(slope_rad), stance, q.copy(), out, GroundPlane(float(slope_rad)))


def foot_centre_m(walker: PlanarWalker, leg: str, thigh_rad: float, knee_rad: float
                  ) -> np.ndarray:
    """The foot-circle centre (2,) [m] relative to the hip in the slope frame
    (C = K + (L_B − R cos ε) a(φ) + R sin ε p(φ), :mod:`pipeline.dynamics.kneed_derive`)."""
    lg = walker.leg(leg)
    phi = thigh_rad + knee_rad
    a = np.array([math.sin(phi), -math.cos(phi)])
    p = np.array([math.cos(phi), math.sin(phi)])
    knee = lg.L_U * np.array([math.sin(thigh_rad), -math.cos(thigh_rad)])
    return knee + (lg.L_B - lg.R * math.cos(lg.eps)) * a + lg.R * math.sin(lg.eps) * p


def standing_q(walker: PlanarWalker, stance: str, angles) -> np.ndarray:
    """q (6,) with the given [θ1U, θ1K, θ2U, θ2K] [rad] and the hip placed so that the
    stance foot circle touches the ground at the slope frame's origin (x = 0): the start of
    a step of :meth:`pipeline.dynamics.kneed.KneedWalker.initial_full_state`."""
    angles = np.asarray(angles, dtype=float)
    c = foot_centre_m(walker, stance, angles[0], angles[1])
    R = walker.leg(stance).R
    return np.concatenate([[-c[0], R - c[1]], angles])


__all__ = ["GroundPlane", "LEG_SEGMENTS", "RobotPose", "foot_centre_m", "robot_pose",
           "segment_transform_mm", "slope_to_world_mm", "standing_q"]

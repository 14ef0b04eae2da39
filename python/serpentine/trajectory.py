"""Continuous motion: a plan's set-points traversed without stopping (docs/design.md §15).

The time parametrisation is the C++ core's (``trajectory.hpp``, ``setpoint_stream.hpp``);
this module gives it numpy shapes, and measures what matters for follow-the-leader motion: how
far every joint strays from the path between the arrangements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from .cables import cable_angles, counts_to_mm
from .kinematics import forward_kinematics
from .manipulator import Manipulator

__all__ = [
    "ContinuousMotion",
    "time_parametrise",
    "plan_trajectory",
    "joint_path_deviation",
    "SetpointStream",
]

SetpointStream = _core.SetpointStream


@dataclass(frozen=True, eq=False)
class ContinuousMotion:
    """Set-points of every control period of a continuous motion.

    Attributes
    ----------
    period : float
        s between samples.
    positions : numpy.ndarray, shape (T, A)
        Axis set-points, counts (as floats: round them for the drives); row 0 is the start.
    velocities : numpy.ndarray, shape (T, A)
        Axis velocities, counts/s.
    duration : float
        s until the axes are at rest on the last set-point.
    stops : int
        Periods at rest mid-path (0: the motion never stops before the end).
    """

    period: float
    positions: np.ndarray
    velocities: np.ndarray
    duration: float
    stops: int


def time_parametrise(
    setpoints, max_velocity, max_acceleration, *, period: float = 1e-3, grid: int = 16, margin: float = 0.97
) -> ContinuousMotion:
    """The continuous motion through ``setpoints`` (K, A) counts within every axis' limits.

    ``max_velocity`` (counts/s) and ``max_acceleration`` (counts/s^2) have one entry per axis;
    ``margin`` is the share of every limit the plan uses, ``grid`` the phase-plane points per
    segment. Raises ValueError on bad input (naming it).
    """
    q = np.asarray(setpoints, dtype=float)
    if q.ndim != 2 or q.shape[0] < 1:
        raise ValueError(f"setpoints: expected shape (K, A) with K >= 1, got {q.shape}")
    p, v, duration, stops = _core.time_parametrise(
        q,
        np.asarray(max_velocity, dtype=float),
        np.asarray(max_acceleration, dtype=float),
        float(period),
        int(grid),
        float(margin),
    )
    return ContinuousMotion(float(period), p, v, float(duration), int(stops))


def plan_trajectory(plan, *, period: float = 1e-3, grid: int = 16, margin: float = 0.97) -> ContinuousMotion:
    """The continuous motion through every step of a :class:`serpentine.plan.Plan`, within its
    drive limits."""
    return time_parametrise(
        plan.target,
        plan.limits.max_velocity,
        plan.limits.max_acceleration,
        period=period,
        grid=grid,
        margin=margin,
    )


def joint_path_deviation(m: Manipulator, positions, path, *, chunk: int = 256) -> np.ndarray:
    """How far every joint strays from the follow-the-leader ``path`` (P, 3) mm, for axis
    ``positions`` (T, A) counts: (T, N+1) mm.

    Every sample goes back through the cable inverse to the joint angles and through the
    forward kinematics to the joint points; the distance is to the nearest point of the path
    polyline.
    """
    counts = np.asarray(positions, dtype=float)
    mm = counts_to_mm(m, counts)
    displacements = mm[:, : 3 * m.sections].reshape(-1, m.sections, 3)
    # Three cables hold the two angles of a section: whole counts (half a micrometre) and the
    # interpolation between two arrangements leave them consistent only to ~1e-5 mm, so the
    # inverse matches them to 1e-3 (1 + |dl|) mm (in the least-squares sense).
    angles = cable_angles(m, displacements, tolerance=1e-3)
    joints = forward_kinematics(m, angles, mm[:, -1])
    points = joints.reshape(-1, 3)
    polyline = np.asarray(path, dtype=float)
    start, seg = polyline[:-1], np.diff(polyline, axis=0)
    length2 = np.maximum((seg * seg).sum(axis=1), 1e-300)
    out = np.empty(len(points))
    for i in range(0, len(points), chunk):
        p = points[i : i + chunk, None, :]
        t = np.clip(((p - start) * seg).sum(axis=2) / length2, 0.0, 1.0)
        nearest = start + t[..., None] * seg
        out[i : i + chunk] = np.sqrt(((p - nearest) ** 2).sum(axis=2)).min(axis=1)
    return out.reshape(joints.shape[:2])

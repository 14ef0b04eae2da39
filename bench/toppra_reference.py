"""The time-optimal reference of continuous motion: toppra's parametrisation of a cubic spline
through a plan's set-points under the plan's velocity and acceleration limits. One copy, for
bench/continuous_bench.py (the ratio in the bench table) and tests/test_trajectory.py (the
bound the continuous trajectory must stay within)."""

from __future__ import annotations

import numpy as np


def toppra_duration(q: np.ndarray, v: np.ndarray, a: np.ndarray, gridpoints: int = 2001) -> float | None:
    """Duration, s, of toppra's time-optimal trajectory through the rows of ``q`` (counts) with
    per-axis limits ``v`` (counts/s) and ``a`` (counts/s²), at rest at both ends; None when
    toppra is not installed."""
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError:
        return None
    ta.setup_logging("WARNING")
    path = ta.SplineInterpolator(np.linspace(0, 1, len(q)), q)
    constraints = [
        constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
        constraint.JointAccelerationConstraint(np.vstack([-a, a]).T),
    ]
    grid = np.linspace(0, 1, gridpoints)
    trajectory = algo.TOPPRA(constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    return float(trajectory.compute_trajectory(0, 0).duration)

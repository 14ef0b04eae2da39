"""How the drives actually moved in a demo run: every axis' velocity over time from the positions
the executor gave (TPDO1 position actual values for the CAN executors), and the stops mid-path.

Stop and go, every axis comes to rest at the end of every step; continuously it should not.
A stop is counted as in bench/continuous_bench.py: an axis at rest between two stretches of
motion in the same direction (a reversal explains a rest; a stop mid-path does not). What "at
rest" can mean depends on what the positions are:

- exact profiles (ideal drives), sampled every millisecond: an axis that comes to rest for an
  instant (a trapezoid ends, the next begins) shows at most its acceleration limit times the
  sample period over the interval that holds the instant (0.1 mm/s for the prototype's cables);
- whole counts reported every TPDO (the CAN executors), differenced over two TPDO periods: no
  count of motion in that window (slower than 0.05 mm/s for the cables at a 10 ms SYNC). A
  drive moving slower than that cannot be told from one at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cables import counts_to_mm

__all__ = [
    "AxisMotion",
    "axis_motion",
    "axis_stops",
    "joint_deviation",
    "toppra_duration",
    "SAMPLE_PERIOD_S",
]

#: s between the samples the velocities are taken from (finer than any SYNC period the
#: executors use, so that a rest of one SYNC period between two TPDOs shows).
SAMPLE_PERIOD_S = 0.001


def axis_stops(velocities, threshold) -> np.ndarray:
    """Per axis, the times it comes to rest (|v| <= threshold, a number or one per axis) between
    two stretches of motion in the same direction. ``velocities`` (K, A); returns (A,) int."""
    v = np.asarray(velocities, dtype=float)
    limit = np.broadcast_to(np.asarray(threshold, dtype=float), (v.shape[1],))
    out = np.zeros(v.shape[1], dtype=np.int64)
    for a in range(v.shape[1]):
        moving = np.abs(v[:, a]) > limit[a]
        for e in np.flatnonzero(np.diff(moving.astype(int)) == -1):  # moving -> rest
            later = np.flatnonzero(moving[e + 1 :])
            if later.size and np.sign(v[e, a]) == np.sign(v[e + 1 + later[0], a]):
                out[a] += 1
    return out


@dataclass(frozen=True, eq=False)
class AxisMotion:
    """The drives' motion of a run, sampled every :data:`SAMPLE_PERIOD_S`.

    Attributes
    ----------
    t : numpy.ndarray (K,)
        s since the start of the run: the middle of every sample interval.
    velocity : numpy.ndarray (K, A)
        mm/s of cable length change (cables) or of base displacement (feed) over every sample
        interval, from the positions.
    stops : numpy.ndarray (A,)
        Stops mid-path of every axis (:func:`axis_stops`, under :attr:`threshold` counts/s).
    threshold : numpy.ndarray (A,)
        counts/s under which an axis is at rest (see the module's words).
    period : float
        s between the samples.
    duration : float
        s until every step completed.
    """

    t: np.ndarray
    velocity: np.ndarray
    stops: np.ndarray
    threshold: np.ndarray
    duration: float
    period: float

    @property
    def total_stops(self) -> int:
        return int(self.stops.sum())

    @property
    def axes_stopping(self) -> int:
        """How many axes stop mid-path at least once."""
        return int((self.stops > 0).sum())


def axis_motion(execution, plan, period: float = SAMPLE_PERIOD_S) -> AxisMotion:
    """The velocity of every axis over the run of ``execution`` (an :class:`Execution`), from
    the drives' positions every ``period`` s: the executor's own (the TPDO1 positions of a CAN
    run, linear between two TPDOs; the profiles of ideal drives), differenced over every
    interval. A drive that reports the same position in two TPDOs rests between them. ``plan``
    (a :class:`serpentine.plan.Plan`) gives the arm and the acceleration limits."""
    m = plan.manipulator
    if execution.timeline is not None:  # whole counts every TPDO: two TPDO periods, one count
        gaps = [np.diff(t) for t, _ in execution.timeline if t.size > 1]
        tpdo = float(np.median(np.concatenate(gaps))) if gaps else period
        period = max(period, 2.0 * tpdo)
        threshold = np.full(m.axes, 0.5 / period)
    else:
        threshold = plan.limits.max_acceleration.astype(float) * period
    t = np.arange(0.0, execution.duration + period, period)
    if t.size < 2:
        t = np.array([0.0, period])
    counts = execution.positions_at(t)
    velocity_counts = np.diff(counts, axis=0) / period
    velocity = np.diff(counts_to_mm(m, counts), axis=0) / period
    stops = axis_stops(velocity_counts, threshold)
    return AxisMotion(0.5 * (t[1:] + t[:-1]), velocity, stops, threshold, float(execution.duration), period)


def joint_deviation(execution, m, path, every: float = 0.03) -> float:
    """mm: how far any joint strayed from the follow-the-leader ``path`` (P, 3) over the run, the
    drives' positions every ``every`` s through the cable inverse and the forward kinematics
    (:func:`serpentine.trajectory.joint_path_deviation`)."""
    from ..trajectory import joint_path_deviation

    t = np.arange(0.0, execution.duration + every, every)
    return float(joint_path_deviation(m, execution.positions_at(t), path).max())


def toppra_duration(plan, gridpoints: int = 2001) -> float | None:
    """s: the time-optimal traversal of the plan's set-points within its drive limits by toppra
    (an independent library, cubic spline through the set-points), or None when toppra is not
    installed (it is a test and bench dependency, not a runtime one)."""
    try:
        import toppra as ta
        import toppra.algorithm as algo
        import toppra.constraint as constraint
    except ImportError:
        return None
    ta.setup_logging("WARNING")
    q = plan.target.astype(float)
    v = plan.limits.max_velocity.astype(float)
    a = plan.limits.max_acceleration.astype(float)
    path = ta.SplineInterpolator(np.linspace(0, 1, len(q)), q)
    constraints = [
        constraint.JointVelocityConstraint(np.vstack([-v, v]).T),
        constraint.JointAccelerationConstraint(np.vstack([-a, a]).T),
    ]
    grid = np.linspace(0, 1, gridpoints)
    trajectory = algo.TOPPRA(constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    return float(trajectory.compute_trajectory(0, 0).duration)

"""Continuous motion (trajectory.hpp through serpentine.trajectory): the helix against toppra's
time-optimal parametrisation, the limits on every sample, and the joints' distance from the
follow-the-leader path between the arrangements."""

import numpy as np
import pytest

from serpentine import scenarios
from serpentine.plan import plan_motion
from serpentine.trajectory import SetpointStream, joint_path_deviation, plan_trajectory, time_parametrise


@pytest.fixture(scope="module")
def helix():
    scenario = scenarios.get("helix")
    planner, arrangements = scenario.run()
    plan = plan_motion(scenario.manipulator, arrangements)
    return scenario.manipulator, planner, plan, plan_trajectory(plan)


def toppra_duration(plan) -> float:
    """toppra's time-optimal duration along a cubic spline through the same set-points (the demo's
    and the bench's reference, serpentine.demo.motion)."""
    pytest.importorskip("toppra")
    from serpentine.demo.motion import toppra_duration as reference

    return reference(plan)


def test_helix_is_close_to_toppra_and_never_stops(helix):
    m, planner, plan, motion = helix
    v = plan.limits.max_velocity.astype(float)
    optimum = toppra_duration(plan)
    ratio = motion.duration / optimum
    assert ratio <= 1.1, f"continuous {motion.duration:.2f} s vs toppra {optimum:.2f} s"
    assert motion.duration < plan.duration.sum() / 2.5  # stop-and-go takes 3.2 x the optimum
    assert motion.stops == 0
    # The velocity bound (busiest axis' travel at top speed) is a hard floor.
    assert motion.duration > (np.abs(np.diff(plan.target, axis=0)).sum(axis=0) / v).max()


def test_helix_samples_within_limits_and_through_the_set_points(helix):
    m, planner, plan, motion = helix
    v = plan.limits.max_velocity.astype(float)
    a = plan.limits.max_acceleration.astype(float)
    p, vel, dt = motion.positions, motion.velocities, motion.period
    assert np.all(np.abs(vel) <= v * (1 + 1e-9))
    assert np.all(np.abs(np.diff(p, axis=0)) / dt <= v * (1 + 1e-9))
    assert np.all(np.abs(np.diff(vel, axis=0)) / dt <= a * (1 + 1e-9))
    assert np.all(np.abs(np.diff(p, n=2, axis=0)) / dt**2 <= a * (1 + 1e-6))
    np.testing.assert_array_equal(p[0], plan.target[0])
    np.testing.assert_array_equal(p[-1], plan.target[-1])
    # Every set-point passed in order, within the chord error of one period (A dt^2 / 8 per axis).
    reach = np.linalg.norm(a * dt**2 / 8) + 1e-9
    n = 0
    for k, w in enumerate(plan.target.astype(float)):
        while n + 1 < len(p):
            seg = p[n + 1] - p[n]
            t = np.clip(np.dot(w - p[n], seg) / max(np.dot(seg, seg), 1e-300), 0, 1)
            if np.linalg.norm(p[n] + t * seg - w) <= reach:
                break
            n += 1
        assert n + 1 < len(p), f"set-point {k} not passed"


def test_helix_joints_stay_on_the_path(helix):
    m, planner, plan, motion = helix
    deviation = joint_path_deviation(m, motion.positions[::3], planner.path)
    assert deviation.max() < 0.1  # mm, the bound between arrangements
    assert deviation[:, 0].max() < 1e-6  # the base joint rides the rail


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="max_velocity"):
        time_parametrise(np.zeros((3, 2)), [1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"max_acceleration\[1\] = -1"):
        time_parametrise(np.zeros((3, 2)), [1.0, 1.0], [1.0, -1.0])
    with pytest.raises(ValueError, match="set-point 1 is not finite"):
        time_parametrise([[0.0], [np.nan]], [1.0], [1.0])
    with pytest.raises(ValueError, match="period"):
        SetpointStream(np.ones(2), np.ones(2), np.zeros(2), period=0.0)


def test_stream_from_python_stops_at_the_final_path_and_on_halt():
    s = SetpointStream(np.full(2, 1000.0), np.full(2, 5000.0), np.zeros(2), period=1e-3)
    assert s.push(np.array([100.0, 50.0])) == "ok"
    assert s.push(np.array([100.0, 50.0])) == "waypoint equals the last one"
    assert s.push(np.array([300.0, 150.0])) == "ok"
    for _ in range(2000):
        p, v = s.next()
    np.testing.assert_array_equal(p, [100.0, 50.0])  # the last segment is not final yet
    assert not s.moving and s.pending == 1
    s.end()
    for _ in range(50):
        p, v = s.next()
    s.halt()
    for _ in range(1000):
        p, v = s.next()
    assert s.halted and np.all(v == 0) and 100 < p[0] < 300
    s.resume()
    for _ in range(2000):
        p, v = s.next()
    np.testing.assert_array_equal(p, [300.0, 150.0])
    assert s.idle

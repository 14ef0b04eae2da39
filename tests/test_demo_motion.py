"""The demo's drive motion: every axis' velocity over time from the executor's positions, the
stops mid-path counted from it, and the figure of it in the report."""

import json

import numpy as np
import pytest

from serpentine import demo, plan, scenarios, trajectory
from serpentine.demo.executors import Execution
from serpentine.demo.motion import axis_motion, axis_stops
from serpentine.report_plots import plot_axis_velocities


@pytest.fixture(scope="module")
def helix():
    s = scenarios.get("helix")
    planner, _ = s.run()
    return s.manipulator, plan.plan_motion(s.manipulator, planner.history[:41], motion="stop_and_go")


def stop_and_go_stops(target):
    """Every step ends at rest: an axis moving the same way in two consecutive steps stops between."""
    d = np.sign(np.diff(target, axis=0))
    return ((d[1:] * d[:-1]) > 0).sum(axis=0)


def test_axis_stops_counts_rests_between_motion_the_same_way():
    v = np.array([[0, 5, 0, 5, 0, -5, 0, 0, 3]], dtype=float).T
    assert axis_stops(v, 1.0).tolist() == [1]  # 5 -> 0 -> 5 stops; 5 -> 0 -> -5 is a reversal
    assert axis_stops(np.ones((5, 2)), 1.0).tolist() == [0, 0]


def test_stop_and_go_drives_stop_at_every_step(helix):
    m, p = helix
    motion = axis_motion(demo.ideal_drive_execution(p), p)
    # Every axis stops between two steps that move it the same way, unless a step moves it so
    # little that it never gets faster than "at rest" (then that step is rest).
    every = stop_and_go_stops(p.target)
    fast = p.velocity > 2 * motion.threshold
    d = np.sign(np.diff(p.target, axis=0))
    clear = (((d[1:] * d[:-1]) > 0) & fast[1:-1] & fast[2:]).sum(axis=0)
    assert np.all(motion.stops >= clear) and np.all(motion.stops <= every), (motion.stops, clear, every)
    assert motion.total_stops > 100
    assert motion.velocity.shape == (motion.t.size, m.axes)
    # Velocities within the drives' limits (mm/s), and the feed moves forward only.
    assert np.abs(motion.velocity[:, :-1]).max() <= m.cable_max_velocity * 1.001
    assert motion.velocity[:, -1].min() >= -1e-9


def test_continuous_drives_do_not_stop(helix):
    m, stop = helix
    p = plan.plan_motion(m, (stop.angles, stop.base))  # the same steps, continuous
    motion = axis_motion(demo.ideal_drive_execution(p), p)
    assert motion.total_stops <= 1  # at most the axis whose own set-points nearly turn back
    assert motion.duration == pytest.approx(p.motion_duration, abs=p.stream.period)
    assert motion.duration < stop.motion_duration / 2
    # The same from the trajectory sampled every millisecond.
    t = trajectory.plan_trajectory(p, period=0.001)
    times = np.arange(t.positions.shape[0]) * t.period

    def positions(at):
        return np.column_stack([np.interp(at, times, t.positions[:, a]) for a in range(m.axes)])

    execution = Execution(
        executor="test",
        label="the continuous trajectory",
        description="",
        over_can=False,
        step_start=np.zeros(p.steps),
        step_end=np.full(p.steps, t.duration),
        profile=positions,
    )
    motion = axis_motion(execution, p)
    assert motion.total_stops <= 1  # at most the axis whose own set-points nearly turn back
    assert motion.duration == pytest.approx(t.duration)


def test_the_velocity_figure_is_written(helix, tmp_path):
    m, p = helix
    motion = axis_motion(demo.ideal_drive_execution(p), p)
    out = plot_axis_velocities(
        motion.t, motion.velocity, tmp_path / "v.png", sections=m.sections, stops=motion.stops, note="x"
    )
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 20_000


def test_the_demo_reports_the_motion(tmp_path):
    result = demo.run_demo(tmp_path, executor="ideal-drives", steps=12, progress=False)
    assert (tmp_path / "velocities.png").read_bytes()[:4] == b"\x89PNG"
    summary = json.loads((tmp_path / "summary.json").read_text())
    motion = summary["motion"]
    assert motion["plan"] == "continuous"
    assert motion["executed_s"] == pytest.approx(result.execution.duration)
    assert motion["axis_stops"] == 0  # ideal drives run the continuous plan's set-points
    text = (tmp_path / "summary.md").read_text()
    assert f"axis stops mid-path: {motion['axis_stops']} (" in text
    assert motion["max_joint_deviation_mm"] < 0.1
    assert "![drive velocities over time](velocities.png)" in text
    assert any(line.startswith("motion ") for line in result.lines())

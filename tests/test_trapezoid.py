"""One trapezoid: the drives' profile is motion.hpp's, and Python evaluates it through the binding."""

import numpy as np
import pytest

from serpentine import _core, demo, plan, scenarios


def test_trapezoid_position_is_the_rest_to_rest_profile():
    # d = 10000, v = 1000, a = 2000: ramps of 0.5 s (250 counts each), cruise until 10 s, end at 10.5 s
    assert _core.trapezoid_position(10000, 1000, 2000, 0.5) == pytest.approx(250.0)
    assert _core.trapezoid_position(10000, 1000, 2000, 5.0) == pytest.approx(4750.0)
    assert _core.trapezoid_position(-10000, 1000, 2000, 5.0) == pytest.approx(-4750.0)
    assert _core.trapezoid_position(10000, 1000, 2000, 10.5) == 10000.0
    assert _core.trapezoid_position(10000, 1000, 2000, -1.0) == 0.0
    assert _core.trapezoid_position(500, 0, 2000, 3.0) == 0.0  # a profile that cannot move


def test_trapezoid_position_broadcasts_and_ends_at_the_profile_duration():
    rng = np.random.default_rng(7)
    d = rng.integers(-200_000, 200_000, 50)
    v = rng.integers(1, 40_000, 50)
    a = rng.integers(1, 200_000, 50)
    end = _core.profile_durations(d, v, a)
    t = np.linspace(0.0, 1.0, 101)[:, None] * end  # (101, 50)
    p = _core.trapezoid_position(d, v, a, t)
    assert p.shape == (101, 50)
    np.testing.assert_array_equal(p[0], 0.0)
    np.testing.assert_allclose(p[-1], d)
    assert np.all(np.diff(p, axis=0) * np.sign(d) >= -1e-9)  # monotonic towards the target
    # the middle of a symmetric profile is half the move
    np.testing.assert_allclose(_core.trapezoid_position(d, v, a, end / 2), d / 2, rtol=1e-9, atol=1e-9)


def test_the_demo_ideal_drives_run_the_core_trapezoid():
    s = scenarios.get("helix")
    planner, _ = s.run()
    p = plan.plan_motion(s.manipulator, planner.history[:6])
    start = np.concatenate([[0.0], np.cumsum(p.duration)[:-1]])
    t = start[3] + 0.3 * p.duration[3]
    expected = p.target[2] + _core.trapezoid_position(
        p.target[3] - p.target[2], p.velocity[3], p.acceleration[3], t - start[3]
    )
    np.testing.assert_array_equal(demo.trapezoid_positions(p, [t])[0], expected)


def test_the_runners_following_error_is_the_same_in_batches_of_any_size(tmp_path, monkeypatch):
    """The meter measures TPDO1s in batches: the largest error, its axis and step are those of the
    first largest, whatever the batch size (1: one by one, as the meter used to)."""
    from serpentine import can as scan
    from serpentine.can.following import FollowingErrorMeter

    s = scenarios.get("helix")
    planner, _ = s.run()
    path = tmp_path / "helix.plan"
    p = plan.write_plan(path, s.manipulator, planner.history[:6], motion="stop_and_go")
    found = []
    for batch in (1, 7, 100_000):
        monkeypatch.setattr(FollowingErrorMeter, "BATCH", batch)
        net = scan.SimulatedNetwork.for_plan(p)
        bus = net.host_bus()
        try:
            r = scan.PlanRunner(str(path), bus, clock=net.clock(0), simulated=True).run()
        finally:
            bus.shutdown()
            net.close()
        assert r.completed
        found.append((r.max_following_error, r.following_error_axis, r.following_error_step))
    assert found[0] == found[1] == found[2]
    assert found[0][0] > 0 and found[0][1] >= 0 and found[0][2] >= 1

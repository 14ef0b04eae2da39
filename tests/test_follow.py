"""Planner.follow (docs/design.md §5, mode 3): a leg of length d takes exactly ceil(d / step) equal
steps landing exactly on its target, and what a follow cannot do is refused before it moves."""

import math

import numpy as np
import pytest

import serpentine as sp
from serpentine.planner import MAX_FOLLOW_STEPS, MIN_STEP
from test_planner import assert_invariants


def waypoints(start, rng, count, spacing, turn):
    """``count`` points ``spacing`` mm apart from ``start`` along +Y, the heading turning by up
    to ``turn`` rad (yaw and pitch) at each: a gentle random curve the prototype can follow."""
    heading, at, out = np.array([0.0, 1.0, 0.0]), np.array(start, float), []
    for _ in range(count):
        yaw, pitch = rng.uniform(-turn, turn, 2)
        cz, sz, cx, sx = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        heading = rz @ rx @ heading
        heading /= np.linalg.norm(heading)
        at = at + spacing * heading
        out.append(at)
    return np.array(out)


def step_lengths(start, arrangements):
    tips = np.array([start] + [a.tip for a in arrangements])
    return np.linalg.norm(np.diff(tips, axis=0), axis=1)


@pytest.mark.parametrize("seed", range(40))
def test_legs_at_a_multiple_of_the_step_take_exactly_that_many_steps(prototype, seed):
    # Waypoints 40 mm apart at 5 mm steps: 8 equal steps per leg, none of rounding length (whose
    # direction is noise, once refused as "backward"), the tip exactly on every waypoint.
    p = sp.Planner(prototype)
    start = p.current.tip
    targets = waypoints(start, np.random.default_rng(seed), 20, 40.0, 0.03)
    arrs = p.follow(targets, 5.0)
    assert len(arrs) == 20 * 8
    assert np.allclose(step_lengths(start, arrs), 5.0, rtol=0, atol=1e-9)
    for i, t in enumerate(targets):
        assert np.array_equal(arrs[8 * i + 7].tip, t)
    path = p.path
    assert np.linalg.norm(np.diff(path, axis=0), axis=1).min() > 4.999
    for a in arrs:
        assert_invariants(prototype, p, a)


def test_other_legs_take_ceil_of_their_length_over_the_step(prototype):
    p = sp.Planner(prototype)
    tip = p.current.tip
    targets = tip + np.array([[0, 41.0, 0], [0, 41.3, 0], [0.5, 54.3, 0], [0.5, 54.3, 1e-10]])
    assert p.follow_steps(targets, 5.0) == 9 + 1 + 3
    arrs = p.follow(targets, 5.0)
    lengths = step_lengths(tip, arrs)
    assert len(arrs) == 13
    assert np.allclose(lengths[:9], 41.0 / 9, rtol=0, atol=1e-12)
    assert lengths[9] == pytest.approx(0.3, abs=1e-12)
    assert np.allclose(lengths[10:], math.hypot(13.0, 0.5) / 3, rtol=0, atol=1e-12)
    assert np.array_equal(arrs[8].tip, targets[0]) and np.array_equal(arrs[-1].tip, targets[2])
    assert np.linalg.norm(arrs[-1].tip - targets[3]) < MIN_STEP  # within min_step: reached, no step
    for a in arrs:
        assert_invariants(prototype, p, a)


def test_tiny_and_huge_steps_and_lengths(prototype):
    p = sp.Planner(prototype)
    tip = p.current.tip
    arrs = p.follow(tip + np.array([[0, 0.01, 0], [0, 0.02, 0]]), 1e-3)
    assert len(arrs) == 20 and np.allclose(step_lengths(tip, arrs), 1e-3, rtol=1e-9, atol=0)
    tip = arrs[-1].tip
    arrs = p.follow(tip + np.array([[0, 2 * MIN_STEP, 0], [0, 2.5 * MIN_STEP, 0]]), 5.0)
    assert len(arrs) == 1  # 2 min_step is a step; half a min_step more is not
    for a in arrs:
        assert_invariants(prototype, p, a)
    # A 200 m arm on a 1 km rail: 4 m legs at 0.5 m steps, then one step per leg of a huge step.
    m = sp.Manipulator(sections=4, length=5e4, rail_stroke=1e6)
    p = sp.Planner(m)
    rng = np.random.default_rng(7)
    targets = waypoints(p.current.tip, rng, 10, 4000.0, 0.003)
    assert len(p.follow(targets, 500.0)) == 80
    more = waypoints(p.current.tip, rng, 5, 4000.0, 0.003)
    arrs = p.follow(more, 1e300)
    assert len(arrs) == 5 and all(np.array_equal(a.tip, t) for a, t in zip(arrs, more, strict=True))
    for a in arrs:
        assert_invariants(m, p, a)


def test_a_follow_of_too_many_steps_is_refused_before_it_moves(prototype):
    p = sp.Planner(prototype)
    p.advance(5.0)
    before = (p.current, p.path.copy(), len(p.history))
    targets = p.current.tip + np.array([[0, 50.0, 0], [0, 100.0, 0]])
    with pytest.raises(sp.PlanningError) as err:
        p.follow(targets, 1e-6)
    e = err.value
    assert (e.reason, e.value, e.limit, e.target) == ("too_many_steps", 1e8, MAX_FOLLOW_STEPS, None)
    assert "the targets take 100000000 steps, more than the 1000000 one follow may take" in str(e)
    assert p.current is before[0] and len(p.history) == before[2] and np.array_equal(p.path, before[1])
    report = p.feasibility(targets, 1e-6)
    assert not report and report.target is None and "100000000 steps" in report.reason
    assert len(p.follow(targets, 0.1)) == 1000


def test_a_target_beyond_reach_is_named_before_anything_moves(prototype):
    p = sp.Planner(prototype)  # 1110 mm of arm on a 1500 mm stroke
    targets = np.array([[0, 1200 + 100 * i, 0] for i in range(5)], float)
    targets[3] = [0, 1110 + 1500 + 4200, 0]
    with pytest.raises(sp.PlanningError) as err:
        p.follow(targets, 5.0)
    e = err.value
    assert (e.reason, e.target, e.limit) == ("out_of_reach", 3, 1110.0)
    assert e.value == pytest.approx(4200.0)
    assert str(e).startswith("follow refused: target 3 is 4200.0 mm beyond the reach of the rail and the arm")
    assert "approaching" not in str(e)  # the message names the target already
    assert len(p.history) == 1
    report = p.feasibility(targets, 5.0)
    assert not report and report.target == 3 and "4200.0 mm beyond the reach" in report.reason


def test_progress_is_reported_in_slices(prototype):
    p = sp.Planner(prototype)
    targets = p.current.tip + np.array([[0, 300.0, 0], [20, 700.0, 0]])
    seen = []
    total = p.follow_steps(targets, 0.05)
    arrs = p.follow(targets, 0.05, progress=lambda done, total: seen.append((done, total)))
    assert len(arrs) == total
    assert len(seen) >= 5 and seen[-1] == (total, total)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    q = sp.Planner(prototype)  # the same steps as in one go
    whole = q.follow(targets, 0.05)
    assert np.array_equal(q.path, p.path)
    assert all(np.array_equal(a.joints, b.joints) for a, b in zip(whole, arrs, strict=True))

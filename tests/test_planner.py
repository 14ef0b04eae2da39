import math

import numpy as np
import pytest

import serpentine as sp
from serpentine.baselines import distance_to_path

TOL = 1e-9


def assert_invariants(m, planner, arrangement, target=None):
    a = arrangement
    if target is not None:
        assert np.linalg.norm(a.tip - target) < TOL
    assert np.all(distance_to_path(a.joints, planner.path) < TOL)
    assert np.allclose(np.linalg.norm(np.diff(a.joints, axis=0), axis=1), m.length, rtol=0, atol=TOL)
    assert abs(a.joints[0, 0]) < TOL and abs(a.joints[0, 2] - m.base_height) < TOL
    assert abs(a.joints[0, 1] - a.base) < TOL
    assert sp.check_limits(m, a.angles) is None
    assert np.abs(sp.forward_kinematics(m, a.angles, a.base) - a.joints).max() < TOL


def test_initial_state(prototype):
    p = sp.Planner(prototype)
    a = p.current
    assert len(p.history) == 1 and a.base == 0.0
    assert np.allclose(a.tip, [0, 1110, 0]) and np.all(a.angles == 0)
    assert np.allclose(p.rail_exit, [0, 1110, 0])


def test_advance_along_the_rail(prototype):
    p = sp.Planner(prototype)
    for _ in range(10):
        a = p.advance(5.0)
    assert a.base == pytest.approx(50.0) and np.allclose(a.tip, [0, 1160, 0])
    assert np.allclose(p.rail_exit, a.tip)
    assert len(p.history) == 11


@pytest.mark.parametrize("n", [1, 6, 10, 100])
def test_random_steering_keeps_every_invariant(n):
    m = sp.Manipulator(sections=n, length=1000.0 / n)
    p = sp.Planner(m)
    rng = np.random.default_rng(n)
    for _ in range(300):
        try:
            a = p.steer_relative(*rng.uniform(-0.02, 0.02, 2), 2.0)
        except sp.PlanningError:
            continue
        assert_invariants(m, p, a, target=a.tip)


def test_steer_in_a_direction(prototype):
    p = sp.Planner(prototype)
    a = p.steer([0.0, 1.0, 0.1], 4.0)
    d = np.array([0.0, 1.0, 0.1]) / np.linalg.norm([0.0, 1.0, 0.1])
    assert np.allclose(a.tip, np.array([0, 1110, 0]) + 4.0 * d)
    assert_invariants(prototype, p, a)


def helix(n_points=40):
    phi = np.linspace(0, 2 * math.pi, n_points)
    return np.column_stack([40 * (1 - np.cos(phi)), 1150 + 900 * phi / (2 * math.pi), 40 * np.sin(phi)])


def test_follow_lands_exactly_on_every_target(prototype):
    p = sp.Planner(prototype)
    targets = helix()
    arrs = p.follow(targets, 5.0)
    tips = np.array([a.tip for a in arrs])
    for t in targets:  # every target is exactly one of the tips
        assert np.min(np.linalg.norm(tips - t, axis=1)) == 0.0
    for a in arrs:
        assert_invariants(prototype, p, a)
    steps = np.linalg.norm(np.diff(np.vstack([[0, 1110, 0], tips]), axis=0), axis=1)
    assert steps.max() <= 5.0 + 1e-12
    assert len(p.history) == len(arrs) + 1


def test_refusal_names_step_joint_axis_and_keeps_state(prototype):
    p = sp.Planner(prototype)
    p.advance(10)
    with pytest.raises(sp.PlanningError) as err:
        for _ in range(1000):
            before = (p.current, p.path.copy(), len(p.history))
            p.steer([-1.0, 1.0, 0.0], 5.0)
    e = err.value
    assert isinstance(e, ValueError)
    assert (e.reason, e.joint, e.axis) == ("angle_limit", 6, "yaw")
    assert e.value > math.pi / 6 and e.limit == pytest.approx(math.pi / 6)
    assert f"step {e.step} refused: joint 6 yaw would be" in str(e)
    assert p.current is before[0] and len(p.history) == before[2]
    assert np.array_equal(p.path, before[1])


def test_follow_is_refused_whole(prototype):
    p = sp.Planner(prototype)
    p.advance(5)
    before = (p.current, p.path.copy(), len(p.history))
    bad = np.array([[0, 1200, 0], [150, 1210, 0]])  # a right-angle turn
    with pytest.raises(sp.PlanningError) as err:
        p.follow(bad, 5.0)
    assert err.value.target == 1 and "approaching target 1" in str(err.value)
    assert p.current is before[0] and len(p.history) == before[2]
    assert np.array_equal(p.path, before[1])


def test_rail_exit_limits_the_reach():
    m = sp.Manipulator(sections=3, length=100.0)
    p = sp.Planner(m)
    p.steer([0, 1, 0.01], 1.0)
    exit_point = p.rail_exit.copy()
    with pytest.raises(sp.PlanningError, match="rail exit") as err:
        for _ in range(400):
            p.steer([0, 1, 0.01], 1.0)
    assert err.value.reason == "rail_exit"
    assert p.current.base <= exit_point[1] + 1e-9
    travelled = np.linalg.norm(p.current.tip - exit_point)
    assert 298.0 < travelled <= 300.0 + 1e-9


def test_stroke_is_refused():
    m = sp.Manipulator(sections=2, length=100.0, rail_stroke=30.0)
    p = sp.Planner(m)
    for _ in range(3):
        p.advance(10.0)
    with pytest.raises(sp.PlanningError, match=r"rail stroke \[0, 30.0000\]") as err:
        p.advance(1.0)
    assert err.value.reason == "stroke" and err.value.value == pytest.approx(31.0)


def test_retract_returns_exactly_to_the_start(prototype):
    p = sp.Planner(prototype)
    start = p.current
    p.follow(helix(), 5.0)
    p.aim(p.tip_direction + [0.02, 0, 0])
    p.advance(3.0)
    n = len(p.history) - 1
    passed = p.retract(2)
    assert len(passed) == 2 and passed[-1] is p.current
    passed = p.retract(n - 2)
    assert p.current is start
    angles, base, joints, _ = p._core.current()  # the core's own state, not the cached arrangement
    assert np.array_equal(joints, start.joints) and np.array_equal(angles, start.angles) and base == 0.0
    assert np.allclose(p.path[[0, -1]], [[0, -1110, 0], [0, 1110, 0]])
    assert len(p.path) == 2
    # retracting beyond the start is refused and changes nothing
    with pytest.raises(sp.PlanningError, match="cannot retract 1 steps"):
        p.retract(1)


def test_retract_replays_the_history_backwards(prototype):
    p = sp.Planner(prototype)
    arrs = p.follow(helix(10), 10.0)
    start = p.history[0]
    passed = p.retract(len(arrs))
    assert passed == arrs[-2::-1] + [start]  # the same objects, newest first, ending at the start


def test_the_tip_cannot_move_back(prototype):
    p = sp.Planner(prototype)
    for _ in range(20):
        p.advance(5.0)
    before = (p.current, p.path.copy())
    for direction in ([0, -1, 0], [1, -1, 0], [1, 0, 0]):
        with pytest.raises(sp.PlanningError, match="the tip would move back") as err:
            p.steer(direction, 5.0)
        assert err.value.reason == "backward" and err.value.axis is None
    with pytest.raises(sp.PlanningError, match="retract goes back along the path"):
        p.follow([p.current.tip - [0, 50, 0]], 5.0)
    assert p.current is before[0] and np.array_equal(p.path, before[1])
    a = p.retract(5)[-1]  # going back is retract
    assert np.array_equal(p._core.current()[2], a.joints)


def test_many_aims_grow_their_storage(prototype):
    p = sp.Planner(prototype)
    p.advance(5.0)
    for i in range(5000):
        p.aim([0.05 * (-1) ** i, 1, 0])
    p.retract(5000)
    assert np.array_equal(p._core.current()[2], p.history[1].joints)


def test_aim_moves_only_the_distal_section(prototype):
    p = sp.Planner(prototype)
    for _ in range(40):
        p.steer_relative(0.01, 0.0, 5.0)
    before = p.current
    direction = np.array([0.05, 1.0, 0.0])
    a = p.aim(direction)
    assert np.allclose(a.joints[:-1], before.joints[:-1], atol=1e-12)
    assert np.allclose(p.tip_direction, direction / np.linalg.norm(direction))
    assert_invariants(prototype, p, a)
    for _ in range(20):
        a = p.advance(5.0)
    assert_invariants(prototype, p, a)


def test_feasibility_reports_the_first_offending_target(prototype):
    p = sp.Planner(prototype)
    ok = p.feasibility(helix(), 5.0)
    assert ok and ok.feasible and ok.steps > 100
    assert len(p.history) == 1  # nothing moved
    corner = np.array([[0, 1200, 0], [0, 1300, 0], [200, 1310, 0], [400, 1320, 0]])
    report = p.feasibility(corner, 5.0)
    assert not report and report.target == 2
    assert "joint 6" in report.reason
    assert report.required_radius == pytest.approx(185 / (2 * math.sin(math.pi / 12)))
    assert report.path_radius < report.required_radius


def test_bad_input(prototype):
    p = sp.Planner(prototype)
    with pytest.raises(sp.PlanningError, match="invalid input"):
        p.advance(-1.0)
    with pytest.raises(sp.InputError, match="step: expected a number"):
        p.advance("5")
    with pytest.raises(sp.InputError, match=r"direction: expected shape \(3,\)"):
        p.steer([1, 0], 1.0)
    with pytest.raises(sp.InputError, match="finite"):
        p.follow([[0, 1200, float("nan")]], 1.0)
    with pytest.raises(sp.InputError, match=r"targets: expected shape \(M, 3\)"):
        p.follow(np.zeros((2, 2, 3)), 1.0)
    with pytest.raises(sp.InputError, match="n_steps"):
        p.retract(-1)
    with pytest.raises(sp.InputError, match="Manipulator"):
        sp.Planner("arm")
    assert len(p.history) == 1


def test_storage_grows_beyond_the_initial_reservation(prototype):
    p = sp.Planner(prototype, track_deviation=False)
    for _ in range(5000):
        p.advance(0.05)
    assert len(p.history) == 5001 and p.current.base == pytest.approx(250.0)
    arrs = p.follow([[0, 1360 + 500, 0]], 0.05)
    assert len(arrs) == 10000  # 500 mm in 0.05 mm steps: rounding in the 500 mm adds no step
    assert np.array_equal(arrs[-1].tip, [0, 1860, 0])


def test_deviation_is_tracked(prototype):
    p = sp.Planner(prototype, track_deviation=True)
    arrs = p.follow(helix(), 5.0)
    dev = np.array([a.deviation for a in arrs])
    assert dev.shape == (len(arrs), 6) and np.all(dev >= 0) and dev.max() > 0
    assert np.all(np.isnan(sp.Planner(prototype).advance(1.0).deviation))  # off by default

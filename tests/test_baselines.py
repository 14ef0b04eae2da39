import math

import numpy as np
import pytest

import serpentine as sp
from serpentine import baselines as bl

TURN = math.radians(20)


def arc(m, points=20, step=10.0, turn=TURN):
    """Tip points of a yaw arc leaving the straight tip: ``points`` chords of ``step`` mm turning
    by ``turn`` in all (the heading of chord k is the arc's tangent at its middle)."""
    heading = (np.arange(points) + 0.5) * turn / points
    chords = step * np.column_stack([-np.sin(heading), np.cos(heading), np.zeros(points)])
    return np.array([0.0, m.arm_length, m.base_height]) + np.cumsum(chords, axis=0)


def corner(m, turn, points, step=10.0):
    """Tip points turning abruptly by ``turn`` in yaw at the straight tip, then straight on."""
    direction = np.array([-math.sin(turn), math.cos(turn), 0.0])
    return np.array([0.0, m.arm_length, m.base_height]) + step * np.arange(1, points + 1)[:, None] * direction


@pytest.fixture(scope="module")
def robot():
    return sp.Manipulator.prototype()


@pytest.fixture(scope="module")
def gentle(robot):
    return arc(robot)


@pytest.fixture(scope="module")
def results(robot, gentle):
    return {name: fn(robot, gentle) for name, fn in bl.METHODS.items()}


def link_lengths(joints):
    return np.linalg.norm(np.diff(joints, axis=-2), axis=-1)


# -- distance_to_path ----------------------------------------------------------------------------


def test_distance_to_path_hand_cases():
    path = [[0, 0, 0], [10, 0, 0], [10, 10, 0]]
    points = [
        [5, 0, 0],  # on the first segment
        [5, 3, 4],  # above its middle: 5
        [-3, 4, 0],  # behind the start: to the vertex (0, 0, 0)
        [13, 14, 0],  # beyond the end: to the vertex (10, 10, 0)
        [12, 5, 0],  # beside the second segment
        [7, 2, 0],  # inside the corner, nearer the second segment
        [10, 0, 0],  # the corner itself
    ]
    expected = [0.0, 5.0, 5.0, 5.0, 2.0, 2.0, 0.0]
    assert np.allclose(bl.distance_to_path(points, path), expected, atol=1e-14)


def test_distance_to_path_batches_and_degenerate_paths(rng):
    path = rng.normal(size=(9, 3)) * 50
    points = rng.normal(size=(4, 5, 3)) * 50
    d = bl.distance_to_path(points, path)
    assert d.shape == (4, 5)
    assert bl.distance_to_path(points[1, 2], path).shape == ()
    assert bl.distance_to_path(points[1, 2], path) == pytest.approx(d[1, 2])
    # brute force: dense samples of every segment bound the distance from above, closely
    s = np.linspace(0, 1, 20001)[:, None]
    dense = np.concatenate([a + s * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
    brute = np.linalg.norm(points[..., None, :] - dense, axis=-1).min(axis=-1)
    assert np.all(d <= brute + 1e-12) and np.allclose(d, brute, atol=0.05)
    # a single vertex is a point; a repeated vertex changes nothing
    assert bl.distance_to_path([3, 4, 0], [[0, 0, 0]]) == pytest.approx(5.0)
    assert np.allclose(bl.distance_to_path(points, np.repeat(path, 2, axis=0)), d)


def test_distance_to_path_rejects_bad_input():
    with pytest.raises(sp.InputError, match="path"):
        bl.distance_to_path([0, 0, 0], np.zeros((0, 3)))
    with pytest.raises(sp.InputError, match="points"):
        bl.distance_to_path([0, 0], [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(sp.InputError, match="path"):
        bl.distance_to_path([0, 0, 0], [[0, 0, np.nan], [1, 0, 0]])


def test_baseline_path(robot, gentle):
    path = bl.baseline_path(robot, gentle)
    assert path.shape == (len(gentle) + 2, 3)
    assert np.array_equal(path[0], [0, -robot.arm_length, robot.base_height])
    assert np.array_equal(path[1], [0, robot.arm_length, robot.base_height])
    assert np.array_equal(path[2:], gentle)
    with pytest.raises(sp.InputError, match="tip_points"):
        bl.baseline_path(robot, [1.0, 2.0, 3.0])


# -- every baseline ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(bl.METHODS))
def test_shapes_metrics_and_immutability(name, results, robot, gentle):
    r = results[name]
    t, n = len(gentle), robot.sections
    assert r.method == name and r.steps == t
    assert r.joints.shape == (t, n + 1, 3) and r.angles.shape == (t, n, 2)
    for field in ("base", "tip_error", "max_deviation", "base_off_rail", "seconds", "iterations"):
        assert getattr(r, field).shape == (t,), field
    assert r.converged.shape == (t,) and r.converged.dtype == bool
    assert np.array_equal(r.base, r.joints[:, 0, 1])
    assert np.allclose(r.tip_error, np.linalg.norm(r.joints[:, -1] - gentle, axis=1))
    assert np.allclose(r.base_off_rail, np.hypot(r.joints[:, 0, 0], r.joints[:, 0, 2] - robot.base_height))
    for t_ in (0, 7, t - 1):
        assert r.max_deviation[t_] == pytest.approx(
            bl.distance_to_path(r.joints[t_], r.path[: t_ + 3]).max(), abs=1e-12
        )
    assert np.all(r.seconds > 0)
    assert r.limit_violations == sum(sp.check_limits(robot, q) is not None for q in r.angles)
    # the angles describe the same arm, relative to wherever its base joint is
    refk = sp.forward_kinematics(robot, r.angles, r.base)
    assert np.abs((refk - refk[:, :1]) - (r.joints - r.joints[:, :1])).max() < 1e-9
    with pytest.raises(ValueError, match="read-only"):
        r.joints[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        r.method = "other"
    assert set(r.summary()) == {
        "method",
        "steps",
        "tip_error_max",
        "max_deviation",
        "base_off_rail_max",
        "mean_seconds_per_step",
        "limit_violations",
        "converged_steps",
    }


@pytest.mark.parametrize("fn", list(bl.METHODS.values()))
def test_rejects_bad_tip_points(fn, robot):
    with pytest.raises(sp.InputError, match="tip_points"):
        fn(robot, np.zeros((0, 3)))
    with pytest.raises(sp.InputError, match="tip_points"):
        fn(robot, np.zeros((4, 2)))


# -- FABRIK ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["fabrik_forward_pass", "fabrik"])
def test_fabrik_keeps_link_lengths(name, results, robot):
    assert np.abs(link_lengths(results[name].joints) - robot.length).max() < 1e-9


def test_forward_pass_puts_the_tip_on_target_and_drags_the_base(results, robot, gentle):
    r = results["fabrik_forward_pass"]
    assert r.tip_error.max() < 1e-12
    assert np.all(r.converged) and np.all(r.iterations == 1)
    assert r.max_deviation.max() > 5.0  # the paper's point: far from the path on a bend
    # A 30 deg turn, the tip then running 600 mm straight: the base is pulled off the rail.
    turn = bl.fabrik_forward_pass(robot, corner(robot, math.radians(30), 60))
    assert turn.tip_error.max() < 1e-12
    assert np.abs(link_lengths(turn.joints) - robot.length).max() < 1e-9
    assert turn.base_off_rail.max() > 1.0
    assert np.all(np.diff(turn.base_off_rail[10:]) > 0)  # and keeps leaving it


def test_full_fabrik_keeps_the_base_on_the_rail(results, robot, gentle):
    r = results["fabrik"]
    assert r.base_off_rail.max() < 1e-9
    assert r.tip_error.max() < 1e-6
    assert np.all(r.converged) and r.tip_error.max() < r.settings["tol"]
    assert np.all((r.base >= 0) & (r.base <= robot.rail_stroke))
    assert np.all(np.diff(r.base) > 0)  # the base slides forward along the rail
    # base on the rail: the angles and the feed reproduce the joints exactly
    assert np.abs(sp.forward_kinematics(robot, r.angles, r.base) - r.joints).max() < 1e-9
    # the same dragging as the single pass: the deviation from the path stays
    assert r.max_deviation.max() > 5.0


def test_full_fabrik_reports_an_unconverged_step(robot, gentle):
    r = bl.fabrik(robot, gentle, tol=1e-300, max_iterations=1)
    assert not r.converged.all()
    assert np.array_equal(r.converged, r.tip_error < 1e-300) and np.all(r.iterations == 1)
    assert r.base_off_rail.max() < 1e-9  # still ends on a base-to-tip pass
    with pytest.raises(sp.InputError, match="tol"):
        bl.fabrik(robot, gentle, tol=0.0)


# -- numerical FTL --------------------------------------------------------------------------------


def test_numerical_ftl_reaches_the_target_and_stays_on_the_path(results, robot):
    r = results["numerical_ftl"]
    assert np.all(r.converged)
    # SLSQP stops only with the constraint violation (sum of abs components) below ftol
    assert r.tip_error.max() <= r.settings["ftol"]
    # On a gentle curve every joint can sit on the path; SLSQP finds that to its tolerance.
    assert r.max_deviation.max() < 1e-3
    assert r.base_off_rail.max() == 0.0
    assert r.limit_violations == 0
    assert np.all((r.base >= 0) & (r.base <= robot.rail_stroke))
    assert np.abs(sp.forward_kinematics(robot, r.angles, r.base) - r.joints).max() < 1e-12


def test_numerical_ftl_respects_the_limits_on_a_sharp_corner(robot):
    # 45 deg at once is more than one joint may bend: the joints must leave the path somewhere.
    points = corner(robot, math.radians(45), 30)
    r = bl.numerical_ftl(robot, points)
    f = bl.fabrik(robot, points)
    assert np.all(r.converged) and r.tip_error.max() <= r.settings["ftol"]
    assert r.limit_violations == 0
    assert np.abs(r.angles).max() <= robot.angle_limits.max() + 1e-12
    assert 1.0 < r.max_deviation.max() < f.max_deviation.max()


def test_numerical_ftl_respects_a_total_bend_limit():
    m = sp.Manipulator(total_bend_limit=math.radians(20))
    r = bl.numerical_ftl(m, corner(m, math.radians(25), 8))
    assert np.all(r.converged) and r.limit_violations == 0
    assert sp.bend_angles(m, r.angles).max() <= math.radians(20) + 1e-9


def test_path_objective_gradient(robot, rng):
    n = robot.sections
    path = bl.baseline_path(robot, arc(robot, 30, 10.0, math.radians(40)))
    for _ in range(3):
        x = np.append(rng.uniform(-0.4, 0.4, 2 * n), rng.uniform(0, 100))
        value, grad = bl._slsqp._path_objective(x, robot, path)
        joints = sp.forward_kinematics(robot, x[:-1].reshape(n, 2), x[-1])
        assert value == pytest.approx((bl.distance_to_path(joints, path) ** 2).sum())
        h = 1e-6

        def f(y):
            return bl._slsqp._path_objective(y, robot, path)[0]

        numeric = np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(2 * n + 1)])
        assert np.allclose(grad, numeric, rtol=1e-5, atol=1e-4 * np.abs(numeric).max())


# -- compare --------------------------------------------------------------------------------------


def test_compare_table(robot, gentle):
    rows = bl.compare(robot, gentle[:5], options={"fabrik": {"tol": 1e-6}})
    assert [row["method"] for row in rows] == list(bl.METHODS)
    fabrik_row = rows[1]
    assert fabrik_row["steps"] == 5 and fabrik_row["tip_error_max"] < 1e-6
    assert rows[0]["base_off_rail_max"] >= 0 and rows[2]["mean_seconds_per_step"] > 0

    def mine(m, tip_points):
        return bl.fabrik(m, tip_points, max_iterations=10)

    rows = bl.compare(robot, gentle[:3], methods=["fabrik_forward_pass", mine])
    assert [row["method"] for row in rows] == ["fabrik_forward_pass", "mine"]
    with pytest.raises(sp.InputError, match="methods"):
        bl.compare(robot, gentle[:3], methods=["ccd"])
    with pytest.raises(sp.InputError, match="options"):
        bl.compare(robot, gentle[:3], methods=["fabrik"], options={"fabrk": {}})

"""Motion plans: targets, synchronised profiles, software limits, and the plan file read and
written by Python and C++ alike.

Run as a script to regenerate the C++ fixture of format version 2 (continuous):
``python tests/test_plan.py --regenerate``. The version 1 fixture (stop and go) is what version 1
writers wrote; it stays as it was committed.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import serpentine as sp
from conftest import random_angles
from serpentine import _core
from serpentine import plan as P

FIXTURE = Path(__file__).resolve().parents[1] / "cpp" / "tests" / "data" / "plan_v2.txt"
FIXTURE_V1 = FIXTURE.with_name("plan_v1.txt")


# -- the fixture: a non-default arm and exactly representable arrangements ---------------------


def fixture_manipulator():
    return sp.Manipulator(
        sections=4,
        length=[185.0, 185.0, 150.0, 120.0],
        yaw_limit=math.radians(30),
        pitch_limit=[math.radians(30), math.radians(30), math.radians(25), math.radians(25)],
        total_bend_limit=math.radians(40),
        cable_direction=[1, -1, 1, 1, 1, -1, 1, 1, 1, -1, 1, 1],
        feed_direction=-1,
        cable_node_ids=list(range(11, 23)),
        feed_node_id=30,
    )


def fixture_arrangements():
    """Angles (8, 4, 2) that are exact binary fractions (so no libm is involved) and bases."""
    angles = np.zeros((8, 4, 2))
    for s in range(1, 8):
        for j in range(4):
            angles[s, j, 0] = ((s * (j + 2)) % 7 - 3) / 16.0
            angles[s, j, 1] = ((s + 3 * j) % 5 - 2) / 16.0
    angles[5] = angles[4]  # a repeated frame: nothing moves
    base = np.array([100.0, 102.5, 107.0, 115.25, 130.0, 130.0, 131.0, 101.0])
    return angles, base


def fixture_text(tmp_path):
    path = tmp_path / "fixture.plan"
    P.write_plan(path, fixture_manipulator(), fixture_arrangements())
    return path.read_text()


@pytest.fixture
def text(tmp_path):
    return fixture_text(tmp_path)


# -- motion ---------------------------------------------------------------------------------------


def walk(m, rng, steps=40, angle_step=0.01, feed_step=5.0):
    q = np.zeros((m.sections, 2))
    base, angles, bases = 0.0, [], []
    for _ in range(steps):
        angles.append(q.copy())
        bases.append(base)
        q = np.clip(q + rng.uniform(-angle_step, angle_step, q.shape), -m.angle_limits, m.angle_limits)
        base = min(base + rng.uniform(0, feed_step), m.rail_stroke)
    return np.array(angles), np.array(bases)


def test_targets_are_the_cable_model_through_the_drive_scaling(prototype, rng):
    angles, base = walk(prototype, rng)
    plan = P.plan_motion(prototype, (angles, base))
    for s in range(plan.steps):
        expected = sp.axis_counts(prototype, sp.cable_displacements(prototype, angles[s]), base[s])
        np.testing.assert_array_equal(plan.target[s], expected)


@pytest.mark.parametrize("angle_step", [0.002, 0.01, 0.05, 0.3])
def test_all_axes_end_together_within_their_limits(prototype, rng, angle_step):
    angles, base = walk(prototype, rng, angle_step=angle_step, feed_step=500 * angle_step)
    plan = P.plan_motion(prototype, (angles, base))
    lim = plan.limits
    distance = np.diff(plan.target, axis=0, prepend=plan.target[:1])
    moving = distance != 0
    assert np.all(plan.velocity[~moving] == 0) and np.all(plan.acceleration[~moving] == 0)
    assert np.all(plan.velocity <= lim.max_velocity) and np.all(plan.acceleration <= lim.max_acceleration)
    assert np.all(plan.velocity[moving] >= 1) and np.all(plan.acceleration[moving] >= 1)
    ends = plan.end_times()
    error = np.abs(ends - plan.duration[:, None])[moving]
    assert error.max() <= lim.end_tolerance
    fast = (np.abs(distance) / np.where(plan.duration > 0, plan.duration, 1.0)[:, None] >= 100.0) & moving
    assert np.abs(ends - plan.duration[:, None])[fast].max(initial=0.0) <= 1e-6
    assert plan.end_spread.max() <= lim.end_tolerance
    assert plan.duration[0] == 0.0


def test_the_step_lasts_as_long_as_the_slowest_axis_needs(prototype):
    # One axis alone: its time-optimal trapezoid, rounded up to the microsecond.
    m = prototype
    angles = np.zeros((2, 6, 2))
    base = np.array([0.0, 100.0])  # 100 mm of feed: 100000 counts at 50000 counts/s, 200000 counts/s^2
    plan = P.plan_motion(m, (angles, base))
    assert plan.duration[1] == pytest.approx(100000 / 50000 + 50000 / 200000, abs=1e-6)
    assert plan.velocity[1, -1] == 50000 and plan.acceleration[1, -1] == 200000


def test_repeating_a_step_moves_nothing(prototype, rng):
    q = random_angles(prototype, rng, fraction=0.5)
    plan = P.plan_motion(prototype, (np.array([np.zeros((6, 2)), q, q]), np.array([0.0, 40.0, 40.0])))
    np.testing.assert_array_equal(plan.target[2], plan.target[1])  # absolute targets
    assert not plan.velocity[2].any() and not plan.acceleration[2].any()
    assert plan.duration[2] == 0.0 and plan.duration[1] > 0.0


def test_software_limits_hold_for_every_configuration_within_the_joint_limits(rng):
    m = sp.Manipulator(sections=5, yaw_limit=[0.5, 0.3, 0.5, 0.4, 0.5], cable_direction=[1, -1, 1] * 5)
    lo, hi = P.software_position_limits(m)
    lo_mm, hi_mm = P.axis_position_range(m)
    q = random_angles(m, rng, 20000)
    # Half of them pushed onto the faces and corners of the box, where the extremes lie.
    face = rng.integers(0, 3, q[::2].shape)
    q[::2] = np.where(face == 0, -m.angle_limits, np.where(face == 1, m.angle_limits, q[::2]))
    dl = sp.cable_displacements(m, q).reshape(len(q), -1)
    assert np.all(dl >= lo_mm[:-1]) and np.all(dl <= hi_mm[:-1])
    for t in range(0, len(q), 97):
        counts = sp.axis_counts(m, dl[t].reshape(5, 3), float(rng.uniform(0, m.rail_stroke)))
        assert np.all(counts >= lo) and np.all(counts <= hi)
    # Tight: sampling comes within a few percent of every bound.
    span = hi_mm[:-1] - lo_mm[:-1]
    assert np.all(dl.min(axis=0) - lo_mm[:-1] < 0.05 * span)
    assert np.all(hi_mm[:-1] - dl.max(axis=0) < 0.05 * span)
    assert lo[-1] == 0 and hi[-1] == 1_500_000


def test_gap_extremes_match_a_dense_grid_of_the_box(prototype):
    limit = prototype.angle_limits[0, 0]
    grid = np.linspace(-limit, limit, 301)
    for phi in (0.2, 1.3, 2.9, 4.0):
        shortest, longest = _core.gap_length_range(prototype.model, limit, limit, phi)
        gaps = [
            sp.cable_displacements(
                sp.Manipulator(sections=1, cable_phase=[phi]),
                np.array([[[a, t]] for a in grid for t in grid]),
            )[:, 0, 0]
        ]
        assert shortest - 20.0 <= np.min(gaps) + 1e-12 and longest - 20.0 >= np.max(gaps) - 1e-12
        assert np.max(gaps) - (longest - 20.0) > -0.2 and np.min(gaps) - (shortest - 20.0) < 0.2


def test_drive_limits_are_rounded_down_to_whole_counts(prototype):
    lim = P.drive_limits(sp.Manipulator(cable_max_velocity=20.0001))
    assert lim.max_velocity[0] == 40000 and lim.max_velocity[-1] == 50000
    assert lim.max_acceleration[0] == 200000
    with pytest.raises(ValueError, match="end_tolerance"):
        P.drive_limits(prototype, end_tolerance=0.0)


def test_a_writer_refuses_an_end_tolerance_no_reader_takes(prototype):
    # The readers cap end_tolerance_s at 0.1 s, so the writer does not produce such a file.
    angles = np.zeros((2, prototype.sections, 2))
    base = np.array([0.0, 2.0])
    assert P.MAX_END_TOLERANCE_S == 0.1
    for tolerance in (0.100001, 1e5, 1e12):
        with pytest.raises(ValueError, match=r"end_tolerance.*<= 0\.1 s"):
            P.plan_motion(prototype, (angles, base), end_tolerance=tolerance)


def test_arrangements_beyond_the_limits_are_refused(prototype):
    angles = np.zeros((2, 6, 2))
    angles[1, 2, 1] = 0.6
    with pytest.raises(ValueError, match="arrangement 1: joint 3 pitch"):
        P.plan_motion(prototype, (angles, np.zeros(2)))
    with pytest.raises(ValueError, match="arrangement 1: base"):
        P.plan_motion(prototype, (np.zeros((2, 6, 2)), np.array([0.0, 1600.0])))
    with pytest.raises(sp.InputError):
        P.plan_motion(prototype, (np.zeros((2, 5, 2)), np.zeros(2)))


def test_a_planner_history_is_a_plan(prototype, tmp_path):
    p = sp.Planner(prototype)
    p.advance(5.0)
    for direction in ([0.3, 1.0, 0.1], [0.3, 1.0, 0.1], [0.0, 1.0, -0.2]):
        p.steer(np.array(direction), 5.0)
    plan = P.write_plan(tmp_path / "history.plan", prototype, p.history)
    assert plan.steps == len(p.history)
    np.testing.assert_array_equal(plan.base, [a.base for a in p.history])
    back = P.read_plan(tmp_path / "history.plan", expected=prototype)
    np.testing.assert_array_equal(back.target, plan.target)


# -- the file: Python and C++ agree -----------------------------------------------------------------


def cpp_read(text, **kw):
    error, data = _core.read_plan_text(text, **kw)
    return error, data


def test_python_writes_what_both_readers_read_back(text):
    plan = P.parse_plan(text)
    error, data = cpp_read(text)
    assert error is None
    for name in ("duration", "target", "velocity", "acceleration", "base"):
        np.testing.assert_array_equal(np.asarray(data[name]), getattr(plan, name), err_msg=name)
    np.testing.assert_array_equal(np.asarray(data["angles"]).reshape(plan.angles.shape), plan.angles)
    for name in ("max_velocity", "max_acceleration", "min_position", "max_position"):
        np.testing.assert_array_equal(np.asarray(data["limits"][name]), getattr(plan.limits, name))
    assert data["limits"]["end_tolerance"] == plan.limits.end_tolerance == 0.001
    assert tuple(data["manipulator_entries"]) == plan.manipulator_entries


def test_cpp_writes_the_same_bytes(text):
    assert _core.rewrite_plan_text(text) == text
    # ... also when it computes every step itself from the arrangements.
    assert _core.rewrite_plan_text(text, True) == text
    assert P.format_plan(P.parse_plan(text)) == text


def test_python_reproduces_the_committed_cpp_fixture(text):
    assert FIXTURE.read_text() == text, "regenerate with: python tests/test_plan.py --regenerate"


def test_a_version_1_file_reads_as_stop_and_go_and_writes_back_unchanged(text):
    v1 = FIXTURE_V1.read_text()
    plan = P.parse_plan(v1)
    assert (plan.version, plan.motion, plan.stream) == (1, "stop_and_go", None)
    np.testing.assert_allclose(plan.time, np.cumsum(plan.duration), atol=1e-12)
    assert P.format_plan(plan) == v1
    assert _core.rewrite_plan_text(v1) == v1
    assert _core.rewrite_plan_text(v1, True) == v1
    # The same arm and steps as the version 2 fixture, which moves continuously.
    now = P.parse_plan(text)
    assert (now.version, now.motion) == (2, "continuous")
    np.testing.assert_array_equal(plan.target, now.target)
    np.testing.assert_array_equal(plan.duration, now.duration)


def test_the_plan_describes_its_arm(text):
    plan = P.parse_plan(text)
    assert plan.manipulator == fixture_manipulator()
    np.testing.assert_array_equal(plan.node_ids, list(range(11, 23)) + [30])
    assert plan.steps == 8 and plan.target.shape == (8, 13) and plan.angles.shape == (8, 4, 2)
    np.testing.assert_array_equal(plan.angles, fixture_arrangements()[0])
    lines = text.splitlines()
    assert lines[0] == "serpentine-plan 2"
    assert "motion = continuous" in lines and "sync_period_s = 0.010000" in lines
    assert "manipulator.joints.total_bend_limit_deg = 40.0" in lines
    assert "node_ids = 11 12 13 14 15 16 17 18 19 20 21 22 30" in lines
    assert lines[-3].startswith("5 0.000000 ")  # the repeated frame


def test_crlf_comments_and_blank_lines_are_accepted(text):
    lines = text.split("\n")
    lines.insert(3, "")
    lines.insert(40, "   # a comment in the steps")
    edited = "\r\n".join(lines)
    plan = P.parse_plan(edited)
    assert cpp_read(edited)[0] is None
    np.testing.assert_array_equal(plan.target, P.parse_plan(text).target)


def test_read_plan_reports_files_that_cannot_be_read(tmp_path):
    with pytest.raises(P.PlanFileError) as info:
        P.read_plan(tmp_path / "missing.plan")
    assert info.value.line == 0 and info.value.field == "file"


@pytest.mark.parametrize("sections", [1, 10])
def test_other_arms_round_trip_through_both_readers_and_writers(tmp_path, rng, sections):
    m = sp.Manipulator(sections=sections, length=90.0, cable_max_velocity=15.0, feed_direction=-1)
    angles, base = walk(m, rng, steps=25, angle_step=0.03, feed_step=8.0)
    path = tmp_path / "arm.plan"
    plan = P.write_plan(path, m, (angles, base), end_tolerance=0.002)
    text = path.read_text()
    back = P.read_plan(path, expected=m)
    np.testing.assert_array_equal(back.target, plan.target)
    np.testing.assert_array_equal(back.angles, angles)
    assert back.limits.end_tolerance == 0.002
    assert cpp_read(text)[0] is None
    assert _core.rewrite_plan_text(text, True) == text


# -- every malformed file names its line and field, in both readers ----------------------------------


def line_of(text, prefix):
    for i, line in enumerate(text.split("\n"), start=1):
        if line.startswith(prefix):
            return i
    raise AssertionError(prefix)


def replace_line(text, number, new):
    lines = text.split("\n")
    lines[number - 1] = new
    return "\n".join(lines)


def edit_word(text, number, column, value):
    """Replace the word of step line `number` in the column named `column`."""
    lines = text.split("\n")
    names = lines[line_of(text, "columns = ") - 1].split()[2:]
    words = lines[number - 1].split()
    words[names.index(column)] = value
    lines[number - 1] = " ".join(words)
    return "\n".join(lines)


def word(text, number, column):
    lines = text.split("\n")
    names = lines[line_of(text, "columns = ") - 1].split()[2:]
    return lines[number - 1].split()[names.index(column)]


def step_line(text, s):
    return line_of(text, "columns = ") + 1 + s


def header_edit(prefix, new):
    def edit(text):
        n = line_of(text, prefix)
        return replace_line(text, n, new), n

    return edit


def moving_axis(text, s):
    """First axis that moves in step s."""
    for a in range(13):
        if word(text, step_line(text, s), f"target[{a}]") != word(
            text, step_line(text, s - 1), f"target[{a}]"
        ):
            return a
    raise AssertionError


def still_axis(text, s):
    for a in range(13):
        if word(text, step_line(text, s), f"target[{a}]") == word(
            text, step_line(text, s - 1), f"target[{a}]"
        ):
            return a
    raise AssertionError


def malformed_cases(text):
    """(name, edited text, line, field) for every way a file can be wrong."""
    cases = []

    def add(name, edited, line, field):
        cases.append((name, edited, line, field))

    add("unknown version", replace_line(text, 1, "serpentine-plan 3"), 1, "version")
    add("version 0", replace_line(text, 1, "serpentine-plan 0"), 1, "version")
    for prefix, new in (
        ("motion = ", "motion = smooth"),
        ("sync_period_s = ", "sync_period_s = 0.0100004"),
        ("sync_period_s = ", "sync_period_s = inf"),
        ("stream_grid = ", "stream_grid = 0"),
        ("stream_margin = ", "stream_margin = 1.5"),
        ("stream_capacity = ", "stream_capacity = 2"),
        ("motion_duration_s = ", "motion_duration_s = 1.0"),
    ):
        field = prefix.split()[0]
        add(f"bad {new}", *header_edit(prefix, new)(text), field)
    s3 = step_line(text, 3)
    late = f"{float(word(text, s3, 'time_s')) + 0.011:.6f}"
    add("time_s off by more than a period", edit_word(text, s3, "time_s", late), s3, "time_s")
    add("not a version", replace_line(text, 1, "serpentine-plan one"), 1, "version")
    add("wrong format", replace_line(text, 1, "serpentine-plot 1"), 1, "format")
    add("empty file", "", 1, "format")
    n = line_of(text, "manipulator.arm.length_mm")
    add(
        "bad manipulator value",
        replace_line(text, n, "manipulator.arm.length_mm = -5.0"),
        n,
        "manipulator.arm.length_mm",
    )
    add(
        "a string where a number is due",
        replace_line(text, n, 'manipulator.arm.length_mm = "long"'),
        n,
        "manipulator.arm.length_mm",
    )
    add(
        "wrong list length",
        replace_line(text, n, "manipulator.arm.length_mm = [185.0, 185.0]"),
        n,
        "manipulator.arm.length_mm",
    )
    n = line_of(text, "manipulator.rail.stroke_mm")
    add(
        "not a number",
        replace_line(text, n, "manipulator.rail.stroke_mm = 15OO"),
        n,
        "manipulator.rail.stroke_mm",
    )
    add(
        "not finite",
        replace_line(text, n, "manipulator.rail.stroke_mm = inf"),
        n,
        "manipulator.rail.stroke_mm",
    )
    add("unknown key", replace_line(text, n, "manipulator.rail.colour = 1"), n, "manipulator.rail.colour")
    lines = text.split("\n")
    add(
        "key given twice",
        "\n".join(lines[:n] + [lines[n - 1]] + lines[n:]),
        n + 1,
        "manipulator.rail.stroke_mm",
    )
    add(
        "key missing",
        "\n".join(lines[: n - 1] + lines[n:]),
        line_of(text, "axes = ") - 1,
        "manipulator.rail.stroke_mm",
    )
    n = line_of(text, "manipulator.encoders.order")
    add(
        "unterminated array",
        replace_line(text, n, 'manipulator.encoders.order = ["1.yaw", "1.pitch"'),
        n,
        "manipulator.encoders.order",
    )
    n = line_of(text, "manipulator.drives.feed_node_id")
    add(
        "node id used twice",
        replace_line(text, n, "manipulator.drives.feed_node_id = 12"),
        n,
        "manipulator.drives.feed_node_id",
    )
    n = line_of(text, "manipulator.drives.cable_max_velocity_mm_s")
    add(
        "velocity below one count/s",
        replace_line(text, n, "manipulator.drives.cable_max_velocity_mm_s = 1e-05"),
        n,
        "manipulator.drives.cable_max_velocity_mm_s",
    )
    for name, prefix, new, field in (
        ("axes wrong", "axes = ", "axes = 19", "axes"),
        (
            "node id mismatch",
            "node_ids = ",
            "node_ids = 11 12 99 14 15 16 17 18 19 20 21 22 30",
            "node_ids[2]",
        ),
        ("node ids missing one", "node_ids = ", "node_ids = 11 12 13 14 15 16 17 18 19 20 21 22", "node_ids"),
        (
            "node id not whole",
            "node_ids = ",
            "node_ids = 11 12 13 14 15 16 17 18 19 20 21 22 30.0",
            "node_ids[12]",
        ),
        ("units changed", "units = ", "units = counts mm/s mm/s^2 s mm rad", "units"),
        ("end tolerance not finite", "end_tolerance_s = ", "end_tolerance_s = nan", "end_tolerance_s"),
        ("end tolerance zero", "end_tolerance_s = ", "end_tolerance_s = 0", "end_tolerance_s"),
        # Above 0.1 s: 1e5 s would switch the executor's overrun detection off, 1e12 s overflow it.
        (
            "end tolerance above the cap",
            "end_tolerance_s = ",
            "end_tolerance_s = 0.100001",
            "end_tolerance_s",
        ),
        ("end tolerance huge", "end_tolerance_s = ", "end_tolerance_s = 100000.000000", "end_tolerance_s"),
        ("end tolerance overflowing", "end_tolerance_s = ", "end_tolerance_s = 1e12", "end_tolerance_s"),
        ("steps not whole", "steps = ", "steps = 8.0", "steps"),
        ("columns renamed", "columns = ", None, "columns"),
        ("header key out of order", "units = ", "steps = 8", "units"),
    ):
        n = line_of(text, prefix)
        if new is None:
            new = lines[n - 1].replace("base_mm", "base")
        add(name, replace_line(text, n, new), n, field)
    for key, axis in (
        ("min_position", 0),
        ("max_position", 5),
        ("max_velocity", 3),
        ("max_acceleration", 12),
    ):
        n = line_of(text, key + " = ")
        words = lines[n - 1].split()
        words[2 + axis] = str(int(words[2 + axis]) + 1)
        add(f"{key} tampered", replace_line(text, n, " ".join(words)), n, f"{key}[{axis}]")
    n = line_of(text, "steps = ")
    add("fewer step lines than the header says", replace_line(text, n, "steps = 9"), n, "steps")
    add(
        "more step lines than the header says", replace_line(text, n, "steps = 7"), step_line(text, 7), "step"
    )
    n = line_of(text, "min_position = ")
    add("file ends in the header", "\n".join(lines[:n]) + "\n", n + 1, "max_position")

    s3 = step_line(text, 3)
    add("step column missing", replace_line(text, s3, " ".join(lines[s3 - 1].split()[:-1])), s3, "columns")
    add("step column extra", replace_line(text, s3, lines[s3 - 1] + " 0"), s3, "columns")
    add("steps out of order", edit_word(text, s3, "step", "4"), s3, "step")
    add("duration not finite", edit_word(text, s3, "duration_s", "nan"), s3, "duration_s")
    add("duration negative", edit_word(text, s3, "duration_s", "-1.0"), s3, "duration_s")
    add("duration not a number", edit_word(text, s3, "duration_s", "0x1p3"), s3, "duration_s")
    add("target not whole", edit_word(text, s3, "target[3]", "12.5"), s3, "target[3]")
    add("target not finite", edit_word(text, s3, "target[0]", "nan"), s3, "target[0]")
    hi = int(lines[line_of(text, "max_position = ") - 1].split()[2 + 4])
    add("target beyond the software limits", edit_word(text, s3, "target[4]", str(hi + 1)), s3, "target[4]")
    add("velocity above the drive limit", edit_word(text, s3, "velocity[2]", "40001"), s3, "velocity[2]")
    add("acceleration negative", edit_word(text, s3, "acceleration[7]", "-5"), s3, "acceleration[7]")
    add("base off the rail", edit_word(text, s3, "base_mm", "1500.5"), s3, "base_mm")
    add("base not finite", edit_word(text, s3, "base_mm", "inf"), s3, "base_mm")
    add("angle beyond its limit", edit_word(text, s3, "alpha_2", "0.6"), s3, "alpha_2")
    add("angle not finite", edit_word(text, s3, "theta_4", "-nan"), s3, "theta_4")
    bent = edit_word(edit_word(text, s3, "alpha_1", "0.51"), s3, "theta_1", "0.51")
    add("total bend beyond its limit", bent, s3, "theta_1")
    t = int(word(text, s3, "target[6]"))
    add("target the arrangement does not give", edit_word(text, s3, "target[6]", str(t + 1)), s3, "target[6]")
    a = moving_axis(text, 3)
    add("velocity zero on a moving axis", edit_word(text, s3, f"velocity[{a}]", "0"), s3, f"velocity[{a}]")
    add(
        "acceleration zero on a moving axis",
        edit_word(text, s3, f"acceleration[{a}]", "0"),
        s3,
        f"acceleration[{a}]",
    )
    duration = float(word(text, s3, "duration_s"))
    add(
        "duration too long for the profiles",
        edit_word(text, s3, "duration_s", f"{2 * duration:.6f}"),
        s3,
        f"velocity[{a}]",
    )
    add(
        "duration too short for the profiles",
        edit_word(text, s3, "duration_s", f"{duration / 2:.6f}"),
        s3,
        f"velocity[{a}]",
    )
    add(
        "one axis ends late",
        edit_word(text, s3, f"velocity[{a}]", str(max(1, int(word(text, s3, f"velocity[{a}]")) // 2))),
        s3,
        f"velocity[{a}]",
    )
    s5 = step_line(text, 5)  # the repeated frame
    b = still_axis(text, 5)
    add(
        "velocity on an axis that does not move",
        edit_word(text, s5, f"velocity[{b}]", "100"),
        s5,
        f"velocity[{b}]",
    )
    add("duration with nothing moving", edit_word(text, s5, "duration_s", "0.500000"), s5, "duration_s")
    s0 = step_line(text, 0)
    add("the start moves", edit_word(text, s0, "acceleration[1]", "10"), s0, "acceleration[1]")
    return cases


def test_malformed_cases_cover_the_fixture(text):
    # The generator itself must not be broken: every case differs from the valid file.
    cases = malformed_cases(text)
    assert len({name for name, *_ in cases}) == len(cases)
    assert all(edited != text for _, edited, _, _ in cases)


def test_every_malformed_file_names_its_line_and_field_in_both_readers(text):
    wrong = []
    for name, edited, line, field in malformed_cases(text):
        try:
            P.parse_plan(edited, source="x.plan")
            wrong.append(f"{name}: python accepted it")
        except P.PlanFileError as exc:
            if (exc.line, exc.field) != (line, field) or not str(exc).startswith(f"x.plan:{line}: {field}: "):
                wrong.append(f"{name}: python said {exc}, expected line {line} {field}")
        error, data = cpp_read(edited)
        if error is None:
            wrong.append(f"{name}: C++ accepted it")
        elif (error[0], error[1]) != (line, field):
            wrong.append(f"{name}: C++ said {error}, expected line {line} {field}")
    assert not wrong, "\n".join(wrong)


def test_a_plan_for_another_arm_is_refused(text):
    other = sp.Manipulator.from_dict({**fixture_manipulator().to_dict()})
    assert P.parse_plan(text, expected=other).steps == 8
    ids = fixture_manipulator().to_dict()
    ids["drives"]["feed_node_id"] = 31
    other = sp.Manipulator.from_dict(ids)
    with pytest.raises(P.PlanFileError) as info:
        P.parse_plan(text, expected=other)
    assert (info.value.line, info.value.field) == (line_of(text, "node_ids = "), "node_ids[12]")
    assert cpp_read(text, expected=other.model)[0][:2] == (line_of(text, "node_ids = "), "node_ids[12]")
    lead = fixture_manipulator().to_dict()
    lead["drives"]["cable_lead_mm"] = 4.0
    other = sp.Manipulator.from_dict(lead)
    key_line = line_of(text, "manipulator.drives.cable_lead_mm")
    with pytest.raises(P.PlanFileError) as info:
        P.parse_plan(text, expected=other)
    assert (info.value.line, info.value.field) == (key_line, "manipulator.drives.cable_lead_mm")
    assert cpp_read(text, expected=other.model)[0][:2] == (key_line, "manipulator.drives.cable_lead_mm")


def test_targets_are_checked_against_the_arrangement_only_when_asked(text):
    s3 = step_line(text, 3)
    # Moving a still axis by one count in steps 3 and 4 keeps the profiles consistent except for
    # that axis; instead edit an angle slightly: the targets no longer follow from it.
    edited = edit_word(text, s3, "alpha_3", repr(float(word(text, s3, "alpha_3")) + 1e-4))
    with pytest.raises(P.PlanFileError, match="target"):
        P.parse_plan(edited)
    assert P.parse_plan(edited, verify_arrangements=False).steps == 8
    assert cpp_read(edited, verify_arrangements=False)[0] is None


if __name__ == "__main__" and "--regenerate" in sys.argv:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        FIXTURE.parent.mkdir(parents=True, exist_ok=True)
        FIXTURE.write_text(fixture_text(Path(tmp)))
    print(f"wrote {FIXTURE}")

"""serpentine view without a browser: the sources (scenario, plan, report folder, history followed
live, read-only and never in the writer's way), the chord deviation of recorded arms, the joint
limit readout, the colour ramp and the command line."""

import math
import sqlite3
import threading
import time

import numpy as np
import pytest

import serpentine as sp
from serpentine.analysis import chord_deviation
from serpentine.can.history import History
from serpentine.cli import main
from serpentine.plan import plan_motion, write_plan
from serpentine.scenarios import get
from serpentine.view.sources import HistoryFollower, open_source, track_from_plan, track_from_scenario


@pytest.fixture(scope="module")
def helix():
    return track_from_scenario(get("helix"))


@pytest.fixture(scope="module")
def helix_plan(helix):
    return plan_motion(helix.manipulator, (helix.angles, helix.base))


def test_chord_deviation_of_a_corner():
    # Two sections of 10 mm on a path with a vertex 3 mm off the first chord.
    joints = np.array([[0.0, 0, 0], [0, 10, 0], [0, 20, 0]])
    path = np.array([[0.0, -5, 0], [0, 0, 0], [3, 5, 0], [0, 10, 0], [0, 20, 0]])
    np.testing.assert_allclose(chord_deviation(joints, path), [3.0, 0.0])
    with pytest.raises(ValueError, match="joints: expected shape"):
        chord_deviation(joints[:1], path)


def test_chord_deviation_from_the_tip_trace_is_the_planners(helix):
    # The recorded arm's deviation, from the path its tip travelled, is the planner's own figure.
    m = helix.manipulator
    recorded = sp.forward_kinematics(m, helix.angles, helix.base)
    worst = 0.0
    for t in range(1, helix.steps):
        d = chord_deviation(recorded[t], helix.travelled(t))
        np.testing.assert_allclose(d, helix.deviation[t], atol=1e-6, err_msg=f"step {t}")
        worst = max(worst, d.max())
    assert worst > 1.0  # the helix bends the arm: a real comparison, not zeros


def test_scenario_track(helix):
    m = helix.manipulator
    assert helix.steps > 100 and helix.joints.shape == (helix.steps, m.sections + 1, 3)
    np.testing.assert_allclose(helix.joints, sp.forward_kinematics(m, helix.angles, helix.base), atol=1e-9)
    np.testing.assert_allclose(helix.targets, get("helix").targets)
    assert len(helix.ahead(0)) == helix.steps and len(helix.ahead(helix.steps - 1)) == 1
    np.testing.assert_allclose(helix.travelled(3)[-1], helix.joints[3, -1])


def test_closest_limit(prototype):
    from serpentine.view.sources import Track

    angles = np.zeros((1, prototype.sections, 2))
    angles[0, 3] = (math.radians(-10.0), math.radians(25.0))  # joint 4 pitch: 25 of 30 deg
    angles[0, 1] = (math.radians(20.0), 0.0)
    track = Track(
        "t", prototype, np.array([0]), angles, np.zeros(1), np.zeros((1, 7, 3)), np.zeros((1, 6)), None
    )
    closest = track.closest_limit(0)
    assert (closest.joint, closest.axis) == (4, "pitch")
    assert math.isclose(math.degrees(closest.value), 25.0) and math.isclose(closest.used, 25 / 30)
    assert str(closest) == "joint 4 pitch 25.0 of 30.0 deg (5.0 deg left)"
    np.testing.assert_allclose(track.limit_usage(0)[[1, 3]], [20 / 30, 25 / 30])


def test_plan_track_and_measured_arm(tmp_path, helix):
    plan_path = tmp_path / "helix.plan"
    write_plan(plan_path, helix.manipulator, (helix.angles, helix.base))
    track = track_from_plan(plan_path)
    np.testing.assert_allclose(track.joints, helix.joints, atol=1e-9)
    np.testing.assert_allclose(track.deviation, helix.deviation, atol=1e-6)
    assert track.measured_joints is None
    with pytest.raises(sp.InputError, match="both an encoder log and a drive log"):
        track_from_plan(plan_path, encoder_log=tmp_path / "e.jsonl")


def test_report_folder_with_logs_draws_the_measured_arm(tmp_path):
    # The demo's report folder: plan, encoder log and drive log of its run.
    from serpentine.demo import run_demo

    out = tmp_path / "demo"
    run_demo(out, executor="ideal-drives", steps=12, progress=False)
    track = open_source(str(out))
    assert track.measured_joints is not None and track.measured_joints.shape == track.joints.shape
    gap = np.linalg.norm(track.measured_joints - track.joints, axis=2)
    assert 0.0 < np.nanmax(gap) < 20.0  # the simulated arm's imperfections: near, not on, the plan
    assert any("encoders.jsonl" in n for n in track.notes)


def _write_run(path, plan, steps):
    h = History(path)
    h.begin_run(plan, "helix.plan", plan.to_text())
    for s in steps:
        h.insert_step(plan, s, 1.0 + s, 0.1 * s)
    return h


def test_history_followed_step_by_step(tmp_path, helix, helix_plan):
    db = tmp_path / "h.db"
    follower = open_source(str(db))  # not there yet: waited for
    assert isinstance(follower, HistoryFollower)
    assert not follower.poll() and follower.track is None
    h = _write_run(db, helix_plan, range(5))
    assert follower.poll()
    track = follower.track
    assert track.live and track.steps == 5 and len(track.planned_tips) == helix_plan.steps
    assert not follower.poll()  # nothing new
    for s in range(5, 9):
        h.insert_step(helix_plan, s, 0.0, 0.0)
    assert follower.poll() and follower.track is track and track.steps == 9
    np.testing.assert_allclose(track.joints, helix.joints[:9], atol=1e-9)
    np.testing.assert_allclose(track.deviation, helix.deviation[:9], atol=1e-6)
    # A new run in the same file starts the track afresh.
    h.begin_run(helix_plan, "again.plan", helix_plan.to_text())
    h.insert_step(helix_plan, 0, 0.0, 0.0)
    assert follower.poll() and follower.track is not track and follower.track.steps == 1
    h.close()


def test_history_reader_is_read_only_and_holds_nothing_open(tmp_path, helix_plan):
    db = tmp_path / "h.db"
    h = _write_run(db, helix_plan, range(3))
    follower = HistoryFollower(db)
    assert follower.poll()
    with pytest.raises(sqlite3.OperationalError, match="readonly"):
        follower._connect().execute("INSERT INTO meta(key, value) VALUES ('x', 'y')")
    # After a poll no read snapshot is held: the writer's log checkpoints completely.
    assert h.pragma("wal_checkpoint(TRUNCATE)") == "0"  # its first column: busy
    h.close()


def test_writer_commits_are_never_blocked_by_the_polling_viewer(tmp_path, helix_plan):
    # The writer gets no busy timeout at all: any lock the reader held would fail a commit at once
    # (SQLITE_BUSY) instead of delaying it. Every commit must succeed while the viewer polls flat out.
    db = tmp_path / "h.db"
    _write_run(db, helix_plan, [0]).close()
    writer = sqlite3.connect(db, isolation_level=None, timeout=0.0)
    writer.execute("PRAGMA synchronous=FULL")
    follower = HistoryFollower(db)
    stop = threading.Event()
    seen = []

    def viewer():
        while not stop.is_set():
            follower.poll()
            if follower.track is not None:
                seen.append(follower.track.steps)

    thread = threading.Thread(target=viewer)
    thread.start()
    failures = []
    try:
        for s in range(1, helix_plan.steps):
            try:
                writer.execute("BEGIN IMMEDIATE")
                writer.execute(
                    "INSERT INTO steps(step, time_unix_s, elapsed_s, duration_s, base_mm) "
                    "VALUES (?, 0, 0, 0, ?)",
                    (s, float(helix_plan.base[s])),
                )
                writer.executemany(
                    "INSERT INTO step_joints(step, joint, alpha_rad, theta_rad) VALUES (?, ?, ?, ?)",
                    [
                        (s, j + 1, *map(float, helix_plan.angles[s, j]))
                        for j in range(helix_plan.angles.shape[1])
                    ],
                )
                writer.execute("COMMIT")
            except sqlite3.OperationalError as exc:
                failures.append((s, str(exc)))
                writer.execute("ROLLBACK")
            if s % 10 == 0:  # the viewer polls in between, however busy the machine is
                polled, deadline = follower.polls, time.monotonic() + 30.0
                while follower.polls == polled and time.monotonic() < deadline:
                    time.sleep(0.001)
            if s % 20 == 0:  # the writer checkpoints now and then: never kept from it either
                busy = writer.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchone()[0]
                if busy:
                    failures.append((s, "checkpoint busy"))
    finally:
        stop.set()
        thread.join()
    assert failures == []
    assert follower.polls > 10 and follower.busy_polls == 0
    follower.poll()
    assert follower.track.steps == helix_plan.steps  # the viewer saw every step
    assert seen == sorted(seen)


def test_open_source_errors(tmp_path):
    with pytest.raises(sp.InputError, match="no such file; expected a scenario name"):
        open_source(str(tmp_path / "nothing.txt"))
    bad = tmp_path / "bad.txt"
    bad.write_text("hello\n")
    with pytest.raises(sp.InputError, match="neither a plan file"):
        open_source(str(bad))
    with pytest.raises(sp.InputError, match="expected one .plan file in a report folder, found 0"):
        open_source(str(tmp_path))


def test_ramp_ends_and_middle():
    from serpentine.view.scene import ramp

    np.testing.assert_array_equal(
        ramp([0.0, 0.5, 1.0, 7.0, np.nan]),
        [[30, 160, 70], [235, 195, 30], [215, 35, 35], [215, 35, 35], [30, 160, 70]],
    )


def test_readout_in_mm_and_degrees(helix):
    from serpentine.view.server import readout

    text = readout(helix, 40)
    assert f"**step 40 of {helix.steps - 1}**" in text
    assert f"base {helix.base[40]:.1f} mm" in text
    assert " deg left)" in text and "largest chord deviation" in text


def test_cli_view_errors(capsys, tmp_path):
    assert main(["view", str(tmp_path / "nothing.txt")]) == 1  # no such input
    assert "serpentine view: error: " in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["view", "helix", "--port", "70000"])
    assert "expected a port 0 .. 65535" in capsys.readouterr().err


def test_run_view_needs_a_history(capsys, tmp_path, helix_plan):
    plan = tmp_path / "p.plan"
    plan.write_text(helix_plan.to_text())
    assert main(["run", str(plan), "--simulate", "--view", "0"]) == 2
    assert "--view follows the run's history: give --history FILE" in capsys.readouterr().err


def _serve_then_interrupt(args, cwd):
    """Run a `serpentine` command with --view 0 until it says it is serving, then Ctrl-C it."""
    import os
    import signal
    import subprocess
    import sys

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen(
        [sys.executable, "-m", "serpentine", *args, "--view", "0"],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    lines = []
    try:
        for line in p.stdout:
            lines.append(line)
            if line.startswith("view: serving http://127.0.0.1:"):
                p.send_signal(signal.SIGINT)
        assert p.wait(timeout=60) == 0, "".join(lines)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return "".join(lines)


def test_run_with_view_serves_beside_the_job_until_interrupted(tmp_path, helix):
    write_plan(tmp_path / "p.plan", helix.manipulator, (helix.angles[:6], helix.base[:6]))
    out = _serve_then_interrupt(
        ["run", "p.plan", "--simulate", "--history", "h.db", "--no-progress"], tmp_path
    )
    view = out.index("view: http://127.0.0.1:")
    assert view < out.index("run: p.plan: steps 0..5") < out.index("steps              6 of 6 completed")
    assert out.index("view: serving") > out.index("faults             none")


def test_demo_with_view_serves_its_report_folder_after_the_run(tmp_path):
    out = _serve_then_interrupt(
        ["demo", "--out", "d", "--executor", "ideal-drives", "--steps", "4", "--no-progress"], tmp_path
    )
    assert out.index("view: http://127.0.0.1:") < out.index("report ") < out.index("view: serving")


def test_view_options_resolve_a_points_csv_and_a_resized_scenario(tmp_path):
    from serpentine.cli import build_parser
    from serpentine.view import source_from_args

    points = tmp_path / "pts.csv"
    points.write_text("x,y,z\n0,1150,0\n10,1200,0\n20,1250,0\n")
    track = source_from_args(build_parser().parse_args(["view", str(points), "--step", "5"]))
    np.testing.assert_allclose(track.targets, [[0, 1150, 0], [10, 1200, 0], [20, 1250, 0]])
    np.testing.assert_allclose(track.joints[-1, -1], [20, 1250, 0], atol=1e-9)
    track = source_from_args(build_parser().parse_args(["view", "sbend-185", "--sections", "8"]))
    assert track.manipulator.sections == 8 and track.joints.shape[1] == 9


def test_live_view_draws_the_newest_step_at_the_next_poll(tmp_path, helix_plan):
    from serpentine.view.server import View

    db = tmp_path / "h.db"
    h = _write_run(db, helix_plan, range(3))
    view = View(HistoryFollower(db), port=0, period=1000.0)  # its own loop never ticks: we do
    try:
        assert view.scene.shown == 2 and view.slider.value == 2
        for s in range(3, 40):
            h.insert_step(helix_plan, s, 0.0, 0.0)
        view.tick()  # one period later
        assert view.scene.shown == 39 and view.slider.value == 39 and view.slider.max == 39
        assert "**step 39 of 200 (40 recorded)**" in view.readout.content
        view.follow.value = False  # the operator scrubs back: new steps no longer move the view
        view.slider.value = 10
        h.insert_step(helix_plan, 40, 0.0, 0.0)
        view.tick()
        assert view.scene.shown == 10 and view.slider.max == 40
    finally:
        view.close()
        h.close()

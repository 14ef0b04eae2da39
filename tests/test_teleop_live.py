"""``serpentine teleop`` flown live: the operator's periods through the C++ executor into the
Controller's online continuous mode (CSP) on simulated drives on python-can's virtual bus, in
simulated time (serpentine.can.teleop_runner): the Fig. 22 sequence into the history, velocity
continuity at constant input, the dead-man, enable false, a lost input, and the same steps as
serpentine.teleop.replay."""

from __future__ import annotations

import math
import sqlite3

import numpy as np
import pytest

from serpentine import can as scan
from serpentine import teleop
from serpentine.can.teleop_runner import EXIT_INPUT_LOST, TeleopRunner
from serpentine.cli import main
from serpentine.manipulator import Manipulator
from serpentine.plan import drive_limits

PERIOD = 0.05
LIMIT = math.radians(30.0)  # the prototype's joint limit


def script(*phases):
    """Commands at t = k * PERIOD from phases of (seconds, yaw, pitch, feed[, enable])."""
    out = []
    for seconds, yaw, pitch, feed, *rest in phases:
        enable = rest[0] if rest else True
        for _ in range(round(seconds / PERIOD)):
            out.append(teleop.Command(t=len(out) * PERIOD, yaw=yaw, pitch=pitch, feed=feed, enable=enable))
    return out


# The paper's Fig. 22, short: advance, bend up then down while advancing, let go, retreat past the start.
FIG22 = script(
    (0.5, 0, 0, 1.0), (1.5, 0, 1.0, 1.0), (1.5, 0, -1.0, 1.0), (0.5, 0, 0, 0, False), (4.0, 0, 0, -1.0)
)


class Fly:
    """A session on simulated CSP drives in simulated time; every cycle the feed axis' set-point
    velocity and every drive's position are kept."""

    def __init__(self, log, *, history=None, m=None, **kw):
        self.m = m or Manipulator.prototype()
        self.network = scan.SimulatedNetwork.for_manipulator(self.m, supported_modes=scan.CSP_DRIVE_MODES)
        self.velocity, self.positions = [], []
        self.runner = TeleopRunner(
            self.m,
            self.network.host_bus(),
            log,
            clock=self.network.clock(),
            history=history,
            simulated=True,
            handle_signals=False,
            on_cycle=self._cycle,
            **kw,
        )
        try:
            self.result = self.runner.run()
        finally:
            self.network.close()
        self.velocity = np.array(self.velocity)
        self.positions = np.array(self.positions)

    def _cycle(self, now_ns: int) -> None:
        c = self.runner.controller
        self.velocity.append(c.set_point_velocity(self.m.axes - 1) if c.streaming else 0.0)
        self.positions.append(self.network.positions())


def test_fig22_flown_live_into_the_history(tmp_path):
    history = tmp_path / "h.db"
    fly = Fly(FIG22, history=history)
    r = fly.result
    assert r.exit_code == 0 and r.end == "log_ended", (r.run.reason, r.summary_lines())
    flown = teleop.replay(fly.m, FIG22)
    assert r.moves == len(flown.arrangements) - 1 and r.refused > 0
    db = sqlite3.connect(history)
    meta = dict(db.execute("SELECT key, value FROM meta"))
    assert meta["session"] == "teleop" and meta["dry_run"] == "1"
    assert len(meta["teleop_reach"].split()) == fly.m.axes
    # Retreated past the start: the rows are the planner's history, back to its first entry.
    assert [s for (s,) in db.execute("SELECT step FROM steps")] == list(range(flown.history_size))
    assert r.top == flown.history_size - 1
    worst = db.execute("SELECT MAX(ABS(alpha_rad)), MAX(ABS(theta_rad)) FROM step_joints").fetchone()
    assert max(worst) <= LIMIT + 1e-12
    kinds = [k for (k,) in db.execute("SELECT kind FROM events")]
    assert "teleop_released" in kinds and "teleop_refused" in kinds and kinds[-1] == "end"
    refusal = db.execute("SELECT detail FROM events WHERE kind = 'teleop_refused'").fetchone()[0]
    assert "cannot retract" in refusal  # the planner's reason
    # The drives rest where the last row says, within the target window.
    last = np.array(
        [
            t
            for (t,) in db.execute(
                "SELECT target FROM step_axes WHERE step = ? ORDER BY axis", (flown.history_size - 1,)
            )
        ]
    )
    assert np.abs(fly.positions[-1] - last).max() <= 10


def test_every_row_within_limits_while_bent(tmp_path):
    """A session that ends bent (no retreat): every row a planner step within the joint limits and
    the software position limits, rows 0..moves."""
    log = script((0.5, 0, 0, 1.0), (2.0, 0, 1.0, 1.0), (1.0, 0.0, -1.0, 1.0))
    history = tmp_path / "h.db"
    fly = Fly(log, history=history)
    assert fly.result.exit_code == 0
    db = sqlite3.connect(history)
    rows = [s for (s,) in db.execute("SELECT step FROM steps")]
    assert rows == list(range(fly.result.moves + 1))
    worst = db.execute("SELECT MAX(ABS(alpha_rad)), MAX(ABS(theta_rad)) FROM step_joints").fetchone()
    assert 0 < max(worst) <= LIMIT + 1e-12
    limits = drive_limits(fly.m)
    targets = np.array(
        [
            [t for (t,) in db.execute("SELECT target FROM step_axes WHERE step = ? ORDER BY axis", (s,))]
            for s in rows
        ]
    )
    assert (targets >= limits.min_position).all() and (targets <= limits.max_position).all()


def test_the_same_log_gives_the_same_steps_as_replay():
    log = script((0.5, 0, 0, 1.0), (1.0, 0.6, -0.4, 0.7), (0.5, 0, 0, -0.5), (0.5, 0, 0.5, 1.0))
    log.append(teleop.Command(t=log[-1].t + 0.22, feed=0.3, enable=True))  # a gap: stale periods
    fly = Fly(log)
    flown = teleop.replay(fly.m, log)
    live = fly.result.flown
    assert live.periods == flown.periods
    assert np.array_equal(live.targets, flown.targets)
    for a, b in zip(live.arrangements, flown.arrangements, strict=True):
        assert np.array_equal(a.joints, b.joints)
    assert [(e.kind, e.time, e.message) for e in live.events] == [
        (e.kind, e.time, e.message) for e in flown.events
    ]
    # The drives end on the last waypoint.
    assert np.abs(fly.positions[-1] - flown.targets[-1]).max() <= 10


def test_velocity_does_not_drop_to_zero_between_periods_at_constant_input():
    fly = Fly(script((3.0, 0, 0, 1.0)))
    assert fly.result.exit_code == 0
    m = fly.m
    nominal = 20.0 * m.counts_per_rev / m.feed_lead  # counts/s at full feed (20 mm/s)
    v = fly.velocity
    moving = np.flatnonzero(v > 0.5 * nominal)
    assert moving.size > 2000  # most of the 3 s
    # From the first time the feed axis is at speed until the last: never below half of it, so no
    # stop (and no restart) between the 50 ms periods.
    first, last = moving[0], moving[-1]
    assert v[first : last + 1].min() > 0.5 * nominal
    # The drive itself: its position grows every 10 ms SYNC in that stretch.
    feed = fly.positions[first : last + 1, m.axes - 1]
    assert (np.diff(feed[::10]) > 0).all()


def test_enable_false_never_moves_the_arm(tmp_path):
    rng = np.random.default_rng(7)
    log = [
        teleop.Command(t=k * PERIOD, yaw=y, pitch=p, feed=f, enable=False, aim=bool(k % 2))
        for k, (y, p, f) in enumerate(rng.uniform(-1, 1, (40, 3)))
    ]
    history = tmp_path / "h.db"
    fly = Fly(log, history=history)
    assert fly.result.exit_code == 0 and fly.result.moves == 0
    assert (fly.positions == fly.positions[0]).all()  # not one count, any axis, any cycle
    assert [s for (s,) in sqlite3.connect(history).execute("SELECT step FROM steps")] == [0]


def test_dead_man_release_mid_move_halts():
    log = script((1.5, 0, 0, 1.0), (1.5, 0, 0, 1.0, False))
    fly = Fly(log)
    r = fly.result
    assert r.exit_code == 0 and r.moves == 30
    assert [e.kind for e in r.flown.events] == ["released"]
    # The period it is released (t = 1.5 s after the drives stream) the stream brakes: the feed
    # axis is at rest within a few periods and stays there, short of where the flight was going.
    v = np.abs(fly.velocity)
    moving = np.flatnonzero(v > 0)
    stop = moving[-1]
    start = np.flatnonzero(fly.velocity > 0)[0]
    assert (stop - start) * 1e-3 < 1.5 + 4 * PERIOD  # halted within a few periods of the release
    feed = fly.positions[:, fly.m.axes - 1]
    assert (feed[stop + 50 :] == feed[-1]).all()
    assert feed[-1] <= r.flown.targets[-1][fly.m.axes - 1] + 10


class _Unplugged:
    """A live source that is fine for ``periods`` polls and then gone (a pad pulled out)."""

    def __init__(self, periods: int):
        self.left = periods

    def poll(self, now: float):
        if self.left == 0:
            raise teleop.InputLost("input device: No such device")
        self.left -= 1
        return teleop.Command(t=now, feed=1.0, enable=True)


def test_a_lost_input_halts_and_exits_5(tmp_path):
    history = tmp_path / "h.db"
    fly = Fly(_Unplugged(20), history=history)
    r = fly.result
    assert r.end == "input_lost" and r.exit_code == EXIT_INPUT_LOST == 5
    assert "No such device" in r.why
    assert r.moves == 20
    db = sqlite3.connect(history)
    kinds = [k for (k,) in db.execute("SELECT kind FROM events")]
    assert "teleop_input_lost" in kinds
    assert fly.result.run.completed  # at rest, disarmed


def test_serpentine_teleop_simulate_cli(tmp_path, capsys):
    path = tmp_path / "fig22.jsonl"
    teleop.write_input_log(path, FIG22)
    history, record = tmp_path / "h.db", tmp_path / "rec.jsonl"
    code = main(
        ["teleop", "--simulate", "--input", str(path), "--history", str(history), "--record", str(record)]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "the dead-man (enable) was released" in out and "teleop completed: the input log ended" in out
    # The record replays to the same steps.
    m = Manipulator.prototype()
    assert np.array_equal(teleop.replay(m, record).targets, teleop.replay(m, path).targets)


def test_serpentine_teleop_refuses_drives_without_csp(tmp_path):
    """Online waypoints need cyclic synchronous position: profile-only drives fail the bring-up."""
    m = Manipulator.prototype()
    network = scan.SimulatedNetwork.for_manipulator(m)
    try:
        runner = TeleopRunner(
            m,
            network.host_bus(),
            script((0.5, 0, 0, 1.0)),
            clock=network.clock(),
            simulated=True,
            handle_signals=False,
        )
        r = runner.run()
    finally:
        network.close()
    assert not r.run.completed and r.exit_code != 0
    assert "cyclic synchronous position" in r.run.reason


@pytest.mark.parametrize("argv", [["--period-ms", "5"], ["--sync-ms", "20", "--period-ms", "10"]])
def test_a_period_shorter_than_the_sync_is_a_usage_error(tmp_path, capsys, argv):
    path = tmp_path / "a.jsonl"
    teleop.write_input_log(path, script((0.2, 0, 0, 1.0)))
    assert main(["teleop", "--simulate", "--input", str(path), *argv]) == 2
    assert "expected at least one set-point per operator period" in capsys.readouterr().err


def test_the_same_frames_and_history_as_serpentine_can_teleop(tmp_path):
    """DESIGN §5a replay: one input log through ``serpentine-can teleop --dry-run`` and through
    this runner on the same simulated drives gives the same CAN frames, byte for byte, and the
    same history rows."""
    from test_serpentine_can import CAN, read_history

    if CAN is None:
        pytest.skip("serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)")
    import subprocess

    log = script((0.5, 0, 0, 1.0), (1.0, 0.6, -0.4, 1.0), (0.3, 0, 0, 0, False), (0.5, 0, 0, -1.0))
    path = tmp_path / "input.jsonl"
    teleop.write_input_log(path, log)
    exe_log, exe_db = tmp_path / "exe.log", tmp_path / "exe.sqlite"
    done = subprocess.run(
        [CAN, "teleop", "--input", str(path), "--dry-run", str(exe_log), "--history", str(exe_db)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    py_db = tmp_path / "py.sqlite"
    fly = Fly(path, history=py_db, record_frames=True)
    assert fly.result.exit_code == 0, fly.result.summary_lines()
    theirs = [r.frame for r in scan.read_log(exe_log, format="candump")]
    ours = [f for _, f in fly.runner.sent_frames()]
    first = next((i for i, (a, b) in enumerate(zip(ours, theirs, strict=False)) if a != b), None)
    assert first is None, f"frame {first}: Python {ours[first]!r}, serpentine-can {theirs[first]!r}"
    assert len(ours) == len(theirs)
    (py_meta, py_steps), (exe_meta, exe_steps) = read_history(py_db), read_history(exe_db)
    assert py_steps.keys() == exe_steps.keys()
    for step, row in py_steps.items():
        theirs = exe_steps[step]
        assert row["base_mm"] == theirs["base_mm"] and row["targets"] == theirs["targets"], step
        # The joint angles as each face reads them off the same arrangement (to the last bits).
        np.testing.assert_allclose(row["angles"], theirs["angles"], rtol=0, atol=1e-12)
    for key in ("session", "teleop_reach", "plan_text", "plan_sha256", "dry_run"):
        assert py_meta[key] == exe_meta[key], key


def test_serpentine_can_retract_takes_a_python_session_back(tmp_path):
    """The history of a Python session is serpentine-can's teleop history: retract flies it back."""
    from test_serpentine_can import CAN

    if CAN is None:
        pytest.skip("serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)")
    import subprocess

    history = tmp_path / "h.db"
    fly = Fly(script((0.5, 0, 0, 1.0), (1.0, 0, 1.0, 1.0)), history=history)
    assert fly.result.exit_code == 0 and fly.result.top == fly.result.moves > 0
    done = subprocess.run(
        [CAN, "retract", "--history", str(history), "--dry-run", str(tmp_path / "back.log")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert f"retract completed: steps 0..{fly.result.top} done" in done.stderr
    assert [s for (s,) in sqlite3.connect(history).execute("SELECT step FROM steps")] == [0]


def test_an_empty_log_is_refused(tmp_path, capsys):
    path = tmp_path / "empty.jsonl"
    path.write_text("")
    assert main(["teleop", "--simulate", "--input", str(path)]) == 1  # as serpentine-can teleop
    assert "holds no sample" in capsys.readouterr().err


def test_a_session_takes_over_a_history_that_holds_only_its_start(tmp_path):
    history = tmp_path / "h.db"
    assert Fly(script((0.3, 0, 0, 1.0, False)), history=history).result.moves == 0  # row 0 only
    log = script((0.5, 0, 0, 1.0))
    again = Fly(log, history=history).result
    moves = len(teleop.replay(Manipulator.prototype(), log).arrangements) - 1
    assert again.exit_code == 0 and again.moves == moves > 0
    assert [s for (s,) in sqlite3.connect(history).execute("SELECT step FROM steps")] == list(
        range(moves + 1)
    )
    # A dry run's history is not the arm's: a session on real drives refuses it before it moves.
    start = tmp_path / "start.db"
    Fly(script((0.3, 0, 0, 1.0, False)), history=start)
    m = Manipulator.prototype()
    network = scan.SimulatedNetwork.for_manipulator(m, supported_modes=scan.CSP_DRIVE_MODES)
    try:
        runner = TeleopRunner(
            m,
            network.host_bus(),
            script((0.3, 0, 0, 1.0)),
            clock=network.clock(),
            history=start,
            handle_signals=False,
        )
        with pytest.raises(scan.HistoryError, match="was written by a dry run"):
            runner.run()
    finally:
        network.close()
    assert [s for (s,) in sqlite3.connect(start).execute("SELECT step FROM steps")] == [0]  # kept


def test_an_error_in_the_operators_loop_quick_stops_the_arm_and_is_raised():
    def on_period(result, arrangement, command):
        if result.time > 0.5:
            raise RuntimeError("a bug in the status display")

    with pytest.raises(RuntimeError, match="a bug in the status display"):
        Fly(script((2.0, 0, 0, 1.0)), on_period=on_period)


def test_the_step_limit_ends_the_session_at_rest(tmp_path):
    history = tmp_path / "h.db"
    r = Fly(script((1.0, 0, 0, 1.0)), history=history, max_steps=5).result
    assert r.end == "step_limit" and r.exit_code == 0 and r.moves == 5
    assert "step limit" in r.why
    assert [s for (s,) in sqlite3.connect(history).execute("SELECT step FROM steps")] == list(range(6))
    with pytest.raises(ValueError, match="max_steps: expected a whole number >= 1"):
        Fly(script((0.1, 0, 0, 1.0)), max_steps=0)

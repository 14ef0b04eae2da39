"""Manual navigation from Python: the input log, serpentine.teleop.replay (no bus) and
``serpentine teleop --simulate`` on the simulated drives with a history."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from serpentine import _core, teleop
from serpentine.cli import main
from serpentine.errors import InputError
from serpentine.manipulator import Manipulator

PERIOD = 0.05


def script(*phases):
    """Commands, one per period at t = k * PERIOD: phases of (seconds, yaw, pitch, feed[, enable[, aim]])."""
    out = []
    for seconds, yaw, pitch, feed, *rest in phases:
        enable = rest[0] if rest else True
        aim = rest[1] if len(rest) > 1 else False
        for _ in range(round(seconds / PERIOD)):
            out.append(
                teleop.Command(t=len(out) * PERIOD, yaw=yaw, pitch=pitch, feed=feed, enable=enable, aim=aim)
            )
    return out


FIG22 = ((1.0, 0, 0, 1.0), (8.0, 0, 1.0, 1.0), (16.0, 0, -1.0, 1.0), (2.0, 0, 0, 1.0), (30.0, 0, 0, -1.0))


def check_every_arrangement(m: Manipulator, arrangements) -> None:
    """The planner's invariants that an arrangement shows: angles within limits, base on the rail
    within the stroke, link lengths exact, the joints where the angles put them."""
    from serpentine.kinematics import forward_kinematics

    for a in arrangements:
        assert _core.check_limits(m.model, a.angles) is None
        assert 0.0 <= a.base <= m.rail_stroke + 1e-9
        assert a.joints[0, 0] == pytest.approx(0.0, abs=1e-9)
        assert a.joints[0, 1] == pytest.approx(a.base, abs=1e-9)
        np.testing.assert_allclose(np.linalg.norm(np.diff(a.joints, axis=0), axis=1), m.length, atol=1e-9)
        np.testing.assert_allclose(forward_kinematics(m, a.angles, a.base), a.joints, atol=1e-9)


def test_input_log_round_trip(tmp_path):
    commands = script((0.2, 0.5, -0.25, 1.0), (0.1, 0, 0, 0, False))
    commands[1].aim = True
    path = tmp_path / "in.jsonl"
    teleop.write_input_log(path, commands)
    back = teleop.read_input_log(path)
    assert [teleop.format_input_log([c]) for c in back] == [teleop.format_input_log([c]) for c in commands]
    assert back[1].aim and not back[2].aim


@pytest.mark.parametrize(
    ("line", "words"),
    [
        (
            '{"t": 0.1, "yaw": 2, "pitch": 0, "feed": 0, "enable": true}',
            'line 2: key "yaw" = 2: expected a number in [-1, 1]',
        ),
        ('{"t": 0.1, "yaw": 0, "pitch": 0, "feed": 0}', 'line 2: key "enable" is missing'),
        (
            '{"t": 0.1, "yaw": 0, "pitch": 0, "feed": 0, "enable": true, "x": 1}',
            'key "x" is not an input-log key',
        ),
        ("not json", "line 2: not JSON"),
    ],
)
def test_bad_lines_are_refused_with_line_and_key(line, words):
    text = '{"t": 0, "yaw": 0, "pitch": 0, "feed": 0, "enable": true}\n' + line + "\n"
    with pytest.raises(InputError, match=None) as info:
        teleop.parse_input_log(text, "log.jsonl")
    assert words in str(info.value)
    assert str(info.value).startswith("log.jsonl line 2: ")


def test_replay_advances_at_the_feed_rate():
    m = Manipulator.prototype()
    flown = teleop.replay(m, script((2.0, 0, 0, 1.0)))
    # The last sample acts until it goes stale, two periods after its t.
    assert len(flown.arrangements) == 43 and flown.periods == 42
    assert flown.arrangements[-1].base == pytest.approx(42.0, abs=1e-9)
    assert flown.times[1] == pytest.approx(PERIOD)
    check_every_arrangement(m, flown.arrangements)


def test_fig22_bend_up_then_down_then_retreat_to_the_start():
    m = Manipulator.prototype()
    flown = teleop.replay(m, script(*FIG22))
    check_every_arrangement(m, flown.arrangements)
    tips = np.array([a.tip for a in flown.arrangements])
    top = int(tips[:, 2].argmax())
    assert tips[top, 2] > 20.0
    assert tips[:top, 2].min() > -1e-6  # up first ...
    assert tips[top:, 2].min() < tips[top, 2] - 20.0  # ... then down
    # Retreat to the start: the planner's history is back to its first entry, the arm straight.
    assert flown.history_size == 1
    np.testing.assert_allclose(flown.arrangements[-1].joints, flown.arrangements[0].joints, atol=1e-9)
    assert flown.events[-1].kind == "refused" and "cannot retract" in flown.events[-1].message
    # Every axis move of a period within what its drive's velocity allows in the period.
    from serpentine.plan import drive_limits

    moves = np.abs(np.diff(flown.targets, axis=0))
    assert (moves <= drive_limits(m).max_velocity * PERIOD).all()


def test_into_a_joint_limit_and_out_again():
    m = Manipulator.prototype()
    sharp = teleop.Rates(turn_rate_deg_s=10.0)
    log = script((1.0, 0, 0, 1.0), (20.0, 1.0, 0, 1.0), (2.0, -1.0, 0, 1.0))
    flown = teleop.replay(m, log, rates=sharp)
    check_every_arrangement(m, flown.arrangements)
    refused = [e for e in flown.events if e.kind == "refused"]
    assert refused and "beyond its limit" in refused[0].message
    # Held while refused: no move between the first refusal and the turn back ...
    assert all(e.moves == refused[0].moves for e in refused)
    # ... then out: turning back moves again.
    assert len(flown.arrangements) - 1 > refused[0].moves + 10


def test_dead_man_release_mid_move_and_nothing_moves_while_released():
    m = Manipulator.prototype()
    log = script(
        (1.0, 0.2, 0.1, 1.0), (1.0, 0.5, 0.5, 1.0, False), (1.0, 0, 0, -1.0, False), (0.5, 0, 0, 1.0)
    )
    flown = teleop.replay(m, log)
    assert [e.kind for e in flown.events] == ["released"]
    assert flown.events[0].time == pytest.approx(1.0) and flown.events[0].moves == 20
    assert len(flown.arrangements) == 1 + 20 + 12  # nothing during the 40 released periods


def test_never_moves_while_enable_is_false():
    rng = np.random.default_rng(3)
    log = [
        teleop.Command(t=k * PERIOD, yaw=y, pitch=p, feed=f, enable=False, aim=bool(k % 2))
        for k, (y, p, f) in enumerate(rng.uniform(-1, 1, (300, 3)))
    ]
    flown = teleop.replay(Manipulator.prototype(), log)
    assert len(flown.arrangements) == 1 and flown.events == []


def test_stale_input_halts_until_fresh():
    log = script((0.5, 0, 0, 1.0))
    log.append(teleop.Command(t=0.45 + 0.3, feed=1.0, enable=True))  # 6 periods without a sample
    flown = teleop.replay(Manipulator.prototype(), log)
    assert [e.kind for e in flown.events] == ["stale"]
    assert flown.events[0].time == pytest.approx(0.6)
    assert len(flown.arrangements) == 1 + 12 + 3


def test_a_recording_replays_to_the_same_steps(tmp_path):
    m = Manipulator.prototype()
    log = script((1.0, 0, 0, 1.0), (2.0, 0.6, -0.4, 0.7), (1.0, 0, 0, -0.5), (1.0, 0, 0.5, 0, True, True))
    log.append(teleop.Command(t=log[-1].t + 0.22, feed=0.3, enable=True))  # a gap: stale periods
    first = teleop.replay(m, log)
    teleop.write_input_log(tmp_path / "rec.jsonl", first.samples)
    second = teleop.replay(m, tmp_path / "rec.jsonl")
    assert len(first.arrangements) == len(second.arrangements)
    for a, b in zip(first.arrangements, second.arrangements, strict=True):
        assert np.array_equal(a.joints, b.joints)
    assert np.array_equal(first.targets, second.targets)


def test_rates_beyond_the_feed_drive_are_refused():
    with pytest.raises(InputError, match="tip_speed = 80 mm/s: expected > 0 and at most the feed drive's 50"):
        teleop.replay(
            Manipulator.prototype(), script((0.1, 0, 0, 1)), rates=teleop.Rates(tip_speed_mm_s=80.0)
        )


def test_serpentine_teleop_simulate_flies_fig22_into_the_history(tmp_path, capsys):
    m = Manipulator.prototype()
    # A short Fig. 22 (the whole one is the gtest's and the replay test's): advance, up, down, retreat.
    log = script(
        (0.5, 0, 0, 1.0), (1.0, 0, 1.0, 1.0), (1.0, 0, -1.0, 1.0), (1.0, 0, 0, 0, False), (3.0, 0, 0, -1.0)
    )
    path = tmp_path / "fig22.jsonl"
    teleop.write_input_log(path, log)
    history = tmp_path / "h.db"
    record = tmp_path / "rec.jsonl"
    code = main(
        ["teleop", "--simulate", "--input", str(path), "--history", str(history), "--record", str(record)]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "teleop: " in out and "the dead-man (enable) was released" in out
    db = sqlite3.connect(history)
    steps = db.execute("SELECT COUNT(*) FROM steps").fetchone()[0]
    flown = teleop.replay(m, log)
    assert steps == flown.history_size  # row j = the planner's history entry j (retreated to the start)
    limit = float(m.yaw_limit[0])
    worst = db.execute("SELECT MAX(ABS(alpha_rad)), MAX(ABS(theta_rad)) FROM step_joints").fetchone()
    assert max(worst) <= limit + 1e-12
    kinds = [k for (k,) in db.execute("SELECT kind FROM events")]
    assert "teleop_released" in kinds and "teleop_refused" in kinds  # the retreat ends at the start
    assert teleop.read_input_log(record)[0].t == 0.0


def test_serpentine_teleop_refuses_a_bad_log(tmp_path, capsys):
    path = tmp_path / "bad.jsonl"
    path.write_text('{"t": 0, "yaw": 0, "pitch": 0, "feed": 3, "enable": true}\n')
    assert main(["teleop", "--simulate", "--input", str(path)]) == 1
    assert 'line 1: key "feed" = 3: expected a number in [-1, 1]' in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:  # neither --simulate nor --bus
        main(["teleop", "--input", str(path)])
    assert usage.value.code == 2


def _js(value: int, kind: int, number: int) -> bytes:
    import struct

    return struct.pack("=IhBB", 0, value, kind, number)  # struct js_event, native byte order


class _Clock:
    """A simulated clock for fly_live: sleep moves it on."""

    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds


def test_a_gamepad_on_a_pipe_flies_live_and_a_closed_pipe_ends_the_session():
    import os

    read, write = os.pipe()
    source = teleop.DeviceSource(read, "js")
    # RB held (enable) and the right stick full up (advance), as the js driver reports them.
    os.write(write, _js(1, 0x81, 5) + _js(-32767, 0x02, 4))
    clock = _Clock()
    seen = []

    def on_period(result, arrangement):
        seen.append(result)
        if len(seen) == 5:
            os.write(write, _js(0, 0x01, 5)[:5])  # half a record: applied once the rest comes
        if len(seen) == 6:
            os.write(write, _js(0, 0x01, 5)[5:])  # RB released
        if len(seen) == 8:
            os.close(write)  # unplugged

    flown = teleop.fly_live(
        Manipulator.prototype(), source, clock=clock, sleep=clock.sleep, on_period=on_period
    )
    source.close()
    assert [e.kind for e in flown.events] == ["released", "input_lost"]
    assert len(flown.arrangements) == 1 + 6  # moved until the release took effect
    assert flown.arrangements[-1].base == pytest.approx(6.0, abs=1e-3)  # the stick reads 0.99997
    assert flown.events[-1].time == pytest.approx(8 * PERIOD)
    assert flown.samples[0].enable and flown.samples[0].feed == pytest.approx(1.0, abs=1e-4)
    # The session's samples are its input log: replayed, the same moves.
    again = teleop.replay(Manipulator.prototype(), flown.samples)
    assert len(again.arrangements) == len(flown.arrangements)


def test_serpentine_teleop_flies_a_gamepad_live_until_it_is_gone(tmp_path, capsys):
    import os
    import threading

    fifo = tmp_path / "js0"
    os.mkfifo(fifo)
    history = tmp_path / "h.db"
    # The device: enable and full feed, then unplugged 1.5 s later (the only writer closes).
    pad = os.open(fifo, os.O_RDWR)  # Linux opens a FIFO read-write without waiting
    os.write(pad, _js(1, 0x81, 5) + _js(-32767, 0x82, 4))
    unplug = threading.Timer(1.5, os.close, (pad,))
    unplug.start()
    code = main(["teleop", "--simulate", "--input", f"js:{fifo}", "--history", str(history)])
    unplug.join()
    captured = capsys.readouterr()
    assert code == 5, captured.err  # the input is gone: the arm halted
    assert "input lost" in captured.err
    moves = sqlite3.connect(history).execute("SELECT COUNT(*) FROM steps").fetchone()[0] - 1
    assert moves >= 1  # it moved while the pad was there


def test_serpentine_teleop_refuses_a_missing_device(capsys):
    assert main(["teleop", "--simulate", "--input", "js:/nonexistent/js0"]) == 1
    assert "cannot open /nonexistent/js0" in capsys.readouterr().err

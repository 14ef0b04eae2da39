"""serpentine-can teleop end to end: scripted input logs flown against simulated drives
(serpentine-can-sim) over socketpair(AF_UNIX, SOCK_SEQPACKET) fds in cyclic synchronous
position, the history read back with sqlite3: advance, bend up then down while advancing (the
paper's Fig. 22), into a joint limit and out, retreat to the start, the dead-man released
mid-move, stale input and a closed pipe, kill -9 mid-session then retract, the same log giving
the same frames, and an arm that never moves while enable is false.

The executables come from ``$SERPENTINE_CAN_BIN_DIR`` or the PATH, as in test_serpentine_can.py.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import sqlite3
import subprocess
import threading
import time

import pytest

from test_serpentine_can import CAN, SIM, read_history

pytestmark = pytest.mark.skipif(
    not (CAN and SIM), reason="serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)"
)

TIMING = ["--heartbeat-ms", "200", "--sdo-timeout-ms", "300", "--pdo-timeout-ms", "300"]
LIMIT = math.radians(30.0)  # the prototype's joint limit


def log_lines(samples) -> str:
    """JSON lines of (t, yaw, pitch, feed, enable) tuples."""
    return "".join(
        json.dumps({"t": round(t, 6), "yaw": y, "pitch": p, "feed": f, "enable": e}) + "\n"
        for t, y, p, f, e in samples
    )


def segments(*parts, period=0.05):
    """Samples from (periods, yaw, pitch, feed, enable) parts, one per period."""
    out, k = [], 0
    for n, y, p, f, e in parts:
        for _ in range(n):
            out.append((k * period, y, p, f, e))
            k += 1
    return out


@pytest.fixture(scope="module")
def start_plan(tmp_path_factory):
    """The one-step plan of the straight arm at base 0 (the drives of the simulator), as a teleop
    history stores it."""
    d = tmp_path_factory.mktemp("start")
    log = d / "still.jsonl"
    log.write_text(log_lines(segments((2, 0, 0, 0, False))))
    history = d / "h.sqlite"
    r = subprocess.run(
        [CAN, "teleop", "--input", str(log), "--dry-run", str(d / "f.log"), "--history", str(history)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    meta, _ = read_history(history)
    path = d / "start.plan"
    path.write_text(meta["plan_text"])
    return path


def fly(start_plan, tmp_path, log_text, *args, history=None, input_path=None, on_line=None):
    """serpentine-can teleop over a socketpair against serpentine-can-sim; (exit, stderr, report,
    history path)."""
    path = input_path or tmp_path / "input.jsonl"
    if input_path is None:
        path.write_text(log_text)
    history = history or tmp_path / "history.sqlite"
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    report = tmp_path / "report.json"
    sim = subprocess.Popen(
        [SIM, "--plan", str(start_plan), "--fd", str(b.fileno()), "--report", str(report)]
        + ["--linger-ms", "300"],
        pass_fds=[b.fileno()],
    )
    b.close()
    try:
        host = subprocess.Popen(
            [CAN, "teleop", "--input", str(path), "--bus", f"fd:{a.fileno()}", "--history", str(history)]
            + TIMING
            + list(args),
            pass_fds=[a.fileno()],
            stderr=subprocess.PIPE,
            text=True,
        )
        lines = []
        for line in host.stderr:
            lines.append(line)
            if on_line:
                on_line(line, host)
        host.wait(timeout=60)
    finally:
        a.close()
    assert sim.wait(timeout=30) == 0
    return host.returncode, "".join(lines), json.loads(report.read_text()), history


def events(history):
    con = sqlite3.connect(history)
    try:
        return con.execute("SELECT kind, step, detail FROM events ORDER BY id").fetchall()
    finally:
        con.close()


def assert_within_limits(steps):
    for k, row in steps.items():
        for alpha, theta in row["angles"]:
            assert abs(alpha) <= LIMIT + 1e-9 and abs(theta) <= LIMIT + 1e-9, (k, alpha, theta)


def test_advance_then_bend_up_and_down_while_advancing(start_plan, tmp_path):
    """The paper's Fig. 22: advance straight, bend the tip up, then down, still advancing."""
    log = log_lines(segments((20, 0, 0, 1, True), (20, 0, 0.8, 1, True), (20, 0, -0.8, 1, True)))
    code, stderr, report, history = fly(start_plan, tmp_path, log)
    assert code == 0, stderr
    assert "teleop completed: the input log ended" in stderr
    meta, steps = read_history(history)
    assert meta["session"] == "teleop" and meta["dry_run"] == "0"
    assert sorted(steps) == list(range(len(steps))) and len(steps) == 63  # 60 samples + 2 stale + start
    assert 55.0 < steps[62]["base_mm"] <= 62.0  # 1 mm of tip travel per period at full feed
    assert_within_limits(steps)
    # The bend went up and came back down: the distal joint's pitch rose then fell.
    thetas = [steps[k]["angles"][-1][1] for k in sorted(steps)]
    peak = max(range(len(thetas)), key=lambda k: abs(thetas[k]))
    assert 20 < peak < 62 and thetas[peak] > 0.01 and thetas[-1] < thetas[peak] - 0.005, thetas
    # The drives stand where the last row says.
    for d in report["drives"]:
        assert not d["moving"]
        assert abs(d["position"] - steps[62]["targets"][d["axis"]]) <= 10, d


def test_into_a_joint_limit_and_out_again(start_plan, tmp_path):
    # At 8 deg/s of turn the held stick asks for a tighter arc than the joints allow.
    log = log_lines(segments((150, 0, 1, 1, True), (40, 0, -1, 1, True)))
    code, stderr, _, history = fly(start_plan, tmp_path, log, "--turn-rate", "8")
    assert code == 0, stderr
    refused = [e for e in events(history) if e[0] == "teleop_refused"]
    assert refused, stderr
    assert "beyond its limit" in refused[0][2] and "the arm holds" in refused[0][2]
    _, steps = read_history(history)
    assert_within_limits(steps)
    last_refusal = max(e[1] for e in refused)
    assert max(steps) > last_refusal + 10  # steered out of it: the arm advanced again


def test_retreat_to_the_start(start_plan, tmp_path):
    log = log_lines(segments((20, 0.5, 0.3, 1, True), (45, 0, 0, -1, True)))
    code, stderr, report, history = fly(start_plan, tmp_path, log)
    assert code == 0, stderr
    _, steps = read_history(history)
    assert sorted(steps) == [0]  # every row retracted
    start = steps[0]["targets"]
    for d in report["drives"]:
        assert abs(d["position"] - start[d["axis"]]) <= 10, d


def test_the_dead_man_released_mid_move_halts_and_nothing_moves_while_released(start_plan, tmp_path):
    log = log_lines(segments((20, 0, 0, 1, True), (30, 0, 0.5, 1, False)))
    code, stderr, report, history = fly(start_plan, tmp_path, log)
    assert code == 0, stderr
    assert "the dead-man (enable) was released: the arm halts" in stderr
    released = [e for e in events(history) if e[0] == "teleop_released"]
    assert len(released) == 1
    _, steps = read_history(history)
    assert max(steps) <= 20  # nothing was taken while released (feed and pitch were held)
    # Halted within the braking distance of the path: at most a couple of waypoints past.
    top = steps[max(steps)]["targets"]
    feed = max(d["axis"] for d in report["drives"])
    moved = abs(report["drives"][feed]["position"] - top[feed])
    assert moved <= 3 * (steps[2]["targets"][feed] - steps[1]["targets"][feed]), (moved, stderr)


def test_enable_false_throughout_never_moves_the_arm(start_plan, tmp_path):
    log = log_lines(segments((30, 1, 1, 1, False)))
    code, stderr, report, history = fly(start_plan, tmp_path, log)
    assert code == 0, stderr
    _, steps = read_history(history)
    assert sorted(steps) == [0]
    for d in report["drives"]:
        assert d["position"] == steps[0]["targets"][d["axis"]] and not d["moving"], d


def test_stale_input_halts_and_a_closed_pipe_ends_the_session(start_plan, tmp_path):
    fifo = tmp_path / "input.fifo"
    os.mkfifo(fifo)
    line = json.dumps({"t": 0, "yaw": 0, "pitch": 0, "feed": 1, "enable": True}) + "\n"

    def writer():
        with open(fifo, "w") as out:
            for _ in range(20):
                out.write(line)
                out.flush()
                time.sleep(0.05)
            time.sleep(0.5)  # silent for ten periods: stale
            for _ in range(10):
                out.write(line)
                out.flush()
                time.sleep(0.05)
        # closed: the input is gone

    t = threading.Thread(target=writer)
    t.start()
    code, stderr, report, history = fly(start_plan, tmp_path, "", input_path=fifo)
    t.join()
    assert code == 5, stderr
    assert "no input for more than two periods: the arm halts" in stderr
    assert "the pipe was closed" in stderr
    kinds = [e[0] for e in events(history)]
    assert "teleop_stale" in kinds and "teleop_input_lost" in kinds
    _, steps = read_history(history)
    assert len(steps) > 20  # it went on after the stale pause
    for d in report["drives"]:
        assert not d["moving"], d


def test_kill_9_mid_session_then_retract(start_plan, tmp_path):
    sock = tmp_path / "sim.sock"
    report = tmp_path / "report.json"
    sim = subprocess.Popen(
        [SIM, "--plan", str(start_plan), "--listen", str(sock), "--report", str(report), "--sessions", "2"]
    )
    for _ in range(200):
        if sock.exists():
            break
        time.sleep(0.01)
    history = tmp_path / "history.sqlite"
    log = tmp_path / "input.jsonl"
    log.write_text(log_lines(segments((200, 0.4, 0.4, 1, True))))

    def session(command, kill_after):
        conn = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        conn.connect(str(sock))
        host = subprocess.Popen(
            [CAN, *command, "--bus", f"fd:{conn.fileno()}", "--history", str(history), *TIMING],
            pass_fds=[conn.fileno()],
            stderr=subprocess.PIPE,
            text=True,
        )
        lines = []
        for line in host.stderr:
            lines.append(line)
            if kill_after and kill_after in line:
                time.sleep(2.0)  # mid-session: some 30 waypoints on
                host.kill()
        host.wait(timeout=60)
        conn.close()
        return host.returncode, "".join(lines)

    code, stderr = session(["teleop", "--input", str(log)], "teleop on")
    assert code == -signal.SIGKILL, stderr
    _, steps = read_history(history)
    assert sorted(steps) == list(range(len(steps))) and len(steps) >= 30
    code, stderr = session(["retract"], None)
    assert code == 0, stderr
    assert "retract completed" in stderr
    assert sim.wait(timeout=30) == 0
    _, steps = read_history(history)
    assert sorted(steps) == [0]
    for d in json.loads(report.read_text())["drives"]:
        assert abs(d["position"] - steps[0]["targets"][d["axis"]]) <= 10 and not d["moving"], d


def test_the_same_log_gives_the_same_steps_and_frames_and_its_record_replays(tmp_path):
    log = tmp_path / "input.jsonl"
    log.write_text(log_lines(segments((15, 0, 0, 1, True), (15, 0.6, -0.4, 1, True), (5, 0, 0, -1, True))))

    def dry(source, name):
        r = subprocess.run(
            [CAN, "teleop", "--input", str(source), "--dry-run", str(tmp_path / f"{name}.log")]
            + ["--history", str(tmp_path / f"{name}.sqlite"), "--record", str(tmp_path / f"{name}.jsonl")],
            capture_output=True,
            text=True,
        )
        assert r.returncode == 0, r.stderr
        return (tmp_path / f"{name}.log").read_text(), read_history(tmp_path / f"{name}.sqlite")[1]

    frames_a, steps_a = dry(log, "a")
    frames_b, steps_b = dry(log, "b")
    assert frames_a == frames_b and steps_a == steps_b
    frames_c, steps_c = dry(tmp_path / "a.jsonl", "c")  # the record flies to the same steps
    assert steps_c == steps_a and frames_c == frames_a


def test_the_quick_stop_button_quick_stops_and_ends_the_session(tmp_path):
    samples = [(k * 0.05, 0, 0, 1, True) for k in range(20)]
    log = tmp_path / "input.jsonl"
    log.write_text(
        log_lines(samples)
        + json.dumps({"t": 1.0, "yaw": 0, "pitch": 0, "feed": 1, "enable": True, "quick_stop": True})
        + "\n"
    )
    history = tmp_path / "h.sqlite"
    r = subprocess.run(
        [CAN, "teleop", "--input", str(log), "--dry-run", str(tmp_path / "f.log"), "--history", str(history)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 143, r.stderr
    assert "quick stop on every axis; 19 of 19 axes confirmed standing still" in r.stderr
    assert "teleop_quick_stop" in [e[0] for e in events(history)]

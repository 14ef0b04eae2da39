"""serpentine-can end to end: the executable against simulated drives (serpentine-can-sim) over
socketpair(AF_UNIX, SOCK_SEQPACKET) fds, its SQLite history read back with the stdlib sqlite3
module, the fault matrix, kill -9 then retract, the dry run and the plan check.

The executables come from ``$SERPENTINE_CAN_BIN_DIR`` or the PATH (``pip install .`` puts them
there); without them the module is skipped.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import socket
import sqlite3
import subprocess
import time

import numpy as np
import pytest


def _find(name: str) -> str | None:
    directory = os.environ.get("SERPENTINE_CAN_BIN_DIR")
    if directory:
        path = os.path.join(directory, name)
        return path if os.access(path, os.X_OK) else None
    return shutil.which(name)


CAN = _find("serpentine-can")
SIM = _find("serpentine-can-sim")
pytestmark = pytest.mark.skipif(
    not (CAN and SIM), reason="serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)"
)

# Shared test machines stall processes for up to ~100 ms; these margins keep the detection of
# every fault while tolerating that (a drive's heartbeat is missing after 500 ms).
TIMING = [
    "--heartbeat-ms", "200",
    "--sdo-timeout-ms", "300",
    "--pdo-timeout-ms", "300",
    "--step-margin-ms", "300",
    "--tx-deadline-ms", "100",
]  # fmt: skip
STEPS = 6  # the start and five steps of the helix (~1.5 s of motion)
QUICK_STOP = 0x0002
HALT = 0x0100


def read_history(path) -> tuple[dict, dict]:
    """The history file: its meta rows, and per recorded step its base, targets and angles.

    Schema (version 1): ``meta(key, value)``; ``steps(step, time_unix_s, elapsed_s, duration_s,
    base_mm)``; ``step_axes(step, axis, node_id, target, velocity, acceleration)``;
    ``step_joints(step, joint, alpha_rad, theta_rad)``; ``events(id, time_unix_s, kind, step,
    detail)``.
    """
    con = sqlite3.connect(path)
    try:
        meta = dict(con.execute("SELECT key, value FROM meta"))
        steps = {}
        for step, base in con.execute("SELECT step, base_mm FROM steps ORDER BY step").fetchall():
            targets = [
                t
                for (t,) in con.execute("SELECT target FROM step_axes WHERE step = ? ORDER BY axis", (step,))
            ]
            angles = con.execute(
                "SELECT alpha_rad, theta_rad FROM step_joints WHERE step = ? ORDER BY joint", (step,)
            ).fetchall()
            steps[step] = {"base_mm": base, "targets": targets, "angles": angles}
        return meta, steps
    finally:
        con.close()


@pytest.fixture(scope="module")
def helix(tmp_path_factory):
    from serpentine import plan, scenarios

    s = scenarios.get("helix")
    _, arrangements = s.run()
    path = tmp_path_factory.mktemp("plan") / "helix.plan"
    # Stop-and-go: these tests check what happens step by step (the controller's continuous mode
    # has its own fault matrix in gtest ControllerCspFaults, and test_runner_continuous.py).
    written = plan.write_plan(path, s.manipulator, arrangements[:STEPS], motion="stop_and_go")
    return path, written


@pytest.fixture(scope="module")
def continuous_helix(tmp_path_factory):
    from serpentine import plan, scenarios

    s = scenarios.get("helix")
    _, arrangements = s.run()
    path = tmp_path_factory.mktemp("plan") / "helix-continuous.plan"
    return path, plan.write_plan(path, s.manipulator, arrangements[:STEPS])


def completed_steps(stderr: str) -> list[int]:
    return [int(k) for k in re.findall(r"step (\d+) completed", stderr)]


def start_sim(plan_path, tmp_path, *extra, fd=None, listen=None):
    report = tmp_path / "report.json"
    where = ["--fd", str(fd)] if fd is not None else ["--listen", str(listen)]
    sim = subprocess.Popen(
        [SIM, "--plan", str(plan_path), *where, "--report", str(report), "--linger-ms", "300", *extra],
        pass_fds=[fd] if fd is not None else [],
    )
    return sim, report


def run_host(command, fd, *args, on_line=None, timeout=30):
    """Runs serpentine-can with the bus on `fd`; `on_line(line, process)` sees every stderr line."""
    host = subprocess.Popen(
        [CAN, *command, "--bus", f"fd:{fd}", *TIMING, *args], pass_fds=[fd], stderr=subprocess.PIPE, text=True
    )
    lines = []
    deadline = time.monotonic() + timeout
    for line in host.stderr:
        lines.append(line)
        if on_line:
            on_line(line, host)
        assert time.monotonic() < deadline, "serpentine-can took too long"
    host.wait(timeout=timeout)
    return host.returncode, "".join(lines)


def run_with_sim(plan_path, tmp_path, sim_args=(), host_args=(), on_line=None):
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sim, report = start_sim(plan_path, tmp_path, *sim_args, fd=b.fileno())
    b.close()
    try:
        history = tmp_path / "history.sqlite"
        code, stderr = run_host(
            ["run", str(plan_path)], a.fileno(), "--history", str(history), *host_args, on_line=on_line
        )
    finally:
        a.close()
    assert sim.wait(timeout=30) == 0
    return code, stderr, json.loads(report.read_text()), history


def assert_standing_still(report, reaction=QUICK_STOP):
    for d in report["drives"]:
        assert not d["moving"], d
        if reaction == HALT:
            assert d["controlword"] & HALT, d
        else:  # quick stop (option code 2 ends in switch on disabled), or the drive stopped itself
            assert (
                d["controlword"] == QUICK_STOP
                or d["state"] in ("fault", "switch on disabled")
                or d["nmt"] != "operational"
            ), d


# ---------------------------------------------------------------------------------------------


def test_helix_runs_with_every_axis_at_every_target(helix, tmp_path):
    path, plan = helix
    code, stderr, report, history = run_with_sim(path, tmp_path)
    assert code == 0, stderr
    assert completed_steps(stderr) == list(range(STEPS))
    # The drives' side: every set-point of the plan arrived, and each found the axis at the last one.
    for d in report["drives"]:
        a = d["axis"]
        column = plan.target[:, a]
        expected = [int(column[0])] + [int(column[k]) for k in range(1, STEPS) if column[k] != column[k - 1]]
        assert d["set_points"] == expected, a
        assert d["arrivals"][1:] == expected[:-1], (
            a
        )  # at each new set-point the axis was at the previous target
        assert d["position"] == int(column[-1]) and not d["moving"]
        assert d["state"] == "operation enabled" and d["nmt"] == "pre-operational"  # disarmed, holding
    meta, steps = read_history(history)
    assert meta["schema"] == "serpentine-history" and meta["schema_version"] == "1"
    assert meta["plan_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert meta["plan_text"] == path.read_text()
    assert sorted(steps) == list(range(STEPS))
    for k, row in steps.items():
        assert row["targets"] == [int(t) for t in plan.target[k]]
        assert row["base_mm"] == pytest.approx(plan.base[k], abs=0)
        np.testing.assert_array_equal(np.array(row["angles"]), plan.angles[k])
    assert re.search(r"overruns", stderr) and re.search(r"per step after the start: [\d.]+ sent", stderr)


FAULTS = [
    # sim fault kind, exit code, words on stderr
    ("heartbeat", 10, "heartbeat missing"),
    ("emcy", 11, "EMCY"),
    ("fault", 12, "drive fault"),
    ("following-error", 13, "following error"),
    ("sdo-abort", 14, "SDO abort"),
    ("sdo-timeout", 15, "SDO timeout"),
    ("bus-off", 16, "bus-off"),
    ("tx-full", 17, "TX queue full"),
    ("reboot", 18, "unexpected boot-up"),
    ("overrun", 19, "step overrun"),
]


@pytest.mark.parametrize("kind, code, words", FAULTS, ids=[f[0] for f in FAULTS])
def test_a_fault_halts_every_axis_and_the_history_holds_the_completed_steps(
    helix, tmp_path, kind, code, words
):
    path, plan = helix
    at_step = 2
    got, stderr, report, history = run_with_sim(path, tmp_path, ["--fault", kind, "--at-step", str(at_step)])
    assert report["fault"]["injected"], report["fault"]
    assert got == code, stderr
    assert f"FAULT ({words}" in stderr or words in stderr, stderr
    assert "reaction: quick stop on every axis" in stderr
    assert_standing_still(report)
    done = completed_steps(stderr)
    assert done == list(range(len(done))) and at_step - 1 <= done[-1] < STEPS - 1, stderr
    _, steps = read_history(history)
    assert sorted(steps) == done
    for k, row in steps.items():
        assert row["targets"] == [int(t) for t in plan.target[k]]


@pytest.mark.parametrize(
    "sig, code",
    [(signal.SIGTERM, 143), (signal.SIGINT, 130), (signal.SIGHUP, 129)],
    ids=["SIGTERM", "SIGINT", "SIGHUP"],
)
def test_a_signal_halts_every_axis_cleanly(helix, tmp_path, sig, code):
    path, _ = helix

    def on_line(line, host):
        if "step 2 completed" in line:
            time.sleep(0.1)  # into step 3
            host.send_signal(sig)

    got, stderr, report, history = run_with_sim(path, tmp_path, on_line=on_line)
    assert got == code, stderr
    assert f"operator stop: {sig.name}" in stderr and "reaction: halt on every axis" in stderr
    assert_standing_still(report, HALT)
    assert all(d["state"] == "operation enabled" for d in report["drives"])  # halted, still holding
    _, steps = read_history(history)
    assert sorted(steps) == completed_steps(stderr) == [0, 1, 2]


def test_kill_9_then_retract_twice_ends_at_the_start(helix, tmp_path):
    path, plan = helix
    sock = tmp_path / "sim.sock"
    sim, report = start_sim(path, tmp_path, "--sessions", "4", listen=sock)
    for _ in range(200):
        if sock.exists():
            break
        time.sleep(0.01)
    history = tmp_path / "history.sqlite"

    def session(command, kill_after):
        conn = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        conn.connect(str(sock))

        def on_line(line, host):
            if kill_after and kill_after in line:
                time.sleep(0.1)  # mid-move
                host.kill()

        try:
            return run_host(command, conn.fileno(), "--history", str(history), on_line=on_line)
        finally:
            conn.close()

    code, stderr = session(["run", str(path)], "step 3 completed")
    assert code == -signal.SIGKILL
    _, steps = read_history(history)
    assert sorted(steps) in ([0, 1, 2, 3], [0, 1, 2, 3, 4]), stderr  # every completed step, nothing else
    for k, row in steps.items():
        assert row["targets"] == [int(t) for t in plan.target[k]]

    # A second crash, in the middle of the retract.
    code, stderr = session(["retract"], "back at step 2")
    assert code == -signal.SIGKILL, stderr
    _, steps = read_history(history)
    assert sorted(steps) in ([0, 1, 2], [0, 1]), stderr

    code, stderr = session(["retract"], None)
    assert code == 0, stderr
    assert "retract completed" in stderr
    _, steps = read_history(history)
    assert sorted(steps) == [0]

    # The history is the arm's: a dry run does not write simulated steps into it ...
    dry = subprocess.run(
        [CAN, "run", str(path), "--dry-run", str(tmp_path / "again.log"), "--history", str(history)],
        capture_output=True,
        text=True,
    )
    assert dry.returncode == 1 and "records the arm's real steps 0..0" in dry.stderr, dry.stderr
    meta, steps = read_history(history)
    assert sorted(steps) == [0] and meta["dry_run"] == "0"
    # ... and the arm is at the start again: the same history runs the plan once more, for real.
    code, stderr = session(["run", str(path), "--steps", "2"], None)
    assert code == 0, stderr
    assert sim.wait(timeout=30) == 0
    _, steps = read_history(history)
    assert sorted(steps) == [0, 1]
    for d in json.loads(report.read_text())["drives"]:
        assert d["position"] == int(plan.target[1, d["axis"]]) and not d["moving"], d


def test_run_refuses_a_history_that_is_not_at_the_start_of_its_plan(helix, tmp_path):
    path, _ = helix
    history = tmp_path / "h.sqlite"

    def dry_run(plan_path, *extra):
        args = [CAN, "run", str(plan_path), "--dry-run", str(tmp_path / "dry.log"), "--history", str(history)]
        return subprocess.run([*args, *extra], capture_output=True, text=True)

    first = dry_run(path)
    assert first.returncode == 0, first.stderr
    again = dry_run(path)
    assert again.returncode == 1 and "retract it first" in again.stderr
    # Only the start left (a run of one step): the same plan may run, another may not.
    history.unlink()
    assert dry_run(path, "--steps", "1").returncode == 0
    assert dry_run(path, "--steps", "2").returncode == 0
    other = tmp_path / "other.plan"
    other.write_text(
        path.read_text().replace("# serpentine motion plan.", "# serpentine motion plan (a copy).")
    )
    history.unlink()
    assert dry_run(path, "--steps", "1").returncode == 0
    refused = dry_run(other)
    assert refused.returncode == 1 and "the start of another plan" in refused.stderr


def host_on_sim(plan_path, tmp_path, command, history, sim_args=(), on_line=None):
    """serpentine-can `command` with `--history history` against a fresh serpentine-can-sim."""
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sim, report = start_sim(plan_path, tmp_path, *sim_args, fd=b.fileno())
    b.close()
    try:
        code, stderr = run_host(command, a.fileno(), "--history", str(history), on_line=on_line)
    finally:
        a.close()
    assert sim.wait(timeout=30) == 0
    return code, stderr, json.loads(report.read_text())


def test_retract_moves_only_from_where_the_history_says_the_arm_stopped(helix, tmp_path):
    path, plan = helix
    history = tmp_path / "h.sqlite"
    code, stderr, _ = host_on_sim(path, tmp_path, ["run", str(path), "--steps", "4"], history)
    assert code == 0 and completed_steps(stderr) == [0, 1, 2, 3], stderr
    # The arm was moved back to the start behind the history's back: no straight line from there.
    code, stderr, report = host_on_sim(path, tmp_path, ["retract"], history, ["--start-step", "0"])
    assert code == 22, stderr
    m = re.search(
        r"retract refused before moving: axis (\d+) \(node \d+\) is at (-?\d+) counts, "
        r"outside the allowed window (-?\d+)\.\.(-?\d+)",
        stderr,
    )
    assert m, stderr
    axis, at, lo, hi = (int(g) for g in m.groups())
    assert at == int(plan.target[0, axis]) and not lo <= at <= hi
    assert lo <= min(plan.target[2:5, axis]) and max(plan.target[2:5, axis]) <= hi
    for d in report["drives"]:  # nothing moved
        assert d["position"] == int(plan.target[0, d["axis"]]) and not d["moving"], d
    _, steps = read_history(history)
    assert sorted(steps) == [0, 1, 2, 3]
    # Where the run stopped: the retract goes.
    code, stderr, report = host_on_sim(path, tmp_path, ["retract"], history, ["--start-step", "3"])
    assert code == 0 and "retract completed" in stderr, stderr
    _, steps = read_history(history)
    assert sorted(steps) == [0]
    for d in report["drives"]:
        assert d["position"] == int(plan.target[0, d["axis"]]), d


def test_a_dry_run_history_is_marked_and_never_taken_for_the_arm(helix, tmp_path):
    path, _ = helix
    history = tmp_path / "dry.sqlite"
    dry = [CAN, "run", str(path), "--dry-run", str(tmp_path / "dry.log"), "--history", str(history)]
    first = subprocess.run(dry, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    meta, steps = read_history(history)
    assert meta["dry_run"] == "1" and sorted(steps) == list(range(STEPS))
    for command in (["run", str(path)], ["retract"]):
        real = subprocess.run(
            [CAN, *command, "--bus", "socketcan:can0", "--history", str(history)],
            capture_output=True,
            text=True,
        )
        assert real.returncode == 1, real.stderr
        assert (
            "was written by a dry run (dry_run=1)" in real.stderr
            and f"refusing to {command[0]}" in real.stderr
        )
    # A dry retract of it is fine.
    back = subprocess.run(
        [CAN, "retract", "--dry-run", str(tmp_path / "back.log"), "--history", str(history)],
        capture_output=True,
        text=True,
    )
    assert back.returncode == 0, back.stderr
    assert sorted(read_history(history)[1]) == [0]


def test_retract_refuses_a_history_with_a_missing_step(helix, tmp_path):
    path, _ = helix
    history = tmp_path / "gap.sqlite"
    dry = [CAN, "run", str(path), "--dry-run", str(tmp_path / "dry.log"), "--history", str(history)]
    assert subprocess.run(dry, capture_output=True, text=True).returncode == 0
    with sqlite3.connect(history) as con:
        for table in ("step_joints", "step_axes", "steps"):
            con.execute(f"DELETE FROM {table} WHERE step = 2")
    result = subprocess.run(
        [CAN, "retract", "--dry-run", str(tmp_path / "back.log"), "--history", str(history)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 1, result.stderr
    assert "step 2 is missing from the history" in result.stderr
    assert sorted(read_history(history)[1]) == [0, 1, 3, 4, 5]


def test_a_second_process_on_the_same_history_is_refused_at_once(helix, tmp_path):
    path, _ = helix
    history = tmp_path / "h.sqlite"
    second = []

    def on_line(line, host):
        if "step 1 completed" in line and not second:
            t = time.monotonic()
            result = subprocess.run(
                [CAN, "retract", "--bus", "socketcan:can0", "--history", str(history)],
                capture_output=True,
                text=True,
            )
            second.append((result, time.monotonic() - t))

    code, stderr, _ = host_on_sim(path, tmp_path, ["run", str(path)], history, on_line=on_line)
    assert code == 0, stderr
    ((result, took),) = second
    assert result.returncode == 1 and "is in use by another process" in result.stderr, result.stderr
    assert took < 1.0


def test_the_python_history_and_the_executable_lock_each_other_out(helix, tmp_path):
    from serpentine import can as scan

    path, _ = helix
    history = tmp_path / "h.sqlite"
    refused = []

    def on_line(line, host):
        if "step 1 completed" in line and not refused:
            try:
                scan.History(history).close()
                refused.append("python opened a history serpentine-can holds")
            except scan.HistoryError as exc:
                refused.append(str(exc))

    code, stderr, _ = host_on_sim(path, tmp_path, ["run", str(path)], history, on_line=on_line)
    assert code == 0, stderr
    assert len(refused) == 1 and "is in use by another process" in refused[0], refused
    retract = [CAN, "retract", "--dry-run", str(tmp_path / "back.log"), "--history", str(history)]
    with scan.History(history):  # and the other way round
        result = subprocess.run(retract, capture_output=True, text=True)
    assert result.returncode == 1 and "is in use by another process" in result.stderr, result.stderr


def test_retract_refuses_a_missing_or_damaged_history_before_moving(helix, tmp_path):
    path, _ = helix
    missing = tmp_path / "missing.sqlite"
    retract = [CAN, "retract", "--dry-run", str(tmp_path / "back.log"), "--history"]
    result = subprocess.run([*retract, str(missing)], capture_output=True, text=True)
    assert result.returncode == 1 and "does not exist" in result.stderr, result.stderr
    assert not missing.exists()
    history = tmp_path / "h.sqlite"
    dry = [CAN, "run", str(path), "--dry-run", str(tmp_path / "dry.log"), "--history", str(history)]
    assert subprocess.run(dry, capture_output=True).returncode == 0
    size = history.stat().st_size
    with history.open("r+b") as f:
        f.seek(4096 * (size // 4096 // 2))
        f.write(b"\x5a" * 4096)
    result = subprocess.run([*retract, str(history)], capture_output=True, text=True)
    assert result.returncode == 1 and "is damaged (SQLite quick_check: " in result.stderr, result.stderr
    assert "retract: the history holds" not in result.stderr  # refused before anything moved


def test_a_closed_stderr_pipe_does_not_kill_the_run(helix, tmp_path):
    path, plan = helix
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sim, report = start_sim(path, tmp_path, fd=b.fileno())
    b.close()
    try:
        host = subprocess.Popen(
            [CAN, "run", str(path), "--bus", f"fd:{a.fileno()}", *TIMING],
            pass_fds=[a.fileno()],
            stderr=subprocess.PIPE,
        )
        host.stderr.readline()  # the banner
        host.stderr.close()  # the reader (tee, ssh) went away
        assert host.wait(timeout=30) == 0
    finally:
        a.close()
    assert sim.wait(timeout=30) == 0
    for d in json.loads(report.read_text())["drives"]:
        assert d["position"] == int(plan.target[-1, d["axis"]]) and not d["moving"], d


def test_dry_run_writes_every_frame_in_candump_log_format(helix, tmp_path):
    path, plan = helix
    log = tmp_path / "dry.log"
    result = subprocess.run([CAN, "run", str(path), "--dry-run", str(log)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    lines = log.read_text().splitlines()
    pattern = re.compile(r"^\((\d+)\.(\d{6})\) can0 ([0-9A-F]{3})#((?:[0-9A-F]{2}){0,8})$")
    parsed = [pattern.match(line) for line in lines]
    assert all(parsed), [line for line, m in zip(lines, parsed, strict=True) if not m][:3]
    assert lines[0] == "(0.000000) can0 000#8000"  # NMT enter pre-operational to every node
    times = [int(m[1]) * 10**6 + int(m[2]) for m in parsed]
    assert times == sorted(times)
    assert f"dry run: {len(lines)} frames written" in result.stderr
    # The set-points (RPDO1 with bit 4) of the feed (node 19) are the plan's targets.
    feed = [
        int.from_bytes(bytes.fromhex(m[4])[2:6], "little", signed=True)
        for m in parsed
        if m[3] == "213" and int.from_bytes(bytes.fromhex(m[4])[0:2], "little") & 0x10
    ]
    column = plan.target[:, 18]
    assert feed == [int(column[0])] + [int(column[k]) for k in range(1, STEPS) if column[k] != column[k - 1]]


def test_check_accepts_a_plan_and_rejects_a_malformed_one_with_line_and_field(continuous_helix, tmp_path):
    path, _ = continuous_helix
    ok = subprocess.run([CAN, "check", str(path)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert "serpentine-plan 2: valid" in ok.stdout and f"steps         {STEPS}" in ok.stdout
    assert "motion        continuous, " in ok.stdout
    lines = path.read_text().splitlines(keepends=True)
    n = next(i for i, line in enumerate(lines) if line.startswith("2 "))
    words = lines[n].split(" ")
    words[3 + 3] = "12x"  # target[3] of step 2 (after step, duration_s, time_s)
    lines[n] = " ".join(words)
    bad = tmp_path / "bad.plan"
    bad.write_text("".join(lines))
    result = subprocess.run([CAN, "check", str(bad)], capture_output=True, text=True)
    assert result.returncode == 1
    assert f"line {n + 1}: target[3]: expected a whole number, got '12x'" in result.stderr


def test_socketcan_fails_clearly_here_and_usage_errors_exit_2(helix):
    path, _ = helix
    result = subprocess.run(
        [CAN, "run", str(path), "--bus", "socketcan:can0"], capture_output=True, text=True
    )
    assert result.returncode == 3, result.stderr
    assert "SocketCAN is not available" in result.stderr or "no such interface" in result.stderr
    for args in (
        ["run"],
        ["fly", str(path)],
        ["run", str(path)],
        ["run", str(path), "--bus", "can0"],
        ["check"],
        ["run", str(path), "--dry-run", "x.log", "--cycle-us", "30000", "--sync-ms", "30"],
        [
            "run",
            str(path),
            "--dry-run",
            "x.log",
            "--sync-ms",
            "200",
            "--cycle-us",
            "1000",
            "--heartbeat-ms",
            "100",
        ],
    ):
        assert subprocess.run([CAN, *args], capture_output=True, text=True).returncode == 2, args
    slow = subprocess.run(
        [CAN, "run", str(path), "--dry-run", "x.log", "--cycle-us", "30000", "--sync-ms", "30"],
        capture_output=True,
        text=True,
    )
    assert "--cycle-us 30000" in slow.stderr and "--heartbeat-ms 100" in slow.stderr, slow.stderr
    assert subprocess.run([CAN, "--help"], capture_output=True, text=True).returncode == 0

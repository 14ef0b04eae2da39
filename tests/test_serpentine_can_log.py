"""serpentine-can --log FILE: every frame the executable sends and receives on its bus, in candump
log format with wall-clock times, so that a socketpair to serpentine-can-sim (which nobody else
can listen to) leaves the same record as candump -l on a SocketCAN interface."""

from __future__ import annotations

import re
import subprocess
import time

import test_serpentine_can as base
from test_serpentine_can import CAN, STEPS, run_with_sim

helix = base.helix  # the fixture: the helix plan of STEPS steps
pytestmark = base.pytestmark  # skipped without the executables

LINE = re.compile(r"^\((\d+)\.(\d{6})\) can0 ([0-9A-F]{3})#((?:[0-9A-F]{2}){0,8})$")


def test_log_holds_the_frames_sent_and_received_with_wall_clock_times(helix, tmp_path):
    path, plan = helix
    log = tmp_path / "can.log"
    before = time.time()
    code, stderr, report, history = run_with_sim(path, tmp_path, host_args=["--log", str(log)])
    after = time.time()
    assert code == 0, stderr
    lines = log.read_text().splitlines()
    parsed = [LINE.match(line) for line in lines]
    assert all(parsed), [line for line, m in zip(lines, parsed, strict=True) if not m][:3]
    assert f"--log: {len(lines)} frames written to {log}" in stderr
    times = [int(m[1]) + int(m[2]) * 1e-6 for m in parsed]
    assert before <= times[0] and times[-1] <= after
    ids = [int(m[3], 16) for m in parsed]
    # Sent: NMT, SYNC, the RPDO1 set-points; received: the drives' boot-ups / heartbeats, SDO
    # answers and TPDO1 positions of all 19 nodes.
    assert 0x000 in ids and 0x080 in ids
    for node in plan.node_ids:
        node = int(node)
        assert 0x200 + node in ids and 0x180 + node in ids and 0x580 + node in ids, node
        assert 0x700 + node in ids, node
    # The last TPDO1 of the feed (node 19) reports the plan's last target.
    feed = [m for m in parsed if m[3] == "193"]
    position = int.from_bytes(bytes.fromhex(feed[-1][4])[2:6], "little", signed=True)
    assert abs(position - int(plan.target[STEPS - 1, 18])) <= 2


def test_log_is_refused_with_a_dry_run_and_without_a_bus(helix, tmp_path):
    path, _ = helix
    for args, words in (
        (["run", str(path), "--dry-run", str(tmp_path / "a.log"), "--log", str(tmp_path / "b.log")], "--log"),
        (["check", str(path), "--log", str(tmp_path / "b.log")], "--log"),
    ):
        result = subprocess.run([CAN, *args], capture_output=True, text=True)
        assert result.returncode == 2, (args, result.stderr)
        assert words in result.stderr, result.stderr
    unwritable = subprocess.run(
        [CAN, "run", str(path), "--bus", "fd:0", "--log", str(tmp_path / "no" / "such.log")],
        capture_output=True,
        text=True,
    )
    assert unwritable.returncode == 1
    missing = tmp_path / "no" / "such.log"
    assert f"--log {missing}: cannot write (No such file or directory)" in unwritable.stderr

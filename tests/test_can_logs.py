"""CAN logs: candump (log and screen layouts) and Vector ASC written and read back frame for frame,
python-can's ASC reader and writer agreeing with ours, per-axis timelines of a simulated run, and
malformed lines refused with their line and column."""

import datetime as dt

import numpy as np
import pytest

can = pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402
from serpentine._core import canopen as co  # noqa: E402


@pytest.fixture(scope="module")
def traffic(tmp_path_factory):
    """Every frame of a 6-step helix run on simulated drives: (time_ns, frame, direction)."""
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix6.plan"
    plan = splan.write_plan(path, s.manipulator, arrs[:6], motion="stop_and_go")
    with scan.SimulatedNetwork.for_plan(plan) as net:
        runner = scan.PlanRunner(path, net.host_bus(), clock=net.clock(), record_frames=True)
        result = runner.run()
    assert result.completed
    return plan, runner.frames


def records_of(frames, start_ns=1_700_000_000_000_000_000):
    return [scan.LogRecord(start_ns + t, f, "can0", d) for t, f, d in frames]


def test_candump_log_round_trip(traffic, tmp_path):
    _, frames = traffic
    records = records_of(frames)
    path = tmp_path / "run.log"
    assert scan.write_candump_log(path, records) == len(records)
    first = path.read_text().splitlines()[0]
    assert first == "(1700000000.000000) can0 000#8000"
    log = scan.read_log(path)
    assert log.format == "candump" and len(log) == len(records)
    assert log.frames() == [r.frame for r in records]
    assert [r.time_ns for r in log] == [r.time_ns // 1000 * 1000 for r in records]
    assert log.records[5].line == 6 and log.records[0].channel == "can0"


def test_candump_screen_layout_with_and_without_times(traffic):
    _, frames = traffic
    sample = [f for _, f, _ in frames[:200]]
    plain = [scan.logs.format_candump(f) for f in sample]
    timed = [f"({i}.{i:06d})  " + scan.logs.format_candump(f, "can1") for i, f in enumerate(sample)]
    assert scan.parse_log("\n".join(plain)).frames() == sample
    assert all(r.time_ns is None for r in scan.parse_log("\n".join(plain)))
    log = scan.parse_log("\n".join(timed))
    assert (
        log.frames() == sample
        and log.records[3].time_ns == 3_000_003_000
        and log.records[3].channel == "can1"
    )


def test_asc_round_trip_and_python_can_agrees(traffic, tmp_path):
    _, frames = traffic
    records = records_of(frames[:500])
    path = tmp_path / "run.asc"
    scan.write_asc(path, records, date=dt.datetime(2026, 12, 12, 13, 11, 2))
    text = path.read_text()
    assert text.startswith("date Sat Dec 12 01:11:02.000 PM 2026\nbase hex  timestamps absolute\n")
    log = scan.read_log(path)
    assert log.format == "asc" and log.frames() == [r.frame for r in records]
    start = records[0].time_ns
    assert [r.time_ns for r in log] == [(r.time_ns - start) // 1000 * 1000 for r in records]
    assert {r.direction for r in log} == {"Tx", "Rx"}
    assert [e.text for e in log.events] == ["Start of measurement"]
    # python-can reads our file ...
    with can.ASCReader(str(path)) as reader:
        theirs = [scan.from_message(m) for m in reader]
    assert theirs == [r.frame for r in records]
    # ... and we read python-can's
    other = tmp_path / "python-can.asc"
    with can.ASCWriter(str(other)) as writer:
        for r in records:
            writer.on_message_received(scan.to_message(r.frame, r.time_ns * 1e-9))
    assert scan.read_log(other).frames() == [r.frame for r in records]


def test_other_python_can_formats_through_its_reader(traffic, tmp_path):
    _, frames = traffic
    path = tmp_path / "run.blf"
    with can.BLFWriter(str(path)) as writer:
        for t, f, _ in frames[:100]:
            writer.on_message_received(scan.to_message(f, 1000 + t * 1e-9))
    log = scan.read_log(path)
    assert log.format == "python-can" and log.frames() == [f for _, f, _ in frames[:100]]


def test_timelines_follow_every_axis(traffic, tmp_path):
    plan, frames = traffic
    path = tmp_path / "run.log"
    scan.write_candump_log(path, records_of(frames))
    tl = scan.read_timelines(path)
    assert tl.nodes == list(range(1, 20)) + [0x7F]  # the drives and the host's heartbeat
    assert len(tl.sync) == sum(1 for _, f, _ in frames if f.id == 0x080)
    assert tl.nmt[0] == scan.logs.NmtEvent(0.0, "enter pre-operational", 0)
    feed = tl[19]
    # TPDO1: state and position; the last position is the plan's last target
    t, position = feed.positions()
    assert position[-1] == plan.target[-1, 18] and np.all(np.diff(t) >= 0)
    assert [s for _, s in feed.state_changes()] == [
        "switch on disabled",
        "ready to switch on",
        "switched on",
        "operation enabled",
    ]
    # RPDO1: every target of the plan, in order
    _, targets = feed.target_positions()
    assert list(dict.fromkeys(targets)) == list(dict.fromkeys(plan.target[:, 18]))
    # SDO writes: the bring-up objects with their values
    writes = {(e.index, e.sub): e.value for e in feed.sdo_writes}
    assert writes[(0x6060, 0)] == 1
    assert writes[(0x607D, 2)] == plan.limits.max_position[18]
    assert writes[(0x1017, 0)] == 100
    assert any(e.kind == "download done" for e in feed.sdo)
    assert feed.heartbeat[0].state == "boot-up" and feed.heartbeat[-1].state == "operational"
    assert feed.faults == []
    assert "node  19" in tl.summary()
    with pytest.raises(KeyError, match="node 42 does not appear"):
        tl[42]


def test_timelines_show_emcy_and_sdo_aborts_in_words():
    records = [
        scan.LogRecord(0, co.emcy_frame(4, 0x2310, 0x03)),
        scan.LogRecord(1000, co.emcy_frame(4, 0x0000, 0x00)),
        scan.LogRecord(2000, co.sdo_abort_frame(0x584, 0x6081, 0, 0x06090031)),
        scan.LogRecord(3000, co.CanFrame(0x7E5, b"\x01")),  # LSS: none of ours
    ]
    tl = scan.decode_timelines(records)
    assert [(e.code, e.message) for e in tl[4].emcy] == [
        (0x2310, "continuous over-current"),
        (0, "error reset or no error"),
    ]
    assert len(tl[4].faults) == 1
    (abort,) = tl[4].sdo_aborts
    assert abort.abort_code == 0x06090031 and abort.text == "value of parameter written too high"
    assert abort.time == pytest.approx(2e-6)
    assert len(tl.other) == 1


@pytest.mark.parametrize(
    "lines, line, column, reason",
    [
        (["(1.000000) can0 601#00", "(1.000100) can0 6G1#00"], 2, 17, "CAN id is not a 3-digit hex number"),
        (["can0 601#00", "", "  can0  601   [2]  00"], 3, 22, "number of data bytes differs"),
        (["(1.0 can0 601#00"], 1, 5, "timestamp is not of the form"),
        (["can0 1ABCDEF0#00"], 1, 6, "29-bit extended CAN ids are not supported"),
        (["can0 601#R"], 1, 10, "remote frames are not supported"),
        (["can0 601#00 x"], 1, 13, "unexpected characters after the frame"),
        (["601#00"], 1, 1, "interface name missing"),
    ],
)
def test_malformed_candump_lines_are_refused_with_line_and_column(lines, line, column, reason):
    with pytest.raises(scan.LogSyntaxError) as info:
        scan.parse_log("\n".join(lines), format="candump", source="bad.log")
    e = info.value
    assert (e.line, e.column) == (line, column)
    assert reason in e.reason
    assert str(e).startswith(f"bad.log:{line}:{column}: ")
    assert "^" in str(e)


ASC_HEAD = ["date Sat Dec 12 01:11:02.000 PM 2026", "base hex  timestamps absolute", "internal events logged"]


@pytest.mark.parametrize(
    "line, column, reason",
    [
        (
            "   0.001000 1  6G5             Rx   d 8 00 00 00 00 00 00 00 00",
            16,
            "CAN id '6G5' is not a hex number",
        ),
        (
            "   0.001000 1  605             Up   d 8 00 00 00 00 00 00 00 00",
            32,
            "expected the direction Rx or Tx",
        ),
        ("   0.001000 1  605             Rx   d 8 00 00 00", 49, "expected 8 data bytes, got 3"),
        ("   0.001000 1  605             Rx   d 2 00 0", 44, "data byte '0': expected a two-digit hex byte"),
        ("   0.001000 1  605             Rx   d 9 00", 39, "data length code '9': expected 0..8"),
        ("   0.001000 1  18FF0001x       Rx   d 1 00", 16, "29-bit extended CAN ids are not supported"),
        ("   0.001000 1  605             Rx   r", 37, "remote frames are not supported"),
        (
            "   0.001000 CANFD   1 Rx 605 0 0 8 8 00 00 00 00 00 00 00 00",
            13,
            "CAN FD frames are not supported",
        ),
        ("   0.001000 1  605             Rx   d 1 00 zz", 44, "unexpected 'zz' after 1 data bytes"),
        ("   0.001000 1  900             Rx   d 0", 16, "beyond 0x7FF"),
        ("hello", 1, "expected a timestamp in seconds"),
    ],
)
def test_malformed_asc_lines_are_refused_with_line_and_column(line, column, reason):
    text = "\n".join([*ASC_HEAD, "Begin Triggerblock", line, "End TriggerBlock"])
    with pytest.raises(scan.LogSyntaxError) as info:
        scan.parse_log(text, source="bad.asc")
    e = info.value
    assert e.line == 5 and e.column == column, str(e)
    assert reason in e.reason


def test_asc_events_decimal_base_and_relative_times():
    text = "\n".join(
        [
            "date Sat Dec 12 01:11:02.000 PM 2026",
            "base dec  timestamps relative",
            "no internal events logged",
            "// a comment",
            "Begin Triggerblock Sat Dec 12 01:11:02.000 PM 2026",
            "   0.000000 Start of measurement",
            "   0.500000 1  1541            Tx   d 8 47 96 96 0 1 0 0 0  "
            "Length = 272000 BitCount = 140 ID = 1541",
            "   0.250000 1  ErrorFrame",
            "   0.250000 CAN 1 Status:chip status error active",
            "   0.250000 1  Statistic: D 1 R 0 XD 0 XR 0 E 0 O 0 B 0.01%",
            "   0.000001 1  128             Rx   d 0",
            "End TriggerBlock",
        ]
    )
    log = scan.parse_log(text)
    assert log.frames() == [co.sdo_download_request(5, 0x6060, 0, 1, 1), co.sync_frame()]
    assert [r.time_ns for r in log] == [500_000_000, 1_250_001_000]
    assert [e.kind for e in log.events] == ["event", "error frame", "event", "event"]


def test_unknown_format_and_binary_files_are_refused(tmp_path):
    with pytest.raises(ValueError, match="format"):
        scan.parse_log("can0 601#00", format="blf")
    path = tmp_path / "x.log"
    path.write_bytes(b"can0 601#00\n\xff\xfe")
    with pytest.raises(scan.LogSyntaxError, match="x.log:2:1: not a text log"):
        scan.read_log(path)

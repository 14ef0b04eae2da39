"""Simulated drives on python-can's virtual bus: the bring-up is answered over the bus, in
simulated time and in a background thread; push-back is retried; a host bus refuses sends on
request; frames convert to and from can.Message."""

import errno
import time

import pytest

can = pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine._core import canopen as co  # noqa: E402

MS = 1_000_000


def drain(bus, timeout=0.0):
    out = []
    while (msg := bus.recv(timeout=timeout)) is not None:
        out.append(scan.from_message(msg))
        timeout = 0.0
    return out


@pytest.fixture
def network():
    # The controller's PDO map from the start, so that a SYNC gets TPDO1 without a bring-up.
    with scan.SimulatedNetwork.for_nodes(range(1, 20), pdo_map=co.PdoMap.serpentine) as net:
        yield net


def test_the_simulated_network_answers_the_bring_up(network):
    host = network.host_bus()
    network.step(0)
    boot = drain(host)
    assert sorted(f.id for f in boot) == [0x700 + n for n in range(1, 20)]
    assert all(f.data == b"\x00" for f in boot)
    host.send(scan.to_message(co.nmt_frame(co.NmtCommand.enter_pre_operational)))
    for node in range(1, 20):
        host.send(scan.to_message(co.sdo_upload_request(node, 0x1000, 0)))
        host.send(scan.to_message(co.sdo_download_request(node, 0x6060, 0, 1, 1)))
        host.send(scan.to_message(co.sdo_download_request(node, 0x1017, 0, 100, 2)))
    network.step(1 * MS)
    answers = drain(host)
    for node in range(1, 20):
        mine = [f for f in answers if f.id == 0x580 + node]
        assert [f.data.hex() for f in mine] == ["4300100092010200", "6060600000000000", "6017100000000000"]
    host.send(scan.to_message(co.nmt_frame(co.NmtCommand.start)))
    host.send(scan.to_message(co.sync_frame()))
    network.step(2 * MS)
    tpdos = [co.decode_tpdo1(f) for f in drain(host) if co.classify(f.id).function == co.CobFunction.tpdo1]
    assert sorted(t.node for t in tpdos) == list(range(1, 20))
    assert all(t.state == co.DriveState.switch_on_disabled for t in tpdos)
    assert network.drive(7).nmt_state == co.NmtState.operational
    assert network.frames_from_host == 19 * 3 + 3 and network.frames_to_host == 19 * 5


def test_heartbeats_run_on_the_simulated_clock(network):
    host = network.host_bus()
    clock = network.clock()
    network.step(0)
    drain(host)
    host.send(scan.to_message(co.sdo_download_request(3, 0x1017, 0, 50, 2)))
    for t in range(1, 501):
        clock.sleep_until(t * MS)
    beats = [f for f in drain(host) if f.id == 0x703 and f.data == b"\x7f"]
    assert len(beats) == 9  # 0.5 s at 50 ms, the first 50 ms after the write
    network.drive(3).stop_heartbeat()
    for t in range(501, 701):
        clock.sleep_until(t * MS)
    assert not [f for f in drain(host) if f.id == 0x703]


def test_push_back_at_the_drives_delays_the_frame_in_order(network):
    host = network.host_bus()
    network.step(0)
    drain(host)
    network.drive(4).push_back_next_frames(2)
    host.send(scan.to_message(co.sdo_upload_request(4, 0x1000, 0)))
    host.send(scan.to_message(co.sdo_upload_request(5, 0x1000, 0)))
    network.step(1 * MS)
    assert drain(host) == []  # the first is refused, the second waits behind it
    network.step(2 * MS)
    assert drain(host) == []
    network.step(3 * MS)
    assert [f.id for f in drain(host)] == [0x584, 0x585]
    assert network.frames_refused == 2


def test_a_host_bus_refuses_sends_like_a_full_socketcan_queue(network):
    host = network.host_bus()
    host.refuse_sends(1)
    with pytest.raises(can.CanOperationError) as info:
        host.send(scan.to_message(co.sync_frame()))
    assert info.value.error_code == errno.ENOBUFS
    host.send(scan.to_message(co.sync_frame()))
    network.step(0)
    assert network.frames_from_host == 1


def test_the_network_runs_in_real_time_in_a_thread():
    with scan.SimulatedNetwork.for_nodes([1, 2]) as net:
        host = net.host_bus()
        net.start(period=0.001)
        assert net.running
        boot = drain(host, timeout=1.0)
        deadline = time.monotonic() + 1.0
        while len(boot) < 2 and time.monotonic() < deadline:
            boot += drain(host, timeout=0.05)
        assert sorted(f.id for f in boot) == [0x701, 0x702]
        host.send(scan.to_message(co.sdo_upload_request(2, 0x1000, 0)))
        reply = drain(host, timeout=1.0)
        assert reply and reply[0].id == 0x582
        net.stop()
        assert not net.running


def test_drives_stand_where_the_plan_starts_or_where_told():
    with scan.SimulatedNetwork.for_nodes([4, 9], positions=[10, -20], heartbeat_producer_ms=100) as net:
        assert net.node_ids == [4, 9]
        assert list(net.positions()) == [10, -20]
        assert net.drive(9).config.heartbeat_producer_ms == 100
        with pytest.raises(KeyError, match="no simulated drive with node id 5"):
            net.drive(5)
    with pytest.raises(ValueError, match=r"positions: expected shape \(2,\)"):
        scan.SimulatedNetwork.for_nodes([4, 9], positions=[1, 2, 3])


def test_frames_convert_to_and_from_python_can_messages():
    f = co.sdo_download_request(5, 0x6060, 0, 1, 1)
    msg = scan.to_message(f, 1.5)
    assert msg.arbitration_id == 0x605 and not msg.is_extended_id and msg.timestamp == 1.5
    assert bytes(msg.data) == bytes.fromhex("2F60600001000000")
    assert scan.from_message(msg) == f
    for bad, kind in (
        (can.Message(arbitration_id=0x1ABCDEF, is_extended_id=True), "29-bit"),
        (can.Message(arbitration_id=0x605, is_remote_frame=True, is_extended_id=False), "remote"),
        (can.Message(is_error_frame=True), "error frame"),
        (can.Message(arbitration_id=0x605, is_fd=True, is_extended_id=False, data=bytes(12)), "FD"),
    ):
        with pytest.raises(scan.UnsupportedFrame, match=kind):
            scan.from_message(bad)


def test_bus_specs():
    assert scan.parse_bus_spec("socketcan:can0") == ("socketcan", "can0")
    assert scan.parse_bus_spec("slcan:/dev/ttyACM0@500000") == ("slcan", "/dev/ttyACM0@500000")
    with pytest.raises(ValueError, match="expected INTERFACE:CHANNEL"):
        scan.parse_bus_spec("can0")
    bus = scan.open_bus("virtual:spec-test")
    try:
        assert bus.channel_info
    finally:
        bus.shutdown()

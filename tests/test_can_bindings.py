"""The CANopen core through the bindings (serpentine._core.canopen): frames byte for byte, candump
text both ways, the codecs, the drive simulator (bring-up by hand, every fault injection) and the
network of drives, the controller's configuration and fault words."""

import pickle

import pytest

from serpentine._core import canopen as co

MS = 1_000_000


def hexdata(frame):
    return frame.data.hex(" ").upper()


# -- frames ---------------------------------------------------------------------------------------


def test_sdo_write_of_the_operation_mode_is_byte_exact():
    f = co.sdo_download_request(5, 0x6060, 0, 1, 1)
    assert f.id == 0x605 and f.dlc == 8
    assert hexdata(f) == "2F 60 60 00 01 00 00 00"


@pytest.mark.parametrize(
    "size, value, command, payload",
    [
        (1, 0x12, "2F", "12 00 00 00"),
        (2, 0x1234, "2B", "34 12 00 00"),
        (3, 0x123456, "27", "56 34 12 00"),
        (4, 0x12345678, "23", "78 56 34 12"),
        (4, -1, "23", "FF FF FF FF"),
        (2, -2, "2B", "FE FF 00 00"),
    ],
)
def test_expedited_downloads_carry_the_size_and_little_endian_value(size, value, command, payload):
    f = co.sdo_download_request(19, 0x607A, 0, value, size)
    assert f.id == 0x613
    assert hexdata(f) == f"{command} 7A 60 00 {payload}"


def test_the_other_frames_of_the_bring_up_and_the_cycle():
    assert hexdata(co.sdo_upload_request(1, 0x1000, 0)) == "40 00 10 00 00 00 00 00"
    assert (
        co.nmt_frame(co.NmtCommand.start, 0).id == 0 and hexdata(co.nmt_frame(co.NmtCommand.start)) == "01 00"
    )
    assert hexdata(co.nmt_frame(co.NmtCommand.enter_pre_operational, 7)) == "80 07"
    assert co.sync_frame().id == 0x080 and co.sync_frame().dlc == 0
    hb = co.heartbeat_frame(0x7F, co.NmtState.operational)
    assert hb.id == 0x77F and hexdata(hb) == "05"
    assert (
        hexdata(co.rpdo1_frame(3, 0x1F, -2)) == "1F 00 FE FF FF FF"
        and co.rpdo1_frame(3, 0x1F, -2).id == 0x203
    )
    assert hexdata(co.tpdo1_frame(3, 0x1237, 100000)) == "37 12 A0 86 01 00"
    assert co.tpdo1_frame(3, 0, 0).id == 0x183
    emcy = co.emcy_frame(4, 0x2310, 0x03, b"\x01\x02")
    assert emcy.id == 0x084 and hexdata(emcy) == "10 23 03 01 02 00 00 00"
    abort = co.sdo_abort_frame(0x585, 0x6081, 0, 0x06090031)
    assert hexdata(abort) == "80 81 60 00 31 00 09 06"
    assert hexdata(co.sdo_download_response(5, 0x6060, 0)) == "60 60 60 00 00 00 00 00"
    assert hexdata(co.sdo_upload_response(5, 0x1000, 0, 0x00020192, 4)) == "43 00 10 00 92 01 02 00"


def test_decoders_take_the_frames_apart_and_refuse_what_is_not_theirs():
    fb = co.decode_tpdo1(co.tpdo1_frame(3, 0x1637, -5))
    assert (fb.node, fb.statusword, fb.position_actual, fb.state) == (
        3,
        0x1637,
        -5,
        co.DriveState.operation_enabled,
    )
    sp = co.decode_rpdo1(co.rpdo1_frame(9, 0x1F, 1234))
    assert (sp.node, sp.controlword, sp.target_position) == (9, 0x1F, 1234)
    e = co.decode_emcy(co.emcy_frame(4, 0x8611, 0x21))
    assert (e.node, e.error_code, e.error_register, e.message) == (4, 0x8611, 0x21, "following error")
    assert co.decode_heartbeat(co.heartbeat_frame(2, co.NmtState.boot_up)).state == co.NmtState.boot_up
    assert co.decode_nmt(co.nmt_frame(co.NmtCommand.reset_node, 4)).addresses(4)
    r = co.decode_sdo_request(co.sdo_download_request(5, 0x6060, 0, 1, 1))
    assert (r.kind, r.index, r.sub, r.value, r.size) == (co.SdoRequestKind.download, 0x6060, 0, 1, 1)
    a = co.decode_sdo_response(co.sdo_abort_frame(0x585, 0x6081, 0, 0x06090031))
    assert (a.kind, a.abort_code) == (co.SdoResponseKind.abort, 0x06090031)
    assert co.decode_tpdo1(co.rpdo1_frame(3, 0, 0)) is None
    assert co.decode_emcy(co.sync_frame()) is None
    assert co.decode_tpdo1(co.CanFrame(0x183, b"\x00\x00")) is None  # too short for the mapping
    assert co.decode_sdo_response(co.CanFrame(0x585, b"\x60")).kind == co.SdoResponseKind.invalid


def test_words_for_codes_and_states():
    assert co.sdo_abort_message(0x06020000) == "object does not exist in the object dictionary"
    assert co.emcy_code_message(0x8130) == "life guard or heartbeat error"
    assert co.emcy_code_message(0x4210) == "device temperature"
    assert co.decode_statusword(0x0237) == co.DriveState.operation_enabled
    assert co.decode_statusword(0x0008) == co.DriveState.fault
    assert co.drive_state_name(co.DriveState.switch_on_disabled) == "switch on disabled"
    assert co.controlword_towards_operation_enabled(co.DriveState.switch_on_disabled, 0) == 0x06
    assert co.controlword_towards_operation_enabled(co.DriveState.fault, 0xFFFF) == 0x00
    assert co.controlword_towards_operation_enabled(co.DriveState.fault, 0x00) == 0x80
    assert co.controlword_towards_operation_enabled(co.DriveState.fault_reaction_active, 0) is None
    assert co.classify(0x605).function == co.CobFunction.sdo_rx and co.classify(0x605).node == 5
    assert co.classify(0x080).function == co.CobFunction.sync
    assert co.OBJECT["target_position"] == 0x607A and co.SDO_ABORT["value_too_high"] == 0x06090031


def test_can_frame_is_an_immutable_value():
    f = co.CanFrame(0x123, b"\xde\xad")
    assert f == co.CanFrame(0x123, [0xDE, 0xAD]) and f != co.CanFrame(0x123, b"\xde")
    assert hash(f) == hash(co.CanFrame(0x123, bytearray(b"\xde\xad")))
    assert pickle.loads(pickle.dumps(f)) == f
    assert repr(f) == "CanFrame(0x123, [2] DE AD)"
    assert str(f) == "can0  123   [2]  DE AD"
    with pytest.raises(AttributeError):
        f.id = 5
    with pytest.raises(ValueError, match=r"id: expected 0x0..0x7FF, got 2048"):
        co.CanFrame(0x800)
    with pytest.raises(ValueError, match="at most 8 bytes"):
        co.CanFrame(1, bytes(9))
    with pytest.raises(ValueError, match=r"data: expected 0..255, got 256"):
        co.CanFrame(1, [256])
    with pytest.raises(TypeError, match="got str"):
        co.CanFrame(1, "DEAD")
    with pytest.raises(ValueError, match=r"node: expected 1..127, got 0"):
        co.sdo_download_request(0, 0x6060, 0, 1, 1)
    with pytest.raises(ValueError, match=r"value: expected -128..255, got 300"):
        co.sdo_download_request(1, 0x6060, 0, 300, 1)


# -- candump text ---------------------------------------------------------------------------------


def test_candump_text_both_layouts_and_back():
    f = co.sdo_download_request(1, 0x6060, 0, 1, 1)
    assert co.format_candump(f) == "can0  601   [8]  2F 60 60 00 01 00 00 00"
    assert (
        co.format_candump_log(f, 1_436_509_052_249_713_999) == "(1436509052.249713) can0 601#2F60600001000000"
    )
    assert co.format_candump_log(co.sync_frame(), 0, "vcan1") == "(0.000000) vcan1 080#"
    for line in (co.format_candump(f), co.format_candump_log(f, 1_500_000_000)):
        p = co.parse_candump(line)
        assert p.ok and p.frame == f and p.interface == "can0"
    p = co.parse_candump("(1436509052.249713) can0 601#2F60600001000000")
    assert p.time_ns == 1_436_509_052_249_713_000
    assert co.parse_candump("can0  601   [8]  2F 60 60 00 01 00 00 00").time_ns is None


@pytest.mark.parametrize(
    "line, error, column",
    [
        ("", co.ParseError.empty_line, 0),
        ("(12.5 can0 601#00", co.ParseError.bad_timestamp, 5),
        ("can0 6G1#00", co.ParseError.bad_id, 5),
        ("can0 12345678#00", co.ParseError.extended_id, 5),
        ("can0 601#2F6", co.ParseError.bad_data, 11),
        ("can0 601#R", co.ParseError.remote_frame, 9),
        ("can0 601##100", co.ParseError.fd_frame, 9),
        ("can0 601#000000000000000000", co.ParseError.too_many_bytes, 25),
        ("can0  601   [9]  00", co.ParseError.bad_dlc, 12),
        ("can0  601   [2]  00", co.ParseError.dlc_mismatch, 19),
        ("can0 601#00 extra", co.ParseError.trailing_characters, 12),
    ],
)
def test_parse_errors_say_what_and_where(line, error, column):
    p = co.parse_candump(line)
    assert not p.ok and p.frame is None
    assert p.error == error and p.column == column
    assert p.message


# -- the drive simulator ----------------------------------------------------------------------------


class Host:
    """Frames to a network at simulated times; what came back."""

    def __init__(self, net):
        self.net, self.now, self.got = net, 0, []
        self.step()

    def step(self, dt=MS):
        self.now += dt
        self.net.tick(self.now)
        frames = self.net.collect(self.now)
        self.got += frames
        return frames

    def send(self, frame):
        return self.net.send(frame, self.now)

    def sdo(self, frame):
        self.send(frame)
        for _ in range(20):
            answers = [f for f in self.step() if f.id == frame.id - 0x80]
            if answers:
                return answers[0]
        return None


def test_the_simulator_boots_and_serves_its_dictionary():
    net = co.DriveNetwork.consecutive(1, 3, co.DriveConfig(initial_position=77))
    host = Host(net)
    assert [f.id for f in host.got] == [0x701, 0x702, 0x703] and all(f.data == b"\x00" for f in host.got)
    assert hexdata(host.sdo(co.sdo_upload_request(2, 0x1000, 0))) == "43 00 10 00 92 01 02 00"
    assert hexdata(host.sdo(co.sdo_download_request(2, 0x6060, 0, 1, 1))) == "60 60 60 00 00 00 00 00"
    assert net.find(2).mode_of_operation_display == 1
    position = host.sdo(co.sdo_upload_request(2, 0x6064, 0))
    assert position.data[4:] == (77).to_bytes(4, "little")
    abort = co.decode_sdo_response(host.sdo(co.sdo_upload_request(2, 0x2000, 0)))
    assert abort.kind == co.SdoResponseKind.abort and abort.abort_code == co.SDO_ABORT["no_object"]
    abort = co.decode_sdo_response(host.sdo(co.sdo_download_request(2, 0x6041, 0, 0, 2)))
    assert abort.abort_code == co.SDO_ABORT["read_only"]
    assert net.find(2).counters.sdo_requests == 5 and net.find(2).counters.sdo_aborts == 2


def test_a_drive_is_brought_up_and_moved_by_hand():
    # The drives here start with the map the controller writes (RPDO1 / TPDO1 as in cia402.hpp);
    # the factory map and the PDO configuration are in tests/test_real_drives.py and the gtests.
    net = co.DriveNetwork([co.DriveConfig(node_id=5, pdo_map=co.PdoMap.serpentine)])
    host = Host(net)
    drive = net[0]
    for frame in (
        co.sdo_download_request(5, 0x6060, 0, 1, 1),
        co.sdo_download_request(5, 0x6081, 0, 10_000, 4),
        co.sdo_download_request(5, 0x6083, 0, 100_000, 4),
        co.sdo_download_request(5, 0x6084, 0, 100_000, 4),
    ):
        assert host.sdo(frame).data[0] == 0x60
    host.send(co.nmt_frame(co.NmtCommand.start))
    assert drive.nmt_state == co.NmtState.operational
    for word, state in ((0x06, "ready_to_switch_on"), (0x07, "switched_on"), (0x0F, "operation_enabled")):
        host.send(co.rpdo1_frame(5, word, 0))
        assert drive.drive_state == getattr(co.DriveState, state)
    host.send(co.rpdo1_frame(5, 0x1F, 1000))  # new set-point
    assert drive.statusword & co.STATUSWORD["set_point_acknowledge"] and drive.moving
    host.send(co.rpdo1_frame(5, 0x0F, 1000))
    for _ in range(300):
        host.step()
    host.send(co.sync_frame())
    tpdo = [f for f in host.step() if f.id == 0x185]
    feedback = co.decode_tpdo1(tpdo[0])
    assert feedback.position_actual == 1000 and feedback.statusword & co.STATUSWORD["target_reached"]
    assert drive.position_actual == 1000 and not drive.moving and drive.active_target == 1000


def enabled_drive(**config):
    config = {"pdo_map": co.PdoMap.serpentine, **config}
    net = co.DriveNetwork([co.DriveConfig(node_id=1, mode_of_operation=1, **config)])
    host = Host(net)
    host.send(co.nmt_frame(co.NmtCommand.start))
    for word in (0x06, 0x07, 0x0F):
        host.send(co.rpdo1_frame(1, word, 0))
    host.got.clear()
    return net, host, net[0]


def test_every_fault_injection_shows_as_the_host_will_see_it():
    # drop: the request is lost, nothing answers
    net, host, drive = enabled_drive()
    drive.drop_next_frames(1)
    assert host.sdo(co.sdo_upload_request(1, 0x1000, 0)) is None and drive.counters.frames_dropped == 1
    # delay: the answer comes late
    drive.delay_responses(5 * MS)
    host.send(co.sdo_upload_request(1, 0x1000, 0))
    assert not [f for f in host.step(MS) if f.id == 0x581]
    assert [f for f in host.step(5 * MS) if f.id == 0x581]
    drive.delay_responses(0)
    # abort of the next SDO
    drive.abort_next_sdo(0x08000020)
    reply = co.decode_sdo_response(host.sdo(co.sdo_download_request(1, 0x6081, 0, 5, 4)))
    assert reply.kind == co.SdoResponseKind.abort and reply.abort_code == 0x08000020
    # push back: ENOBUFS at the network, then at the drive
    net.push_back_next_sends(1)
    assert net.send(co.sync_frame(), host.now) == co.TxStatus.queue_full
    drive.push_back_next_frames(1)
    assert drive.receive(co.sdo_upload_request(1, 0x1000, 0), host.now) == co.ReceiveStatus.tx_queue_full
    # following error: statusword bit 13 and EMCY 0x8611
    drive.raise_following_error(20_000)
    emcys = [co.decode_emcy(f) for f in host.step() if f.id == 0x081]
    assert emcys and emcys[0].error_code == 0x8611
    assert drive.statusword & co.STATUSWORD["following_error"]
    drive.raise_following_error(0)
    host.step()
    # a drive fault: EMCY, fault reaction active, then fault
    drive.raise_fault(host.now, 0x2310)
    assert drive.drive_state == co.DriveState.fault_reaction_active
    assert any(co.decode_emcy(f).error_code == 0x2310 for f in host.step() if f.id == 0x081)
    host.step(2 * MS)
    assert drive.drive_state == co.DriveState.fault
    # reboot: boot-up, pre-operational, switch on disabled, position kept
    drive.reboot(host.now)
    assert [f for f in host.step() if f.id == 0x701 and f.data == b"\x00"]
    assert (
        drive.nmt_state == co.NmtState.pre_operational
        and drive.drive_state == co.DriveState.switch_on_disabled
    )


def test_heartbeat_producer_falls_silent_on_request():
    net = co.DriveNetwork([co.DriveConfig(node_id=2, heartbeat_producer_ms=10)])
    host = Host(net)
    for _ in range(50):
        host.step()
    beats = [f for f in host.got if f.id == 0x702 and f.data == b"\x7f"]
    assert len(beats) == 5
    net[0].stop_heartbeat()
    host.got.clear()
    for _ in range(50):
        host.step()
    assert not [f for f in host.got if f.id == 0x702]
    net[0].stop_heartbeat(False)
    for _ in range(20):
        host.step()
    assert [f for f in host.got if f.id == 0x702]


def test_the_network_of_drives():
    net = co.DriveNetwork.consecutive(1, 19)
    assert len(net) == 19 and net.node_ids == list(range(1, 20))
    assert net[-1].node_id == 19 and net.find(7).node_id == 7 and net.find(50) is None
    with pytest.raises(IndexError, match="drive index"):
        net[19]
    with pytest.raises(ValueError, match="appears twice"):
        co.DriveNetwork([co.DriveConfig(node_id=3), co.DriveConfig(node_id=3)])
    with pytest.raises(ValueError, match=r"node_id: expected 1..127, got 128"):
        co.DriveConfig(node_id=128)
    drive = net[4]
    del net  # the drive keeps its network alive
    assert drive.node_id == 5


# -- the controller -----------------------------------------------------------------------------------


def test_controller_config_takes_keywords_and_checks_them():
    c = co.ControllerConfig(sync_period_ns=5 * MS, approach_start=True)
    assert c.sync_period_ns == 5 * MS and c.approach_start and c.host_node_id == 0x7F
    assert c.validation_error() == ""
    with pytest.raises(TypeError, match="unknown field 'sync_period'"):
        co.ControllerConfig(sync_period=1)
    c.host_heartbeat_ms = 200
    assert "drive_consumer_ms" in c.validation_error()


def test_controller_refuses_a_bad_plan_with_line_and_field(tmp_path):
    with pytest.raises(ValueError, match=r"plan: line 1: format: "):
        co.Controller("not a plan\n")


def test_faults_are_told_in_words():
    assert co.fault_class_name(co.FaultClass.heartbeat_missing) == "heartbeat missing"
    assert co.reaction_of(co.FaultClass.emcy) == co.Reaction.quick_stop
    assert co.reaction_of(co.FaultClass.operator_stop) == co.Reaction.halt
    assert co.bus_event_is_fatal(co.BusEvent.bus_off) and not co.bus_event_is_fatal(co.BusEvent.error_warning)
    assert str(co.Fault()) == "no fault" and not co.Fault()


def test_the_committed_stubs_cover_the_canopen_module():
    import ast
    from pathlib import Path

    import serpentine

    stub = Path(serpentine.__file__).parent / "_core" / "canopen.pyi"
    assert stub.exists(), f"missing {stub}: run scripts/stubs.sh"
    names = set()
    for node in ast.parse(stub.read_text()).body:
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "__all__":
            names = set(ast.literal_eval(node.value))
    public = {n for n in dir(co) if not n.startswith("_")}
    assert not public - names, f"canopen.pyi lacks {sorted(public - names)}: run scripts/stubs.sh"


def test_the_bring_up_reaction_fields_of_the_config_are_bound_and_checked():
    c = co.ControllerConfig()
    assert c.abort_connection_option == 3 and c.standstill_velocity == 200
    c.abort_connection_option = 1
    c.standstill_velocity = 50.0
    assert c.abort_connection_option == 1 and c.standstill_velocity == 50.0
    with pytest.raises(ValueError, match="abort_connection_option"):
        c.abort_connection_option = 4
    c.standstill_velocity = float("nan")
    assert "standstill_velocity" in c.validation_error()

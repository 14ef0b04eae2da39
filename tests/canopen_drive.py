"""CiA 402 drives on a python-can bus built on an independent CANopen stack: the `canopen`
package's LocalNode serves the object dictionary imported from a real drive's EDS (its SDO
server aborts on objects the drive lacks, read-only objects and wrong sizes as that stack does),
and this module adds what LocalNode lacks for a drive: a minimal CiA 402 state machine in profile
position mode and a PDO engine that honours the communication and mapping parameters the
master writes (0x1400.., 0x1600.., 0x1800.., 0x1A00..), starting from the EDS's factory maps.

Used by tests/test_real_drives.py as the drive side of ``serpentine run --bus virtual:...``.
Motion is closed-form in time (the trapezoid of 0x6081 / 0x6083), so no thread integrates it.
"""

from __future__ import annotations

import struct
import threading
import time

import canopen
from canopen.sdo.exceptions import SdoAbortedError

from serpentine import _core

NOT_VALID = 0x80000000

# Statusword state bits (CiA 402 table 30) and the state transitions a controlword makes.
_STATE_BITS = {
    "switch on disabled": 0x0040,
    "ready to switch on": 0x0021,
    "switched on": 0x0023,
    "operation enabled": 0x0027,
    "quick stop active": 0x0007,
    "fault": 0x0008,
}


_POWERED = ("ready to switch on", "switched on", "operation enabled")


def _command(word: int) -> str:
    if word & 0x80:
        return "fault reset"
    if not word & 0x02:
        return "disable voltage"
    if not word & 0x04:
        return "quick stop"
    if (word & 0x0F) == 0x06 or (word & 0x07) == 0x06:
        return "shutdown"
    if (word & 0x0F) == 0x07:
        return "switch on"
    if (word & 0x0F) == 0x0F:
        return "enable operation"
    return "?"


class Cia402Drive:
    """One drive: node ``node_id`` with the object dictionary of ``eds`` on ``network``."""

    MODE_DELAY_S = 0.02  # 0x6061 follows 0x6060 this much later, as on real drives

    def __init__(self, network: canopen.Network, node_id: int, eds, position: int = 0):
        self.node = canopen.LocalNode(node_id, str(eds))
        self.od = self.node.object_dictionary
        self.id = node_id
        self.network = network
        network.add_node(self.node)
        self.lock = threading.RLock()
        self.state = "switch on disabled"
        self.controlword = 0
        self.mode = 0
        self.mode_set = 0.0
        self.previous_mode = 0
        self.ack = False
        self.internal_limit = False
        self.move_from = self.move_to = position
        self.move_start = 0.0
        self.move_v = self.move_a = 1
        self.halted_at = None
        self.sync_counts = [0, 0, 0, 0]
        self._pdos = None  # (rpdos, tpdos) as configured: read again after a write to 0x14xx..0x1Axx
        self.last_event_tpdo: dict[int, bytes] = {}
        self.rpdo_frames = 0
        self.length_errors = 0
        self.node.add_read_callback(self._on_read)
        self.node.add_write_callback(self._on_write)
        for n in range(4):
            network.subscribe(0x200 + 0x100 * n + node_id, self._on_rpdo)
        network.subscribe(0x80, self._on_sync)
        self.node.nmt.send_command(0x80)  # boots into pre-operational

    # -- the object dictionary ------------------------------------------------------------------

    def variable(self, index: int, sub: int = 0):
        obj = self.od[index]
        return obj if isinstance(obj, canopen.objectdictionary.ODVariable) else obj[sub]

    def raw(self, index: int, sub: int = 0) -> int:
        return self.variable(index, sub).decode_raw(self.node.get_data(index, sub))

    def has(self, index: int) -> bool:
        return index in self.od

    def position(self, now: float | None = None) -> int:
        now = time.monotonic() if now is None else now
        if self.halted_at is not None:
            return self.halted_at
        travel = _core.trapezoid_position(
            self.move_to - self.move_from, self.move_v, self.move_a, now - self.move_start
        )
        return round(self.move_from + float(travel))

    def moving(self, now: float) -> bool:
        return self.halted_at is None and self.position(now) != self.move_to

    def statusword(self) -> int:
        now = time.monotonic()
        word = _STATE_BITS[self.state] | 0x0200  # remote
        if self.state != "switch on disabled" and self.state != "fault":
            word |= 0x0010  # voltage enabled
        if not self.moving(now):
            word |= 0x0400  # target reached
        if self.ack:
            word |= 0x1000
        if self.internal_limit:
            word |= 0x0800
        return word

    def _on_read(self, index, subindex, od):
        with self.lock:
            if index == 0x6041:
                return self.statusword()
            if index == 0x6064:
                return self.position()
            if index == 0x6061:
                settled = time.monotonic() - self.mode_set >= self.MODE_DELAY_S
                return self.mode if settled else self.previous_mode
            if index == 0x6040:
                return self.controlword
            if index in (0x1001, 0x603F):
                return 0
            if index == 0x1000 and od.default is None:  # a scanned EDS without the value
                return 0x00020192  # CiA 402, servo drive
            if index == 0x6060:
                return self.mode
        return None

    def _on_write(self, index, subindex, od, data):
        with self.lock:
            value = od.decode_raw(data)
            if 0x1400 <= index < 0x1C00:
                self._pdos = None
            if 0x1400 <= index < 0x1404 or 0x1800 <= index < 0x1804:
                self._write_communication(index, subindex, value)
            elif 0x1600 <= index < 0x1604 or 0x1A00 <= index < 0x1A04:
                self._write_mapping(index, subindex, value)
            elif index == 0x6060:
                if value != self.mode:
                    self.previous_mode, self.mode, self.mode_set = self.mode, value, time.monotonic()
            elif index == 0x6040:
                self._apply_controlword(value)

    # -- PDO parameters, with the CiA 301 rules ------------------------------------------------------

    def _write_communication(self, index, sub, value):
        if sub != 1:
            return
        old = self.raw(index, 1)
        if not old & NOT_VALID and not value & NOT_VALID and (old & 0x7FF) != (value & 0x7FF):
            raise SdoAbortedError(0x06090030)  # a valid PDO keeps its CAN-ID

    def _write_mapping(self, index, sub, value):
        communication = index - 0x200
        if not self.raw(communication, 1) & NOT_VALID:
            raise SdoAbortedError(0x06040043)  # disable the PDO first
        receive = index < 0x1800
        if sub == 0:
            bits = 0
            for k in range(1, value + 1):
                entry = self.raw(index, k)
                self._check_mappable(entry, receive)
                bits += entry & 0xFF
            if bits > 64:
                raise SdoAbortedError(0x06040042)
            return
        if self.raw(index, 0) != 0:
            raise SdoAbortedError(0x06040043)  # sub 0 = 0 first
        self._check_mappable(value, receive)

    def _check_mappable(self, entry: int, receive: bool) -> None:
        index, sub, bits = entry >> 16, (entry >> 8) & 0xFF, entry & 0xFF
        try:
            obj = self.variable(index, sub)
        except KeyError:
            raise SdoAbortedError(0x06040041) from None
        if len(obj) != bits or (receive and not obj.writable) or (not receive and not obj.readable):
            raise SdoAbortedError(0x06040041)

    def _mapping(self, mapping_index: int) -> list[tuple[int, int, int]]:
        out = []
        for k in range(1, self.raw(mapping_index, 0) + 1):
            entry = self.raw(mapping_index, k)
            out.append((entry >> 16, (entry >> 8) & 0xFF, entry & 0xFF))
        return out

    def _pdo_config(self):
        """[(can_id, transmission, mapping) or None] for RPDO1..4 and TPDO1..4 (None: disabled)."""
        if self._pdos is None:

            def channel(communication, mapping):
                if not self.has(communication):
                    return None
                cob = self.raw(communication, 1)
                if cob & NOT_VALID:
                    return None
                return cob & 0x7FF, self.raw(communication, 2), self._mapping(mapping)

            self._pdos = (
                [channel(0x1400 + n, 0x1600 + n) for n in range(4)],
                [channel(0x1800 + n, 0x1A00 + n) for n in range(4)],
            )
        return self._pdos

    def _operational(self) -> bool:
        return self.node.nmt.state == "OPERATIONAL"

    # -- PDOs on the bus ------------------------------------------------------------------------------

    def _on_rpdo(self, can_id, data, timestamp):
        with self.lock:
            if not self._operational():
                return
            for channel in self._pdo_config()[0]:
                if channel is None or channel[0] != can_id:
                    continue
                self.rpdo_frames += 1
                mapping = channel[2]
                if len(data) < sum(bits for *_, bits in mapping) // 8:
                    self.length_errors += 1  # not processed; a real drive sends EMCY 0x8210
                    self.network.send_message(0x80 + self.id, [0x10, 0x82, 0x10, 0, 0, 0, 0, 0])
                    return
                at, word = 0, None
                for index, sub, bits in mapping:
                    chunk = bytes(data[at : at + bits // 8])
                    at += bits // 8
                    if index == 0x6040:
                        word = int.from_bytes(chunk, "little")
                    else:
                        self.node.data_store.setdefault(index, {})[sub] = chunk
                if word is not None:
                    self._apply_controlword(word)
                return

    def _tpdo_payload(self, mapping) -> bytes:
        payload = b""
        for index, sub, bits in mapping:
            payload += self.node.get_data(index, sub)[: bits // 8]
        return payload

    def _on_sync(self, can_id, data, timestamp):
        with self.lock:
            if not self._operational():
                return
            for n, channel in enumerate(self._pdo_config()[1]):
                if channel is None or not 1 <= channel[1] <= 240:
                    continue
                self.sync_counts[n] += 1
                if self.sync_counts[n] >= channel[1]:
                    self.sync_counts[n] = 0
                    self.network.send_message(channel[0], self._tpdo_payload(channel[2]))

    def _send_changed_tpdos(self):
        if not self._operational():
            return
        for n, channel in enumerate(self._pdo_config()[1]):
            if channel is None or channel[1] < 254:
                continue
            payload = self._tpdo_payload(channel[2])
            if self.last_event_tpdo.get(n) != payload:
                self.last_event_tpdo[n] = payload
                self.network.send_message(channel[0], payload)

    # -- CiA 402 ----------------------------------------------------------------------------------------

    def _apply_controlword(self, word: int) -> None:
        previous, self.controlword = self.controlword, word
        command, state = _command(word), self.state
        now = time.monotonic()
        if state == "fault":
            if command == "fault reset" and not previous & 0x80:
                self.state = "switch on disabled"
        elif command == "disable voltage":
            self.state = "switch on disabled"
        elif command == "quick stop":
            # 0x605A = 2 (the controller writes it where the drive has it): stop, then disabled.
            self.state = "switch on disabled"
        elif command == "shutdown":
            self.state = "ready to switch on"
        elif command == "switch on" and state in _POWERED:
            self.state = "switched on"
        elif command == "enable operation" and state in _POWERED:
            self.state = "operation enabled"
        if self.state != "operation enabled" and state == "operation enabled":
            self._stop(now)
        if self.state == "operation enabled" and self.mode == 1:
            halt = bool(word & 0x100)
            if halt and self.halted_at is None:
                self.halted_at = self.position(now)
            elif not halt and self.halted_at is not None:
                self._start(now, self.halted_at, self.move_to)
            if previous & 0x10 and not word & 0x10:
                self.ack = False
            if word & 0x10 and not previous & 0x10:
                self._set_point(now)
        else:
            self.ack = False
        self._send_changed_tpdos()

    def _set_point(self, now: float) -> None:
        target = struct.unpack("<i", self.node.get_data(0x607A, 0))[0]
        if self.has(0x607D):
            low, high = self.raw(0x607D, 1), self.raw(0x607D, 2)
            if not low <= target <= high:
                self.internal_limit = True
                return
        self.internal_limit = False
        self.ack = True
        self._start(now, self.position(now), target)

    def _start(self, now: float, start: int, target: int) -> None:
        self.halted_at = None
        v = max(1, self.raw(0x6081))
        if self.has(0x607F):
            v = min(v, max(1, self.raw(0x607F)))
        self.move_from, self.move_to, self.move_start = start, target, now
        self.move_v, self.move_a = int(v), int(max(1, self.raw(0x6083)))

    def _stop(self, now: float) -> None:
        here = self.position(now)
        self.move_from = self.move_to = here
        self.halted_at = None
        self.ack = False


class DriveBus:
    """Drives of ``{node: eds}`` on the python-can virtual channel ``channel``, each at its start
    position ``positions[node]``."""

    def __init__(self, channel: str, drives: dict, positions: dict):
        self.network = canopen.Network()
        self.network.connect(interface="virtual", channel=channel)
        self.drives = {n: Cia402Drive(self.network, n, eds, positions.get(n, 0)) for n, eds in drives.items()}

    def close(self) -> None:
        for d in self.drives.values():
            d.node.nmt.stop_heartbeat()
        self.network.disconnect()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

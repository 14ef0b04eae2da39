"""CAN frames between the core and python-can: :class:`CanFrame` <-> :class:`can.Message`, and
opening a python-can bus from an ``INTERFACE:CHANNEL`` string."""

from __future__ import annotations

from .._core import canopen as _co
from ..errors import SerpentineError

__all__ = ["CanFrame", "UnsupportedFrame", "to_message", "from_message", "parse_bus_spec", "open_bus"]

CanFrame = _co.CanFrame


class UnsupportedFrame(SerpentineError):
    """A python-can message CANopen (and so :class:`CanFrame`) cannot carry: an error frame, a
    remote frame, a 29-bit id, CAN FD. ``kind`` names which."""

    def __init__(self, kind: str, message):
        self.kind, self.message = kind, message
        super().__init__(f"{kind}: {message}")


def to_message(frame: CanFrame, timestamp: float = 0.0):
    """The :class:`can.Message` of a frame (11-bit id, classical CAN); ``timestamp`` in s."""
    import can

    return can.Message(
        arbitration_id=frame.id, data=frame.data, is_extended_id=False, timestamp=float(timestamp)
    )


def from_message(message) -> CanFrame:
    """The frame of a :class:`can.Message`; :class:`UnsupportedFrame` for an error frame, a remote
    frame, a 29-bit id or CAN FD."""
    if message.is_error_frame:
        raise UnsupportedFrame("error frame", message)
    if message.is_remote_frame:
        raise UnsupportedFrame("remote frame", message)
    if message.is_extended_id:
        raise UnsupportedFrame("29-bit extended id", message)
    if message.is_fd:
        raise UnsupportedFrame("CAN FD frame", message)
    return CanFrame(message.arbitration_id, bytes(message.data[: message.dlc]))


def parse_bus_spec(spec: str) -> tuple[str, str]:
    """``"INTERFACE:CHANNEL"`` -> (interface, channel), split at the first colon so that channels
    such as ``slcan:/dev/ttyACM0@500000`` or ``pcan:PCAN_USBBUS1`` keep theirs."""
    interface, sep, channel = spec.partition(":")
    if not sep or not interface or not channel:
        raise ValueError(
            f"bus {spec!r}: expected INTERFACE:CHANNEL, e.g. socketcan:can0, pcan:PCAN_USBBUS1, "
            "slcan:/dev/ttyACM0, virtual:sim"
        )
    return interface, channel


def open_bus(spec: str, **kwargs):
    """A python-can bus from ``"INTERFACE:CHANNEL"``; extra keywords go to :class:`can.Bus`
    (``bitrate=500000`` for adapters that need it)."""
    import can

    interface, channel = parse_bus_spec(spec)
    return can.Bus(interface=interface, channel=channel, **kwargs)

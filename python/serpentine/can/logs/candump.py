"""SocketCAN's candump format: both layouts, one frame per line, read and written by the core.

The layouts read are listed in :mod:`serpentine.can.logs`.
"""

from __future__ import annotations

from ..._core import canopen as _co
from ..frames import CanFrame
from .records import Log, LogRecord, LogSyntaxError, frame_items, write_text


def read_candump_lines(lines: list[str], source: str) -> Log:
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        parsed = _co.parse_candump(line)
        if not parsed.ok:
            raise LogSyntaxError(source, number, parsed.column + 1, _candump_reason(parsed), line)
        records.append(LogRecord(parsed.time_ns, parsed.frame, parsed.interface, None, number))
    return Log(tuple(records), (), "candump", source)


def _candump_reason(parsed) -> str:
    expected = {
        _co.ParseError.missing_interface: " (expected an interface name such as can0)",
        _co.ParseError.missing_id: " (expected '123#DEADBEEF' or '123   [4]  DE AD BE EF')",
        _co.ParseError.bad_dlc: " (expected [0]..[8])",
    }
    return parsed.message + expected.get(parsed.error, "")


def format_candump_log(frame: CanFrame, time_ns: int, interface: str = "can0") -> str:
    """One ``candump -l`` line: ``(1436509052.249713) can0 605#2F60600001000000``."""
    return _co.format_candump_log(frame, int(time_ns), interface)


def format_candump(frame: CanFrame, interface: str = "can0") -> str:
    """One line of candump's screen layout: ``can0  605   [8]  2F 60 60 00 01 00 00 00``."""
    return _co.format_candump(frame, interface)


def write_candump_log(target, records, interface: str | None = None) -> int:
    """Writes ``candump -l`` lines (what ``canplayer`` replays) to a path or an open text file.

    ``records``: LogRecords, or (time_ns, frame) pairs (a time of None is written as 0).
    ``interface`` overrides every record's channel (default: the record's, else ``can0``).
    Returns the number of frames written."""
    lines = []
    for time_ns, frame, channel, _ in frame_items(list(records)):
        name = interface or (channel if channel and not channel.isdigit() else "can0")
        lines.append(_co.format_candump_log(frame, time_ns or 0, name))
    write_text(target, "".join(line + "\n" for line in lines))
    return len(lines)

"""CAN logs: read and write candump and Vector ASC files, and decode them into per-axis timelines.

Formats read (``format="auto"`` tells them apart by the file name and the first line):

``candump``
    Both layouts of SocketCAN's candump, one frame per line: the log file of ``candump -l``
    (``(1436509052.249713) can0 605#2F60600001000000``, what ``canplayer`` replays) and the screen
    layout (``can0  605   [8]  2F 60 60 00 01 00 00 00``), each with or without a leading
    ``(seconds)`` (``candump -t a``). Blank lines are skipped. The core's parser reads the lines.
``asc``
    Vector ASCII logs (CANalyzer, CANoe, python-can's ASCWriter): the header (``date``, ``base
    hex|dec timestamps absolute|relative``, ``internal events logged``, ``Begin Triggerblock``),
    ``//`` comments, classical data frames ``0.012000 1  605  Tx   d 8 2F 60 60 00 01 00 00 00``
    (with or without ``Length = ... BitCount = ... ID = ...``), error frames and internal events
    (``Start of measurement``, ``Statistic:``, ``CAN 1 Status:...``; kept as events, not frames).
    Read and written here rather than by python-can's ASCReader / ASCWriter (:mod:`.asc` says why).
``python-can``
    Anything else :class:`can.LogReader` reads (``.blf``, ``.trc``, ``.mf4``, ...), without line
    numbers.

A line that is none of these raises :class:`LogSyntaxError` naming the file, the line and the
column (1-based) and saying what was expected. Frames CANopen does not use (29-bit ids, remote
frames, CAN FD) are refused the same way: the decoder would otherwise silently drop them.

Timelines (:func:`decode_timelines`) follow every node: TPDO1 (statusword, state, position
actual), RPDO1 (controlword, target), SDO requests and answers (writes with their values, aborts
in words), EMCY (in words), heartbeats and the NMT commands addressed to it; plus the SYNC times
and the frames that fit none of these. Times are in seconds from the first timed frame.

Modules: :mod:`.records` (what the formats share), :mod:`.candump`, :mod:`.asc`, :mod:`.read`
(telling the formats apart; python-can's LogReader), :mod:`.timelines`.
"""

from .asc import format_asc, write_asc
from .candump import format_candump, format_candump_log, write_candump_log
from .read import FORMATS, parse_log, read_log
from .records import Log, LogEvent, LogRecord, LogSyntaxError
from .timelines import (
    AxisTimeline,
    EmcyEvent,
    HeartbeatSample,
    NmtEvent,
    SdoEvent,
    StatusSample,
    TargetSample,
    Timelines,
    decode_timelines,
    read_timelines,
)

__all__ = [
    "FORMATS",
    "LogRecord",
    "LogEvent",
    "Log",
    "LogSyntaxError",
    "read_log",
    "parse_log",
    "format_candump_log",
    "format_candump",
    "write_candump_log",
    "format_asc",
    "write_asc",
    "StatusSample",
    "TargetSample",
    "SdoEvent",
    "EmcyEvent",
    "HeartbeatSample",
    "NmtEvent",
    "AxisTimeline",
    "Timelines",
    "decode_timelines",
    "read_timelines",
]

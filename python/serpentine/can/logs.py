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
    Read and written here rather than by python-can's ASCReader / ASCWriter (the tests check
    that both read ours and that we read theirs): python-can 4's reader drops a frame line it
    cannot match (a wrong direction, a stray word) without a word, takes fewer data bytes than
    the DLC says, ignores ``timestamps relative`` and names no line; its writer dates the file
    with the time of writing (no reproducible file), writes the trigger block's milliseconds
    unpadded and 9-wide float times, where CANalyzer writes ``hh:mm:ss.mmm AM/PM`` and 11.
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
"""

from __future__ import annotations

import datetime as _dt
import io
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .._core import canopen as _co
from ..errors import SerpentineError
from .frames import CanFrame, UnsupportedFrame, from_message

__all__ = [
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

FORMATS = ("candump", "asc", "python-can")


class LogSyntaxError(SerpentineError):
    """A log line that is not a frame of the format.

    Attributes
    ----------
    source : str
        The file (or ``"<text>"``).
    line, column : int
        1-based line and column where the problem was found.
    reason : str
        What is wrong, and what was expected.
    text : str
        The line as read.
    """

    def __init__(self, source: str, line: int, column: int, reason: str, text: str = ""):
        self.source, self.line, self.column, self.reason, self.text = source, line, column, reason, text
        message = f"{source}:{line}:{column}: {reason}"
        if text:
            message += f"\n    {text}\n    {' ' * (column - 1)}^"
        super().__init__(message)


@dataclass(frozen=True)
class LogRecord:
    """One frame of a log.

    Attributes
    ----------
    time_ns : int or None
        When it was logged, ns (as the file gives it: epoch for ``candump -l``, from the start of
        the measurement for ASC); None when the line has no time.
    frame : CanFrame
    channel : str
        ``"can0"`` (candump) or the ASC channel number as text (``"1"``).
    direction : str or None
        ``"Rx"`` or ``"Tx"`` where the format says (ASC), else None.
    line : int
        1-based line in the source (0 when the reader gives none).
    """

    time_ns: int | None
    frame: CanFrame
    channel: str = "can0"
    direction: str | None = None
    line: int = 0

    @property
    def time(self) -> float | None:
        """s, or None."""
        return None if self.time_ns is None else self.time_ns * 1e-9


@dataclass(frozen=True)
class LogEvent:
    """A line of a log that is not a frame: an error frame, an ASC internal event."""

    time_ns: int | None
    kind: str  # "error frame", "event"
    text: str
    line: int = 0


@dataclass(frozen=True)
class Log:
    """What a log holds: its frames in order, and the other events."""

    records: tuple[LogRecord, ...]
    events: tuple[LogEvent, ...] = ()
    format: str = "candump"
    source: str = "<text>"

    def __len__(self) -> int:
        return len(self.records)

    def __iter__(self) -> Iterator[LogRecord]:
        return iter(self.records)

    def frames(self) -> list[CanFrame]:
        return [r.frame for r in self.records]


# -- reading -----------------------------------------------------------------------------------------


def read_log(path, format: str = "auto") -> Log:
    """The frames of a log file; ``format`` is ``"auto"``, ``"candump"``, ``"asc"`` or ``"python-can"``."""
    path = Path(path)
    fmt = _format_of(path, format)
    if fmt == "python-can":
        return _read_python_can(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        line = path.read_bytes()[: exc.start].count(b"\n") + 1
        raise LogSyntaxError(
            str(path), line, 1, f"not a text log (a byte that is not UTF-8 at offset {exc.start})"
        ) from None
    return parse_log(text, fmt if format != "auto" else "auto", source=str(path))


def parse_log(text: str | Iterable[str], format: str = "auto", source: str = "<text>") -> Log:
    """The frames of a log given as text (or as lines); see :func:`read_log`."""
    lines = text.splitlines() if isinstance(text, str) else [line.rstrip("\r\n") for line in text]
    if format not in ("auto", "candump", "asc"):
        raise ValueError(f"format: expected 'auto', 'candump' or 'asc', got {format!r}")
    fmt = _sniff(lines) if format == "auto" else format
    if fmt == "asc":
        return _AscReader(source).read(lines)
    return _read_candump(lines, source)


def _format_of(path: Path, format: str) -> str:
    if format not in ("auto", *FORMATS):
        raise ValueError(f"format: expected 'auto' or one of {', '.join(FORMATS)}, got {format!r}")
    if format != "auto":
        return format
    suffix = path.suffix.lower()
    if suffix == ".asc":
        return "asc"
    if suffix in (".blf", ".trc", ".mf4", ".csv", ".db"):
        return "python-can"
    return "auto"


def _sniff(lines: list[str]) -> str:
    for line in lines:
        s = line.strip()
        if not s:
            continue
        head = s.split(None, 1)[0].lower()
        if (
            s.startswith("//")
            or head in ("date", "base", "begin")
            or s.lower().startswith("begin triggerblock")
        ):
            return "asc"
        return "candump"
    return "candump"


def _read_candump(lines: list[str], source: str) -> Log:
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


def _read_python_can(path: Path) -> Log:
    import can

    records, events = [], []
    try:
        reader = can.LogReader(str(path))
    except Exception as exc:  # python-can raises many kinds for an unknown or broken file
        raise LogSyntaxError(str(path), 0, 1, f"python-can cannot read it: {exc}") from None
    with reader:
        for msg in reader:
            time_ns = round(msg.timestamp * 1e9)
            try:
                frame = from_message(msg)
            except UnsupportedFrame as exc:
                if exc.kind == "error frame":
                    events.append(LogEvent(time_ns, "error frame", str(msg)))
                    continue
                raise LogSyntaxError(str(path), 0, 1, f"{exc.kind} at t = {msg.timestamp:.6f} s") from None
            records.append(
                LogRecord(time_ns, frame, str(msg.channel or "can0"), "Rx" if msg.is_rx else "Tx", 0)
            )
    return Log(tuple(records), tuple(events), "python-can", str(path))


class _Token(NamedTuple):
    text: str
    column: int  # 1-based


_TOKEN = re.compile(r"\S+")
_NUMBER = re.compile(r"\d+(\.\d+)?")
_TRAILER_KEYS = {"length", "bitcount", "id", "flags"}


def _tokens(line: str) -> list[_Token]:
    return [_Token(m.group(), m.start() + 1) for m in _TOKEN.finditer(line)]


def _seconds_ns(text: str) -> int:
    whole, _, fraction = text.partition(".")
    return int(whole) * 1_000_000_000 + int((fraction + "000000000")[:9] or 0)


class _AscReader:
    def __init__(self, source: str):
        self.source = source
        self.base = 16
        self.relative = False
        self.last_ns = 0
        self.records: list[LogRecord] = []
        self.events: list[LogEvent] = []

    def fail(self, number: int, column: int, reason: str, line: str):
        raise LogSyntaxError(self.source, number, column, reason, line)

    def read(self, lines: list[str]) -> Log:
        for number, line in enumerate(lines, start=1):
            stripped = line.strip()
            if not stripped or stripped.startswith("//"):
                continue
            tokens = _tokens(line)
            if not _NUMBER.fullmatch(tokens[0].text):
                self.header(number, tokens, line)
                continue
            self.timed(number, tokens, line)
        return Log(tuple(self.records), tuple(self.events), "asc", self.source)

    def header(self, number: int, tokens: list[_Token], line: str) -> None:
        words = [t.text.lower() for t in tokens]
        if words[0] == "date":
            return
        if words[0] == "base":
            if len(words) < 2 or words[1] not in ("hex", "dec"):
                column = tokens[1].column if len(tokens) > 1 else len(line) + 1
                self.fail(number, column, "expected 'base hex' or 'base dec'", line)
            self.base = 16 if words[1] == "hex" else 10
            if len(words) >= 4 and words[2] == "timestamps":
                if words[3] not in ("absolute", "relative"):
                    self.fail(number, tokens[3].column, "expected 'timestamps absolute' or 'relative'", line)
                self.relative = words[3] == "relative"
            return
        if words[:3] == ["internal", "events", "logged"] or words[:4] == [
            "no",
            "internal",
            "events",
            "logged",
        ]:
            return
        if words[:2] in (["begin", "triggerblock"], ["end", "triggerblock"]):
            return
        self.fail(
            number,
            tokens[0].column,
            "expected a timestamp in seconds (a frame or event line) or an ASC header line "
            "(date, base, internal events logged, Begin/End Triggerblock, // comment)",
            line,
        )

    def time_of(self, token: _Token) -> int:
        t = _seconds_ns(token.text)
        if self.relative:
            t += self.last_ns
        self.last_ns = t
        return t

    def timed(self, number: int, tokens: list[_Token], line: str) -> None:
        time_ns = self.time_of(tokens[0])
        if len(tokens) < 2:
            self.fail(
                number, len(line) + 1, "expected a channel and a frame, or an event, after the time", line
            )
        second = tokens[1]
        if second.text.upper() == "CANFD":
            self.fail(
                number, second.column, "CAN FD frames are not supported (CANopen uses classical CAN)", line
            )
        if not second.text.isdigit():
            # Internal events: "Start of measurement", "CAN 1 Status:...", "Log trigger event", ...
            self.events.append(LogEvent(time_ns, "event", line[second.column - 1 :].strip(), number))
            return
        channel = second.text
        if len(tokens) < 3:
            self.fail(
                number, len(line) + 1, "expected a CAN id, ErrorFrame or Statistic: after the channel", line
            )
        third = tokens[2]
        if third.text.lower().startswith("errorframe"):
            self.events.append(LogEvent(time_ns, "error frame", line[third.column - 1 :].strip(), number))
            return
        if third.text.lower().startswith(("statistic", "status")):
            self.events.append(LogEvent(time_ns, "event", line[third.column - 1 :].strip(), number))
            return
        self.frame(number, tokens, line, time_ns, channel)

    def frame(self, number: int, tokens: list[_Token], line: str, time_ns: int, channel: str) -> None:
        id_token = tokens[2]
        text = id_token.text
        if text[-1:] in ("x", "X"):
            self.fail(
                number,
                id_token.column,
                "29-bit extended CAN ids are not supported (CANopen uses 11-bit ids)",
                line,
            )
        try:
            can_id = int(text, self.base)
        except ValueError:
            digits = "hex" if self.base == 16 else "decimal"
            self.fail(number, id_token.column, f"CAN id {text!r} is not a {digits} number", line)
        if can_id > 0x7FF:
            self.fail(number, id_token.column, f"CAN id {text} is beyond 0x7FF (11-bit ids only)", line)
        if len(tokens) < 4 or tokens[3].text.lower() not in ("rx", "tx"):
            column = tokens[3].column if len(tokens) > 3 else len(line) + 1
            self.fail(number, column, "expected the direction Rx or Tx after the CAN id", line)
        direction = "Rx" if tokens[3].text.lower() == "rx" else "Tx"
        if len(tokens) < 5 or tokens[4].text.lower() not in ("d", "r"):
            column = tokens[4].column if len(tokens) > 4 else len(line) + 1
            self.fail(number, column, "expected 'd' (data frame) after the direction", line)
        if tokens[4].text.lower() == "r":
            self.fail(number, tokens[4].column, "remote frames are not supported", line)
        if len(tokens) < 6:
            self.fail(number, len(line) + 1, "expected the data length code 0..8 after 'd'", line)
        dlc_token = tokens[5]
        try:
            dlc = int(dlc_token.text, 16)
        except ValueError:
            dlc = -1
        if not 0 <= dlc <= 8:
            self.fail(number, dlc_token.column, f"data length code {dlc_token.text!r}: expected 0..8", line)
        data_tokens = tokens[6 : 6 + dlc]
        data = bytearray()
        for t in data_tokens:
            value = None
            if self.base == 16 and len(t.text) == 2 or self.base == 10 and 1 <= len(t.text) <= 3:
                try:
                    value = int(t.text, self.base)
                except ValueError:
                    value = None
            if value is None or value > 255:
                what = "two-digit hex byte" if self.base == 16 else "decimal byte 0..255"
                if t.text.lower() in _TRAILER_KEYS:
                    self.fail(number, t.column, f"expected {dlc} data bytes, got {len(data)}", line)
                self.fail(number, t.column, f"data byte {t.text!r}: expected a {what}", line)
            data.append(value)
        if len(data) < dlc:
            self.fail(number, len(line) + 1, f"expected {dlc} data bytes, got {len(data)}", line)
        rest = tokens[6 + dlc :]
        if rest and rest[0].text.lower() not in _TRAILER_KEYS:
            self.fail(
                number,
                rest[0].column,
                f"unexpected {rest[0].text!r} after {dlc} data bytes "
                "(expected the end of the line or 'Length = ... BitCount = ...')",
                line,
            )
        self.records.append(LogRecord(time_ns, CanFrame(can_id, bytes(data)), channel, direction, number))


# -- writing -----------------------------------------------------------------------------------------


def _items(records) -> Iterator[tuple[int | None, CanFrame, str | None, str | None]]:
    """(time_ns, frame, channel, direction) from LogRecords or (time_ns, frame) pairs."""
    for r in records:
        if isinstance(r, LogRecord):
            yield r.time_ns, r.frame, r.channel, r.direction
        else:
            time_ns, frame = r
            yield (None if time_ns is None else int(time_ns)), frame, None, None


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
    for time_ns, frame, channel, _ in _items(list(records)):
        name = interface or (channel if channel and not channel.isdigit() else "can0")
        lines.append(_co.format_candump_log(frame, time_ns or 0, name))
    _write(target, "".join(line + "\n" for line in lines))
    return len(lines)


def format_asc(records, *, date: _dt.datetime | None = None, channel: int = 1, direction: str = "Rx") -> str:
    """The text of a Vector ASC log of the records (``base hex  timestamps absolute``).

    Times are written from the first timed record, in s with 6 decimals (ASC's resolution is
    1 us); a record without a time takes the previous one's. ``channel`` and ``direction`` are
    used where a record does not say."""
    items = list(_items(records))
    start = next((t for t, *_ in items if t is not None), 0)
    when = date or _dt.datetime.now()
    stamp = when.strftime("%a %b %d %I:%M:%S.") + f"{when.microsecond // 1000:03d} " + when.strftime("%p %Y")
    out = [
        f"date {stamp}",
        "base hex  timestamps absolute",
        "internal events logged",
        "// version 9.0.0",
        f"Begin Triggerblock {stamp}",
        f"{0:>11.6f} Start of measurement",
    ]
    last = start
    for time_ns, frame, ch, dirn in items:
        if time_ns is not None:
            last = time_ns
        offset = last - start
        seconds = f"{offset // 1_000_000_000}.{(offset % 1_000_000_000) // 1000:06d}"
        number = ch if ch and ch.isdigit() else str(channel)
        data = " ".join(f"{b:02X}" for b in frame.data)
        line = f"{seconds:>11} {number}  {frame.id:<15X} {(dirn or direction):<4} d {frame.dlc:x}"
        out.append(f"{line} {data}" if data else line)
    out.append("End TriggerBlock")
    return "\n".join(out) + "\n"


def write_asc(target, records, **kwargs) -> int:
    """Writes :func:`format_asc` to a path or an open text file; returns the number of frames."""
    records = list(records)
    _write(target, format_asc(records, **kwargs))
    return len(records)


def _write(target, text: str) -> None:
    if isinstance(target, io.TextIOBase) or hasattr(target, "write"):
        target.write(text)
    else:
        Path(target).write_text(text, encoding="utf-8")


# -- timelines ---------------------------------------------------------------------------------------


class StatusSample(NamedTuple):
    """A TPDO1: statusword, the CiA 402 state it codes, position actual (counts)."""

    time: float
    statusword: int
    state: str
    position: int


class TargetSample(NamedTuple):
    """An RPDO1: controlword and target position (counts)."""

    time: float
    controlword: int
    target: int


class SdoEvent(NamedTuple):
    """An SDO request (``direction="request"``, host -> drive) or answer (``"response"``).

    ``kind``: ``download`` (a write; ``value`` and ``size`` set), ``upload`` (a read request),
    ``download done``, ``upload data`` (``value``), ``abort`` (``abort_code``, ``text``), or
    ``unsupported`` / ``invalid``."""

    time: float
    direction: str
    kind: str
    index: int
    sub: int
    value: int | None
    size: int
    abort_code: int | None
    text: str


class EmcyEvent(NamedTuple):
    """An EMCY: error code (0 = error reset), error register, the code in words."""

    time: float
    code: int
    register: int
    message: str


class HeartbeatSample(NamedTuple):
    """A heartbeat or boot-up: the NMT state in words (``operational``, ``boot-up``, ...)."""

    time: float
    state: str


class NmtEvent(NamedTuple):
    """An NMT command (node 0 = every node)."""

    time: float
    command: str
    node: int


@dataclass
class AxisTimeline:
    """Everything a log says about one node, in time order (s from the log's first timed frame)."""

    node: int
    status: list[StatusSample] = field(default_factory=list)
    targets: list[TargetSample] = field(default_factory=list)
    sdo: list[SdoEvent] = field(default_factory=list)
    emcy: list[EmcyEvent] = field(default_factory=list)
    heartbeat: list[HeartbeatSample] = field(default_factory=list)
    nmt: list[NmtEvent] = field(default_factory=list)

    @property
    def sdo_writes(self) -> list[SdoEvent]:
        """The host's SDO downloads to this node."""
        return [e for e in self.sdo if e.direction == "request" and e.kind == "download"]

    @property
    def sdo_aborts(self) -> list[SdoEvent]:
        return [e for e in self.sdo if e.kind == "abort"]

    @property
    def faults(self) -> list[EmcyEvent]:
        """EMCYs other than error reset."""
        return [e for e in self.emcy if e.code != 0]

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(times s, position actual counts) from TPDO1."""
        return (
            np.array([s.time for s in self.status], dtype=float),
            np.array([s.position for s in self.status], dtype=np.int64),
        )

    def target_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(times s, target counts) from RPDO1."""
        return (
            np.array([s.time for s in self.targets], dtype=float),
            np.array([s.target for s in self.targets], dtype=np.int64),
        )

    def state_changes(self) -> list[tuple[float, str]]:
        """(time, state) whenever the TPDO1 state differs from the one before."""
        out: list[tuple[float, str]] = []
        for s in self.status:
            if not out or out[-1][1] != s.state:
                out.append((s.time, s.state))
        return out

    def summary(self) -> str:
        last = self.status[-1] if self.status else None
        parts = [f"node {self.node:>3}"]
        if last:
            parts.append(f"{len(self.status)} TPDO1, last {last.state} at {last.position} counts")
        if self.targets:
            parts.append(f"{len(self.targets)} RPDO1, last target {self.targets[-1].target}")
        if self.sdo:
            parts.append(f"{len(self.sdo_writes)} SDO writes, {len(self.sdo_aborts)} aborts")
        if self.emcy:
            parts.append(f"{len(self.faults)} EMCY faults")
        if self.heartbeat:
            parts.append(f"{len(self.heartbeat)} heartbeats, last {self.heartbeat[-1].state}")
        return ", ".join(parts)


@dataclass
class Timelines:
    """Per-node timelines of a log (see :class:`AxisTimeline`), the SYNC times, the NMT commands
    and the frames that fit nothing known.

    ``t0_ns`` is the time (as the log gives it) that the timelines count from."""

    axes: dict[int, AxisTimeline]
    sync: np.ndarray
    nmt: list[NmtEvent]
    other: list[LogRecord]
    events: list[LogEvent]
    t0_ns: int

    def __getitem__(self, node: int) -> AxisTimeline:
        try:
            return self.axes[node]
        except KeyError:
            known = ", ".join(map(str, sorted(self.axes))) or "none"
            raise KeyError(f"node {node} does not appear in the log (nodes: {known})") from None

    def __contains__(self, node: int) -> bool:
        return node in self.axes

    @property
    def nodes(self) -> list[int]:
        return sorted(self.axes)

    def summary(self) -> str:
        lines = [
            f"{len(self.axes)} nodes, {len(self.sync)} SYNC, {len(self.nmt)} NMT, {len(self.other)} other"
        ]
        lines += [self.axes[n].summary() for n in self.nodes]
        return "\n".join(lines)


def decode_timelines(log: Log | Iterable[LogRecord]) -> Timelines:
    """Per-node timelines of a log's frames (see :class:`Timelines`)."""
    records = list(log.records if isinstance(log, Log) else log)
    events = list(log.events) if isinstance(log, Log) else []
    t0 = next((r.time_ns for r in records if r.time_ns is not None), 0)
    axes: dict[int, AxisTimeline] = {}
    sync: list[float] = []
    nmt: list[NmtEvent] = []
    other: list[LogRecord] = []
    last = t0

    def axis(node: int) -> AxisTimeline:
        if node not in axes:
            axes[node] = AxisTimeline(node)
        return axes[node]

    F = _co.CobFunction
    for r in records:
        if r.time_ns is not None:
            last = r.time_ns
        t = (last - t0) * 1e-9
        f = r.frame
        cob = _co.classify(f.id)
        fn = cob.function
        if fn == F.sync:
            sync.append(t)
        elif fn == F.nmt:
            msg = _co.decode_nmt(f)
            if msg is None:
                other.append(r)
                continue
            event = NmtEvent(t, _co.nmt_command_name(msg.command), msg.node)
            nmt.append(event)
            if msg.node:
                axis(msg.node).nmt.append(event)
            else:
                for a in axes.values():
                    a.nmt.append(event)
        elif fn == F.tpdo1 and (fb := _co.decode_tpdo1(f)) is not None:
            state = _co.drive_state_name(fb.state)
            axis(fb.node).status.append(StatusSample(t, fb.statusword, state, fb.position_actual))
        elif fn == F.rpdo1 and (sp := _co.decode_rpdo1(f)) is not None:
            axis(sp.node).targets.append(TargetSample(t, sp.controlword, sp.target_position))
        elif fn == F.sdo_rx:
            axis(cob.node).sdo.append(_sdo_request(t, f))
        elif fn == F.sdo_tx:
            axis(cob.node).sdo.append(_sdo_response(t, f))
        elif fn == F.emcy and (e := _co.decode_emcy(f)) is not None:
            axis(e.node).emcy.append(EmcyEvent(t, e.error_code, e.error_register, e.message))
        elif fn == F.heartbeat and (h := _co.decode_heartbeat(f)) is not None:
            axis(h.node).heartbeat.append(HeartbeatSample(t, _co.nmt_state_name(h.state)))
        else:
            other.append(r)
    return Timelines(dict(sorted(axes.items())), np.array(sync, dtype=float), nmt, other, events, t0)


def read_timelines(path, format: str = "auto") -> Timelines:
    """:func:`decode_timelines` of :func:`read_log`."""
    return decode_timelines(read_log(path, format))


def _sdo_request(t: float, f: CanFrame) -> SdoEvent:
    r = _co.decode_sdo_request(f)
    K = _co.SdoRequestKind
    if r.kind == K.download:
        return SdoEvent(
            t,
            "request",
            "download",
            r.index,
            r.sub,
            r.value,
            r.size,
            None,
            f"write 0x{r.index:04X}:{r.sub:02X} = {r.value}",
        )
    if r.kind == K.upload:
        return SdoEvent(
            t, "request", "upload", r.index, r.sub, None, 0, None, f"read 0x{r.index:04X}:{r.sub:02X}"
        )
    if r.kind == K.abort:
        words = _co.sdo_abort_message(r.abort_code)
        return SdoEvent(t, "request", "abort", r.index, r.sub, None, 0, r.abort_code, words)
    return SdoEvent(
        t, "request", "unsupported", r.index, r.sub, None, 0, None, "segmented, block or malformed"
    )


def _sdo_response(t: float, f: CanFrame) -> SdoEvent:
    r = _co.decode_sdo_response(f)
    K = _co.SdoResponseKind
    if r.kind == K.download_done:
        return SdoEvent(t, "response", "download done", r.index, r.sub, None, 0, None, "written")
    if r.kind == K.upload_expedited:
        return SdoEvent(t, "response", "upload data", r.index, r.sub, r.value, r.size, None, f"= {r.value}")
    if r.kind == K.abort:
        words = _co.sdo_abort_message(r.abort_code)
        return SdoEvent(t, "response", "abort", r.index, r.sub, None, 0, r.abort_code, words)
    if r.kind == K.upload_segmented:
        return SdoEvent(t, "response", "upload segmented", r.index, r.sub, None, 0, None, "segmented upload")
    return SdoEvent(t, "response", "invalid", r.index, r.sub, None, 0, None, "malformed SDO answer")

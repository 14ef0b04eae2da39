"""Vector ASCII logs (CANalyzer, CANoe, python-can's ASCWriter), read and written.

The lines read are listed in :mod:`serpentine.can.logs`.

Read and written here rather than by python-can's ASCReader / ASCWriter (the tests check that both
read ours and that we read theirs): python-can 4's reader drops a frame line it cannot match (a
wrong direction, a stray word) without a word, takes fewer data bytes than the DLC says, ignores
``timestamps relative`` and names no line; its writer dates the file with the time of writing (no
reproducible file), writes the trigger block's milliseconds unpadded and 9-wide float times, where
CANalyzer writes ``hh:mm:ss.mmm AM/PM`` and 11.
"""

from __future__ import annotations

import datetime as _dt
import re
from typing import NamedTuple

from ..frames import CanFrame
from .records import Log, LogEvent, LogRecord, LogSyntaxError, frame_items, write_text


def read_asc_lines(lines: list[str], source: str) -> Log:
    return _AscReader(source).read(lines)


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


def format_asc(records, *, date: _dt.datetime | None = None, channel: int = 1, direction: str = "Rx") -> str:
    """The text of a Vector ASC log of the records (``base hex  timestamps absolute``).

    Times are written from the first timed record, in s with 6 decimals (ASC's resolution is
    1 us); a record without a time takes the previous one's. ``channel`` and ``direction`` are
    used where a record does not say."""
    items = list(frame_items(records))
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
    write_text(target, format_asc(records, **kwargs))
    return len(records)

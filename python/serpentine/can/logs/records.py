"""What every log format shares: the records a reader returns, its syntax error, and the writers'
helpers (records or (time_ns, frame) pairs in, a path or an open text file out)."""

from __future__ import annotations

import io
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from ...errors import SerpentineError
from ..frames import CanFrame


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


def frame_items(records) -> Iterator[tuple[int | None, CanFrame, str | None, str | None]]:
    """(time_ns, frame, channel, direction) from LogRecords or (time_ns, frame) pairs."""
    for r in records:
        if isinstance(r, LogRecord):
            yield r.time_ns, r.frame, r.channel, r.direction
        else:
            time_ns, frame = r
            yield (None if time_ns is None else int(time_ns)), frame, None, None


def write_text(target, text: str) -> None:
    if isinstance(target, io.TextIOBase) or hasattr(target, "write"):
        target.write(text)
    else:
        Path(target).write_text(text, encoding="utf-8")

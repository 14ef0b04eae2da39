"""Reading a log of any format: which format it is (by the file name and the first line), and
python-can's LogReader for the binary ones."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ..frames import UnsupportedFrame, from_message
from .asc import read_asc_lines
from .candump import read_candump_lines
from .records import Log, LogEvent, LogRecord, LogSyntaxError

FORMATS = ("candump", "asc", "python-can")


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
        return read_asc_lines(lines, source)
    return read_candump_lines(lines, source)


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

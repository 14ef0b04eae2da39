"""The terminal keyboard as an operator input (issue 12 item 3), for ``serpentine teleop --input
keyboard``.

A terminal sends characters, never key releases: a held key arrives as the terminal's auto-repeat
(a first repeat after about 0.25 .. 0.6 s, then some 30 a second). So a held key (an arrow, feed,
aim) counts as held until it has not come again for ``hold_s`` (default 0.7 s, past the longest
usual repeat delay), and then releases itself; the dead-man is a toggle (space), quick stop a
latch (q). The terminal is put in cbreak mode (no line buffering, no echo; Ctrl-C still
interrupts) by :func:`cbreak` and restored on exit, whatever ends the session.

Keys: Up/Down pitch +-1, Left/Right yaw -+1 (Left turns left), w or PageUp feed +1, s or PageDown
feed -1 (retract), a held = aim, space = enable on/off, q = quick stop.
"""

from __future__ import annotations

import contextlib
import os
import signal
import termios
import threading
import tty

from .. import _core
from .sources import InputLost

__all__ = ["HELP", "KeyboardSource", "cbreak"]

HELP = (
    "keys: space = enable on/off (the dead-man; off at the start), w / PageUp = feed, "
    "s / PageDown = retract, arrows = yaw / pitch, a held = aim, q = quick stop, Ctrl-C = end"
)

# Escape sequences of the keys (ANSI / xterm, both cursor-key modes), and the plain keys.
_SEQUENCES = {
    b"\x1b[A": "up",
    b"\x1bOA": "up",
    b"\x1b[B": "down",
    b"\x1bOB": "down",
    b"\x1b[C": "right",
    b"\x1bOC": "right",
    b"\x1b[D": "left",
    b"\x1bOD": "left",
    b"\x1b[5~": "feed",
    b"\x1b[6~": "retract",
}
_PLAIN = {b"w": "feed", b"W": "feed", b"s": "retract", b"S": "retract", b"a": "aim", b"A": "aim"}
_HELD = ("up", "down", "left", "right", "feed", "retract", "aim")


class KeyboardSource:
    """Key presses on a terminal's file descriptor (in cbreak mode: see :func:`cbreak`) as the
    operator's command; ``poll(now)`` as :class:`serpentine.teleop.DeviceSource`'s. A key held
    is one seen within the last ``hold_s`` seconds; end of input is :class:`InputLost`."""

    def __init__(self, fd: int, *, hold_s: float = 0.7):
        if not hold_s > 0:
            raise ValueError(f"hold_s {hold_s!r}: expected a time > 0 s")
        self.fd, self.hold_s = fd, hold_s
        self.seen: dict[str, float] = {}  # key -> when it last came
        self.enable = self.quick_stop = False
        self._pending = b""
        os.set_blocking(fd, False)

    def feed_bytes(self, data: bytes, now: float) -> None:
        """Applies what the terminal sent at ``now``; an escape sequence split between two reads
        waits for its rest."""
        data = self._pending + data
        i = 0
        while i < len(data):
            if data[i : i + 1] == b"\x1b":
                for seq, key in _SEQUENCES.items():
                    if data.startswith(seq, i):
                        self.seen[key] = now
                        i += len(seq)
                        break
                else:
                    if any(seq.startswith(data[i:]) for seq in _SEQUENCES):
                        break  # an incomplete sequence: wait for the rest
                    j = i + 1  # a lone ESC or a key this source does not use: skipped whole
                    if j < len(data) and data[j] in b"[O":
                        j += 1
                        while j < len(data) and data[j] in b"0123456789;":
                            j += 1
                        j += 1  # the sequence's final byte
                    i = min(j, len(data))
                continue
            ch = data[i : i + 1]
            i += 1
            if ch == b" ":
                self.enable = not self.enable
                if not self.enable:
                    self.seen.clear()  # the dead-man let go: nothing stays held
            elif ch in (b"q", b"Q"):
                self.quick_stop = True
            elif ch in _PLAIN:
                self.seen[_PLAIN[ch]] = now
        self._pending = data[i:]

    def held(self, now: float) -> set[str]:
        """The keys that came within the last ``hold_s`` s."""
        return {k for k, t in self.seen.items() if now - t <= self.hold_s}

    def command(self, now: float):
        held = self.held(now)
        return _core.Command(
            t=now,
            yaw=float(("left" in held) - ("right" in held)),
            pitch=float(("up" in held) - ("down" in held)),
            feed=float(("feed" in held) - ("retract" in held)),
            enable=self.enable,
            quick_stop=self.quick_stop,
            aim="aim" in held,
        )

    def poll(self, now: float):
        """Everything typed since the last poll applied; the command now."""
        while True:
            try:
                data = os.read(self.fd, 1024)
            except BlockingIOError:
                break
            except OSError as exc:  # EIO: the terminal hung up
                raise InputLost(f"terminal: {exc.strerror}") from None
            if not data:
                raise InputLost("terminal closed")
            self.feed_bytes(data, now)
        return self.command(now)


@contextlib.contextmanager
def cbreak(fd: int):
    """The terminal on ``fd`` in cbreak mode without echo for the block, restored after it (on an
    exception or Ctrl-C too); its blocking flag as well. SIGTERM and SIGHUP, which would end the
    process without unwinding, restore the terminal first and then act as they would have."""
    if not os.isatty(fd):
        raise OSError(f"--input keyboard: file descriptor {fd} is not a terminal")
    saved, blocking = termios.tcgetattr(fd), os.get_blocking(fd)
    previous = {}

    def restore_and_resignal(signum, frame):
        with contextlib.suppress(termios.error):
            termios.tcsetattr(fd, termios.TCSANOW, saved)
        signal.signal(signum, previous.pop(signum))
        os.kill(os.getpid(), signum)

    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGTERM, signal.SIGHUP):
            previous[signum] = signal.signal(signum, restore_and_resignal)
    try:
        tty.setcbreak(fd, termios.TCSANOW)
        attrs = termios.tcgetattr(fd)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        yield fd
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        os.set_blocking(fd, blocking)
        for signum, handler in previous.items():
            signal.signal(signum, handler)

"""Live operator input: a gamepad through the kernel's input API, flown in the planner loop.

A :class:`DeviceSource` reads a joystick (``/dev/input/jsN``, ``struct js_event``) or an evdev
device (``/dev/input/eventN``, ``struct input_event``) without blocking and decodes the records
with the C++ core's decoders and gamepad map (no extra dependency); a pad holds its state between
events, so a device that is there is always fresh, and one that is gone (unplugged, a closed
pipe) is :class:`InputLost`. :func:`fly_live` runs the executor on absolute deadlines, one
command per period, and returns what :func:`serpentine.teleop.replay` returns; its ``samples``
are the session's input log.
"""

from __future__ import annotations

import errno
import os
import time

from .. import _core
from ..errors import InputError, SerpentineError

__all__ = ["InputLost", "DeviceSource", "fly_live"]


class InputLost(SerpentineError, RuntimeError):
    """The input device or pipe is gone."""


class DeviceSource:
    """A gamepad on a file descriptor: ``kind`` "js" (8-byte js_event records) or "evdev"
    (24-byte input_event records); ``gamepad_map`` default: the Xbox-layout map of the core."""

    def __init__(self, fd: int, kind: str, gamepad_map=None, *, owns_fd: bool = True):
        if kind not in ("js", "evdev"):
            raise InputError(f"input kind {kind!r}: expected 'js' or 'evdev'")
        self.fd, self.kind, self.owns_fd = fd, kind, owns_fd
        if gamepad_map is None:
            gamepad_map = _core.GamepadMap.xbox_js() if kind == "js" else _core.GamepadMap.xbox_evdev()
        self.state = _core.GamepadState(gamepad_map)
        self._pending = b""
        os.set_blocking(fd, False)

    @classmethod
    def open(cls, spec: str) -> DeviceSource:
        """``js:/dev/input/js0`` or ``evdev:/dev/input/event3``."""
        kind, _, path = spec.partition(":")
        if kind not in ("js", "evdev") or not path:
            raise InputError(f"--input {spec}: expected js:/dev/input/jsN or evdev:/dev/input/eventN")
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
        except OSError as exc:
            raise InputError(f"--input {spec}: cannot open {path}: {exc.strerror}") from None
        return cls(fd, kind)

    def poll(self, now: float):
        """Every record the device has sent since the last poll applied; the command now.
        Raises :class:`InputLost` when the device is gone."""
        while True:
            try:
                data = os.read(self.fd, 4096)
            except BlockingIOError:
                break
            except OSError as exc:  # ENODEV: unplugged
                raise InputLost(f"input device: {exc.strerror}") from None
            if not data:
                raise InputLost("input closed")
            data = self._pending + data
            apply = self.state.apply_js_bytes if self.kind == "js" else self.state.apply_evdev_bytes
            used = apply(data)
            self._pending = data[used:]
        return self.state.command(now)

    def close(self) -> None:
        if self.owns_fd and self.fd >= 0:
            os.close(self.fd)
        self.fd = -1


def fly_live(
    m, source, *, rates=None, start=None, periods: int | None = None, clock=None, sleep=None, on_period=None
):
    """Flies ``source`` (anything with ``poll(now) -> Command``, raising :class:`InputLost`)
    through the executor, one period at a time on absolute deadlines, until the input is lost,
    quick stop, ``periods`` periods, or Ctrl-C. ``clock``/``sleep`` default to time.monotonic and
    time.sleep (tests pass simulated ones); ``on_period(result, arrangement)`` is called after every
    period with the arrangement the arm is at or moving to."""
    from . import Rates, _Flight

    rates = rates or Rates()
    clock = clock or time.monotonic
    sleep = sleep or time.sleep
    flight = _Flight(m, rates, start, periods or (1 << 20))
    t0 = clock()
    k = 0
    try:
        while periods is None or k < periods:
            deadline = t0 + k * rates.period_s
            wait = deadline - clock()
            if wait > 0:
                sleep(wait)
            now = k * rates.period_s
            try:
                command = source.poll(now)
            except InputLost:
                flight.lost(now)
                break
            result = flight.period(command, now)
            if on_period is not None:
                on_period(result, flight.arrangements[-1])
            k += 1
            if flight.executor.ended:
                break
    except KeyboardInterrupt:
        pass
    except OSError as exc:
        if exc.errno != errno.EINTR:
            raise
    return flight.result()

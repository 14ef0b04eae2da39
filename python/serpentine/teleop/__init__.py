"""Manual navigation (docs/design.md §14): the operator flies the arm, the planner runs in the loop.

The rules live in the C++ core (``cpp/include/serpentine/teleop``): the operator command, the
input log (JSON lines, one sample per control period), the gamepad decoders and the online
executor, which turns each period's command into one planner motion (advance steered relative to
the distal frame, retract along the history, aim the distal section) within the drives' limits.
This module binds them: :func:`replay` flies an input log without any bus and returns the
arrangements the arm passes through, for analysis; ``serpentine teleop`` (``serpentine.cli.teleop``)
flies one on simulated drives.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import InputError
from ..manipulator import Manipulator
from ..planner import Arrangement, Planner

__all__ = [
    "Command",
    "Rates",
    "TeleopEvent",
    "Replay",
    "read_input_log",
    "parse_input_log",
    "format_input_log",
    "write_input_log",
    "replay",
    "DeviceSource",
    "InputLost",
    "fly_live",
    "KeyboardSource",
    "cbreak",
]

#: One sample of the operator's input: t (s), yaw, pitch, feed in [-1, 1], enable (the dead-man),
#: quick_stop, aim (buttons). Keyword arguments: ``Command(t=0.05, feed=1.0, enable=True)``.
Command = _core.Command


@dataclass(frozen=True)
class Rates:
    """Rates at full deflection and the control period.

    period_s: one command, one motion, one waypoint; tip_speed_mm_s: tip travel at |feed| = 1;
    turn_rate_deg_s: turn of the travel direction at |yaw| or |pitch| = 1 and full feed (the stick
    sets the path's curvature, turn rate / tip speed); aim_rate_deg_s: turn of the distal section
    while aiming. The tip speed is bounded by the feed drive, the per-step axis moves by every
    drive's maximum velocity.
    """

    period_s: float = 0.05
    tip_speed_mm_s: float = 20.0
    turn_rate_deg_s: float = 3.0
    aim_rate_deg_s: float = 10.0

    def core(self):
        return _core.TeleopRates(
            period=self.period_s,
            tip_speed=self.tip_speed_mm_s,
            # deg * pi / 180 as serpentine-can teleop computes it (math.radians can differ by a bit)
            turn_rate=self.turn_rate_deg_s * math.pi / 180.0,
            aim_rate=self.aim_rate_deg_s * math.pi / 180.0,
        )


@dataclass(frozen=True)
class TeleopEvent:
    """Something the operator is told: a refusal (with the planner's reason), the dead-man
    released, stale or lost input, quick stop.

    time: the period's start, s; kind: 'refused', 'released', 'stale', 'input_lost', 'quick_stop',
    'invalid_command'; motion: what was tried ('advance', 'retract', 'aim', 'none'); moves: how
    many moves the arm had made before it (the index of the arrangement it holds); message: words.
    """

    time: float
    kind: str
    motion: str
    moves: int
    message: str


@dataclass(frozen=True, eq=False)
class Replay:
    """A flown input log.

    arrangements: the start, then the arrangement after every period the arm moved; times: when
    each is due (the start at the first sample, the others one period after their period began),
    s; targets (K, A) int64: the axis targets of each (counts); events: what the operator was told;
    periods: control periods flown; samples: the sample each period used (a recording of them
    replays to the same steps); history: the planner's history at the end (what retract goes back
    along; an entry per net step, after retracts).
    """

    arrangements: list
    times: np.ndarray
    targets: np.ndarray
    events: list
    periods: int
    samples: list
    history_size: int


def _input_error(exc: ValueError) -> InputError:
    message = exc.args[0] if exc.args else str(exc)
    return InputError(str(message))


def parse_input_log(text: str, source: str = "input log") -> list:
    """Every command of an input log's text; :class:`InputError` names the line, key and what is
    allowed."""
    try:
        return _core.read_input_log_text(text, source)
    except _core.InputLogError as exc:
        raise _input_error(exc) from None


def read_input_log(path) -> list:
    """Every command of the input-log file at ``path``."""
    try:
        return _core.read_input_log_file(str(path))
    except _core.InputLogError as exc:
        raise _input_error(exc) from None


def format_input_log(commands) -> str:
    """The input log's text of ``commands`` (one line each, numbers in shortest round-trip form)."""
    return "".join(_core.input_log_line(c) + "\n" for c in commands)


def write_input_log(path, commands) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(format_input_log(commands))


class _Flight:
    """The executor of one session and what it did, period by period."""

    def __init__(self, m: Manipulator, rates: Rates, start: Planner | None, steps: int):
        if not isinstance(m, Manipulator):
            raise InputError(f"m: expected a Manipulator, got {type(m).__name__}")
        from ..plan import drive_limits

        limits = dataclasses.asdict(drive_limits(m))  # the dict the binding takes
        planner = start._core if start is not None else Planner(m)._core
        try:
            self.executor = _core.TeleopExecutor(planner, limits, rates.core(), max(steps, 1) + 16)
        except ValueError as exc:
            raise InputError(f"teleop rates: {exc}") from None
        self.rates = rates
        self.arrangements = [Arrangement(*self.executor.current())]
        self.times, self.targets = [None], [self.executor.targets]
        self.events, self.samples = [], []

    def period(self, command, now: float):
        result = self.executor.period(command, now)
        self.record(command, result)
        return result

    def lost(self, now: float):
        result = self.executor.lost(now)
        self.record(None, result)
        return result

    def record(self, command, result) -> None:
        if self.times[0] is None:
            self.times[0] = result.time
        if command is not None:
            self.samples.append(copy.copy(command))  # the source may reuse its object
        if result.waypoint:
            self.arrangements.append(Arrangement(*self.executor.current()))
            self.times.append(result.time + self.rates.period_s)
            self.targets.append(self.executor.targets)
        if result.event != "none":
            moves = len(self.arrangements) - 1
            self.events.append(TeleopEvent(result.time, result.event, result.motion, moves, result.message))

    def result(self) -> Replay:
        times = [0.0 if t is None else t for t in self.times]
        return Replay(
            self.arrangements,
            np.asarray(times, dtype=float),
            np.asarray(self.targets, dtype=np.int64),
            self.events,
            len(self.samples),
            self.samples,
            self.executor.history_size,
        )


def replay(m: Manipulator, log, *, rates: Rates | None = None, start: Planner | None = None) -> Replay:
    """Flies an input log (a path, or a list of :data:`Command`) on ``m`` with no bus: the
    executor of the C++ core on the control clock, exactly as a session runs it.

    ``start``: a planner to start from (its history is what retract goes back along); default the
    arm straight on the rail with the base at 0. Raises :class:`InputError` for a bad log or
    rates the drives cannot follow.
    """
    is_path = isinstance(log, (str, bytes)) or hasattr(log, "__fspath__")
    commands = read_input_log(log) if is_path else list(log)
    flight = _Flight(m, rates or Rates(), start, len(commands))
    try:
        flight.executor.replay(commands, flight.record)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    return flight.result()


from .keyboard import KeyboardSource, cbreak  # noqa: E402
from .sources import DeviceSource, InputLost, fly_live  # noqa: E402  (they use the classes above)

"""A manual session flown live on any python-can bus (docs/design.md §14): the operator's commands,
period by period, through the C++ online executor into the Controller's online continuous motion
(cyclic synchronous position), every waypoint the arm passes committed to the history.

It is :class:`~serpentine.can.runner.PlanRunner`'s loop (receive, tick, send, sleep to the next
absolute deadline) with the executable's teleop hook (``cpp/src/can/teleop_loop.cpp``): the
controller's table is the session's start (one step), and once it streams, every operator period
takes one command, runs the executor and drives the online API:

=====================  =======================================================================
a waypoint             ``push_waypoint(targets)`` (``resume_motion()`` first after a halt; a
                       ``full`` stream is retried next cycle, the executor waiting)
nothing, a refusal     ``end_waypoints()``: the arm comes to rest at the last waypoint
released, stale,       ``halt_motion()``: braking along the path starts in this period
invalid
quick stop             ``request_quick_stop()``: the session ends
input lost             ``halt_motion()`` then ``finish()``: exit 5
log ended              ``end_waypoints()`` then ``finish()``: exit 0
=====================  =======================================================================

The history is the executable's teleop history (``cpp/src/can/teleop_history.hpp``): row *j* is
the planner's history entry *j* (row 0 the start), meta ``session = teleop`` and
``teleop_reach``, so ``serpentine-can retract`` takes the arm back along the flown path; the
operator's events (a refusal with the planner's reason, the dead-man, stale or lost input) are
told and logged as ``teleop_<event>`` by the history's own thread, a repeated one once with its
count.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import plan as _plan
from .. import teleop as _teleop
from .._core import canopen as _co
from ..errors import InputError
from .history import History, HistoryError
from .recorders import ThreadedRecorder
from .runner import PlanRunner, RunResult, default_config

__all__ = ["LogInput", "LiveInput", "TeleopRecorder", "TeleopPeriods", "TeleopRunner", "TeleopResult"]

#: serpentine-can teleop's exit code when the input is gone (device unplugged, pipe closed).
EXIT_INPUT_LOST = 5


class LogInput:
    """An input log flown on its own clock exactly as :func:`serpentine.teleop.replay` flies it:
    period k starts at t0 + k * period and takes the sample replay's arithmetic gives it (the
    samples of a replay of the log, so the executable, replay and this loop agree)."""

    live = False

    def __init__(self, samples: list, period_s: float):
        self.samples = list(samples)
        self.t0 = self.samples[0].t if self.samples else 0.0
        self.period_s = period_s
        self.why = ""

    def sample(self, k: int, now_ns: int):
        """(state, command, now): state 'fresh' or 'ended' (past the log's last period)."""
        now = self.t0 + float(k) * self.period_s  # teleop::period_start
        if k >= len(self.samples):
            return "ended", None, now
        return "fresh", self.samples[k], now


class LiveInput:
    """A live source (anything with ``poll(now) -> Command`` raising
    :class:`~serpentine.teleop.InputLost`: a gamepad, the keyboard), on the session's clock:
    t = 0 at the first period."""

    live = True

    def __init__(self, source):
        self.source = source
        self.t0_ns: int | None = None
        self.why = ""

    def sample(self, k: int, now_ns: int):
        if self.t0_ns is None:
            self.t0_ns = now_ns
        now = (now_ns - self.t0_ns) * 1e-9
        try:
            return "fresh", self.source.poll(now), now
        except _teleop.InputLost as exc:
            self.why = str(exc)
            return "gone", None, now


@dataclass(frozen=True)
class _Waypoint:
    entry: int  # the planner history entry it reaches
    base: float
    angles: np.ndarray  # alpha_1, theta_1, ...
    targets: np.ndarray  # counts per axis


class TeleopRecorder(ThreadedRecorder):
    """The history of a session, written by a thread of its own as the executable's
    TeleopHistoryWriter: waypoint k passed inserts the row of its entry (an advance or aim) or
    deletes the rows above it (a retract); the operator's events are told (``tell(line)``) and
    logged. ``history`` None: no rows, the events are still told."""

    thread_name = "serpentine-teleop-history"

    def __init__(self, history: History | None, node_ids, t0_ns: int, tell: Callable[[str], None] | None):
        self.history, self.node_ids, self.t0_ns, self.tell = history, np.asarray(node_ids), t0_ns, tell
        self.waypoints: dict[int, _Waypoint] = {}
        self.top = -1  # the planner history entry durable at the top of the rows
        self._last = None  # (words, entry, result) of the last event told, and its repeats
        self._repeats = 0
        super().__init__()

    def set_waypoint(self, k: int, entry: int, arrangement, targets) -> None:
        """Waypoint k (set before it is pushed; a duplicate push is overwritten by the next)."""
        angles = np.asarray(arrangement.angles, dtype=float).ravel()
        self.waypoints[k] = _Waypoint(entry, float(arrangement.base), angles, np.asarray(targets, np.int64))

    # the loop's side (PlanRunner's recorder interface)
    def submit(self, step: int, now_ns: int) -> None:
        self._put(("step", step, now_ns, time.time()))

    def event(self, result, entry: int) -> None:
        self._put(("event", result, entry))

    # the thread
    def _handle(self, item) -> None:
        if item[0] == "event":
            self._event(item[1], item[2])
            return
        _, step, now_ns, unix = item
        while self.recorded < step and not self.failed:
            k = self.recorded + 1
            self._apply(k, unix, (now_ns - self.t0_ns) * 1e-9)
            self._mark(k)

    def _closing(self) -> None:
        if self._repeats > 1:
            self._say(*self._last, self._repeats)

    def _apply(self, k: int, unix: float, elapsed: float) -> None:
        """Waypoint k reached. An entry more than one above the top follows pushes the stream found
        equal to the last (the same targets to the count): those entries get its arrangement."""
        w = self.waypoints[k]
        if self.history is not None:
            if w.entry > self.top or k == 0:
                for row in range(w.entry if k == 0 else self.top + 1, w.entry + 1):
                    self.history.insert_arrangement(
                        row, unix, elapsed, w.base, self.node_ids, w.targets, w.angles
                    )
            else:
                for row in range(self.top, w.entry, -1):
                    self.history.delete_step(row)
        self.top = w.entry

    def _event(self, result, entry: int) -> None:
        words = result.message
        if self._last is not None and self._last[0] == words and self._last[1] == entry:
            self._repeats += 1
            return
        if self._repeats > 1:
            self._say(*self._last, self._repeats)
        self._last, self._repeats = (words, entry, result), 1
        self._say(words, entry, result, 1)

    def _say(self, words: str, entry: int, result, repeats: int) -> None:
        if repeats > 1:
            words += f" ({repeats} periods)"
        # Telling and logging an event are best effort, as in the executable: a closed stdout or an
        # event row that cannot be written must not stop the rows the arm's position depends on.
        if self.tell is not None:
            try:
                self.tell(f"teleop: t = {result.time:.3f} s at step {entry}: {words}")
            except (OSError, ValueError):
                pass
        if self.history is not None and not self.failed:
            try:
                self.history.log_event(f"teleop_{result.event}", entry, words)
            except HistoryError:
                pass


class TeleopPeriods:
    """The operator's periods inside the runner's loop (its ``cycle_hook``): once the controller
    streams, one period every ``period_ns`` on absolute deadlines; see the module's table."""

    def __init__(
        self, flight, source, recorder: TeleopRecorder, period_ns: int, on_period=None, max_steps=100_000
    ):
        self.flight, self.source, self.recorder = flight, source, recorder
        self.period_ns = period_ns
        self.max_waypoints = max_steps + 1  # the start and max_steps moves
        self.on_period = on_period
        self.end: str | None = None  # 'log_ended', 'input_lost', 'quick_stop', 'step_limit'
        self.periods = self.moves = self.refused = self.late = 0
        self.halted = self.pending = False
        self.error: Exception | None = None  # what ended the periods with end 'error'
        self._next_ns: int | None = None

    def __call__(self, c, now_ns: int) -> None:
        if self.end is not None or not c.streaming:
            return
        try:
            self._cycle(c, now_ns)
        except Exception as exc:  # noqa: BLE001 - raised again once the drives are stopped
            self.error = exc
            self.end = "error"
            c.request_quick_stop(now_ns, f"teleop: {type(exc).__name__}: {exc}")

    def _cycle(self, c, now_ns: int) -> None:
        if self.pending:  # the stream was full: the waypoint goes when there is room
            self._push(c)
        if self._next_ns is None:  # the first period starts when the drives stream
            self._next_ns = now_ns
        if now_ns < self._next_ns:
            return
        self._period(c, now_ns)
        self._next_ns += self.period_ns
        while self._next_ns <= now_ns:  # a late loop: keep the period grid, count what was skipped
            self._next_ns += self.period_ns
            self.late += 1

    def _period(self, c, now_ns: int) -> None:
        if self.pending:  # the executor waits for the stream (it is a period ahead at most)
            return
        executor = self.flight.executor
        state, command, now = self.source.sample(self.periods, now_ns)
        self.periods += 1
        entry = executor.history_size - 1
        if state == "ended":
            self._close(c, now_ns, "log_ended")
            return
        if state == "gone":
            self.recorder.event(self.flight.lost(now), entry)
            c.halt_motion()
            self._close(c, now_ns, "input_lost")
            return
        r = self.flight.period(command, now)
        if r.event != "none":
            self.recorder.event(r, entry)
        if r.event == "refused":
            self.refused += 1
        if self.on_period is not None:
            try:
                self.on_period(r, self.flight.arrangements[-1], command)
            except OSError:  # a status line that cannot be drawn (a closed terminal) flies on
                pass
        if r.event == "quick_stop":
            c.request_quick_stop(now_ns, "the operator's quick-stop button")
            self.end = "quick_stop"
            return
        if r.waypoint:
            if c.waypoints >= self.max_waypoints:  # as serpentine-can teleop's --max-steps
                self._close(c, now_ns, "step_limit")
                return
            if self.halted:
                c.resume_motion()
                self.halted = False
            self.recorder.set_waypoint(
                c.waypoints, executor.history_size - 1, self.flight.arrangements[-1], executor.targets
            )
            self.moves += 1
            self._push(c)
            return
        if r.halt and not self.halted and r.event != "none":  # released, stale, invalid: brake now
            c.halt_motion()
            self.halted = True
            return
        if not self.halted:  # nothing asked, or refused: rest at the last waypoint
            c.end_waypoints()

    def _push(self, c) -> None:
        targets = np.asarray(self.flight.executor.targets, dtype=float)
        self.pending = c.push_waypoint(targets) == "full"

    def _close(self, c, now_ns: int, why: str) -> None:
        if why != "input_lost":
            c.end_waypoints()
        c.finish(now_ns)
        self.end = why


_DONE = ("log_ended", "input_lost", "step_limit")  # the session's own ends (a fault or a signal: None)


@dataclass(frozen=True)
class TeleopResult:
    """A session: the runner's result, how it ended and what the executor did.

    run: the :class:`RunResult`; end: 'log_ended', 'input_lost', 'quick_stop', 'step_limit' or None
    (a fault or a stop signal ended it); why: the words of the end; flown: the
    :class:`serpentine.teleop.Replay` of the periods flown (arrangements, targets, events, samples:
    ``--record``); periods, moves, refused, late: counts; top: the planner history entry the arm
    rests at (the history's top)."""

    run: RunResult
    end: str | None
    why: str
    flown: object
    periods: int
    moves: int
    refused: int
    late: int
    top: int

    @property
    def completed(self) -> bool:
        return self.run.completed and self.end in _DONE

    @property
    def exit_code(self) -> int:
        """serpentine-can teleop's: 0 done, 5 the input is gone, else the run's (fault, signal)."""
        if self.run.completed and self.end in _DONE:
            return EXIT_INPUT_LOST if self.end == "input_lost" else 0
        return self.run.exit_code if self.run.exit_code else 1

    def summary_lines(self) -> list[str]:
        lines = [
            f"teleop: {self.periods} periods, {self.moves} moves, {self.refused} refused periods, "
            f"{self.late} late periods; history at step {self.top}"
        ]
        if self.completed:
            done = "halted" if self.end == "input_lost" else "completed"
            lines.append(f"teleop {done}: {self.why}; the arm rests at step {self.top}")
        return lines + self.run.summary_lines()[1:]  # not its step count: that of the start plan


class TeleopRunner(PlanRunner):
    """Flies ``source`` (an input log's path or commands, or a live source with ``poll(now)``) on
    ``m``'s drives through ``bus``. The drives must offer cyclic synchronous position (else the
    bring-up fails: online waypoints need it). ``rates``: :class:`serpentine.teleop.Rates`;
    ``config``: timing (default :func:`default_config`), made continuous and online here; ``tell``
    gets every operator event line (from the history's thread); ``on_period(result, arrangement,
    command)`` is called after every period (from the loop: keep it short); after ``max_steps``
    moves the session ends as at the log's end (serpentine-can teleop's ``--max-steps``). Other keywords as
    :class:`PlanRunner` (``clock``, ``period``, ``history``, ``simulated``, ``handle_signals``,
    ``record_frames``, ``drives``, ``time_limit``)."""

    def __init__(
        self, m, bus, source, *, rates=None, config=None, tell=None, on_period=None, max_steps=100_000, **kw
    ):
        if isinstance(max_steps, bool) or not (isinstance(max_steps, int) and max_steps >= 1):
            raise ValueError(f"max_steps: expected a whole number >= 1, got {max_steps!r}")
        self.max_steps = max_steps
        self.rates = rates or _teleop.Rates()
        period_ms = self.rates.period_s * 1e3
        if not math.isclose(period_ms, round(period_ms)) or round(period_ms) < 1:
            raise ValueError(f"rates.period_s = {self.rates.period_s}: expected whole milliseconds")
        if hasattr(source, "poll"):
            self.source = LiveInput(source)
            steps = max_steps
        else:
            flown = _teleop.replay(m, source, rates=self.rates)  # replay's arithmetic picks the samples
            if not flown.samples:
                raise InputError(f"{source}: the input log holds no sample: nothing to fly")
            self.source = LogInput(flown.samples, self.rates.period_s)
            steps = min(max(flown.periods, 1), max_steps)
        self.flight = _teleop._Flight(m, self.rates, None, steps)
        # The one-step plan of the start, as serpentine-can teleop writes it (its motion line plays no part).
        start = _plan.plan_motion(m, [self.flight.arrangements[0]], motion="stop_and_go")
        config = default_config() if config is None else copy.copy(config)
        config.online = True
        if config.sync_period_ns > round(period_ms) * 1_000_000:
            raise ValueError(
                "the operator period is shorter than the SYNC period: expected at least one set-point "
                "per period"
            )
        self.manipulator = m
        self.tell = tell
        self.on_period = on_period
        self.periods: TeleopPeriods | None = None
        super().__init__(start, bus, config=config, cycle_hook=self._cycle, motion="continuous", **kw)
        self.plan_path = "teleop"

    def _cycle(self, c, now_ns: int) -> None:
        self.periods(c, now_ns)

    def _begin_run(self, history: History) -> None:
        keep_start = self._check_start(history)
        lookahead = self.config.lookahead
        limits = _plan.drive_limits(self.manipulator)  # the executor's and the start plan's
        # teleop_reach (cpp/src/can/teleop_history.cpp): per axis (lookahead + 1) x one period at the
        # maximum velocity, how far past the last durable row the stream may have carried the arm.
        reach = [
            math.ceil(v * self.rates.period_s) * (lookahead + 1) for v in np.asarray(limits.max_velocity)
        ]
        history.begin_run(
            self.plan,
            self.plan_path,
            self.plan_text,
            dry_run=self.simulated,
            session="teleop",
            reach=reach,
            keep_start=keep_start,
        )
        bus = getattr(self.bus, "channel_info", None) or type(self.bus).__name__
        kind = "live input" if self.source.live else "input log"
        history.log_event("teleop", -1, f"{kind} on {bus}")

    def _check_start(self, history: History) -> bool:
        """A history that holds only a start (PlanRunner refuses more) is taken over as
        serpentine-can teleop takes it: written by the same kind of run, and its start where this
        session starts (the straight arm at base 0; the bring-up then checks the drives are
        there). True: keep its row 0."""
        rows = history.rows()
        if not rows:
            return False
        where = f"history '{self.history_path}'"
        if history.dry_run() != self.simulated:
            raise HistoryError(
                f"{where} "
                + (
                    "was written by a dry run (its steps are simulated, not where the arm is)"
                    if history.dry_run()
                    else "records the arm's real steps: a simulated session does not write into it"
                )
                + ": use another history file"
            )
        start = rows[0]
        if not np.array_equal(np.asarray(start.targets), np.asarray(self.flight.executor.targets)):
            raise HistoryError(
                f"{where} starts the arm bent or advanced (base {start.base_mm:.3f} mm): a manual session "
                "starts from the straight arm at base 0; retract it or use another history file"
            )
        return True

    def _recorder(self, history: History | None, now: int):
        recorder = TeleopRecorder(history, self.plan.node_ids, now, self.tell)
        recorder.set_waypoint(0, 0, self.flight.arrangements[0], self.flight.executor.targets)
        self.periods = TeleopPeriods(
            self.flight,
            self.source,
            recorder,
            round(self.rates.period_s * 1e9),
            self.on_period,
            self.max_steps,
        )
        self._teleop_recorder = recorder
        return recorder

    def _log_end(self, history: History) -> None:
        p, c = self.periods, self.controller
        if c.status == _co.ControllerStatus.completed and p.end in _DONE:
            lost = p.end == "input_lost"
            history.log_event("teleop_input_lost" if lost else "end", self._teleop_recorder.top, self._why())
        elif c.fault:
            words = f"{_co.fault_class_name(c.fault.kind)}: {c.fault.description}"
            history.log_event("fault", self._teleop_recorder.top, words)

    def _why(self) -> str:
        end = self.periods.end if self.periods else None
        if end == "input_lost":
            return self.source.why or "the input is gone"
        if end == "step_limit":
            return "the session's step limit (max_steps) was reached"
        if end == "log_ended":
            return "the input log ended"
        if end == "quick_stop":
            return "the operator's quick-stop button"
        return ""

    def run(self) -> TeleopResult:
        result = super().run()
        p = self.periods
        if p.error is not None:  # the arm was quick-stopped; the caller sees what went wrong
            raise p.error
        return TeleopResult(
            result,
            p.end,
            self._why(),
            self.flight.result(),
            p.periods,
            p.moves,
            p.refused,
            p.late,
            self._teleop_recorder.top,
        )

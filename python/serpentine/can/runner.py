"""Run a motion plan on CANopen drives through any python-can bus.

The protocol logic is the C++ :class:`Controller` of the serpentine-can executable (bound in
``serpentine._core.canopen``); this module is only its loop, the same loop as the executable's
(``cpp/src/can/runner.cpp``): every cycle receive what the bus has, let the controller run,
send what it queued (a full TX queue is retried next cycle, past ``tx_deadline_ns`` it is a
fault), and sleep to the next absolute deadline. So for the same plan and the same simulated
drives the Python runner and ``serpentine-can --dry-run`` send the same frames.

Any python-can bus works: ``socketcan`` on Linux, a USB-CAN adapter (``pcan``, ``kvaser``,
``slcan``, ``gs_usb``, ``ixxat``, ...) on a laptop, or the ``virtual`` bus of a
:class:`~serpentine.can.network.SimulatedNetwork`. Error frames become the controller's bus
events (SocketCAN's error classes: bus-off, error passive, controller overflow, ...).

Time comes from a clock: :class:`MonotonicClock` (real time, ``time.monotonic_ns``) or a
simulated one (:meth:`SimulatedNetwork.clock`), in which a run is deterministic and takes as
long as the CPU needs. A fault (missing heartbeat, EMCY, SDO abort or timeout, following error,
bus-off, step overrun, ...) stops every axis by the controller's defined reaction, and
:attr:`RunResult.reason` says what happened in words.
"""

from __future__ import annotations

import copy
import errno
import math
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path

import can

from .. import plan as _plan
from .._core import canopen as _co
from .following import FollowingErrorMeter
from .frames import CanFrame, UnsupportedFrame, from_message, to_message
from .history import History, HistoryError, _shown
from .recorders import HistoryRecorder, ImmediateRecorder
from .run_result import RunProgress, RunResult, exit_code_of

__all__ = [
    "default_config",
    "exit_code_of",
    "Controller",
    "ControllerConfig",
    "MonotonicClock",
    "RunProgress",
    "RunResult",
    "PlanRunner",
    "run_plan",
    "bus_event_of_error_frame",
]

Controller = _co.Controller
ControllerConfig = _co.ControllerConfig
_Status = _co.ControllerStatus
_Phase = _co.ControllerPhase
_Event = _co.ControllerEvent.Kind
_BusEvent = _co.BusEvent


def default_config(
    *,
    sync_ms: int = 10,
    approach: bool = False,
    steps: int | None = None,
    sdo_timeout_ms: int = 100,
    pdo_timeout_ms: int | None = None,
    step_margin_ms: int = 100,
    heartbeat_ms: int = 100,
    motion: str = "profile",
) -> ControllerConfig:
    """The configuration serpentine-can runs with: SYNC every ``sync_ms`` ms, PDO and set-point
    timeouts of at least 10 SYNC periods, every step held until it is recorded (or, without a
    history, for one cycle), ``approach`` to move to the plan's start first, ``steps`` to run
    steps 0..steps-1 only; ``sdo_timeout_ms``, ``pdo_timeout_ms`` (TPDO silence and set-point
    acknowledge; default 100 or 10 SYNC periods) and ``step_margin_ms`` as serpentine-can's
    options of those names. ``motion``: ``"profile"`` (stop-and-go, profile position) or
    ``"continuous"`` (set-points streamed every SYNC in cyclic synchronous position; if a drive
    lacks CSP the whole run is profile position and a note says so), for a bare Controller:
    :class:`PlanRunner` takes its ``motion`` argument or the plan's motion line instead."""
    if not (isinstance(sync_ms, int) and 1 <= sync_ms <= 1000):
        raise ValueError(f"sync_ms: expected 1 .. 1000, got {sync_ms!r}")
    if steps is not None and not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps: expected a whole number >= 1, got {steps!r}")
    for name, value, lo, hi in (
        ("sdo_timeout_ms", sdo_timeout_ms, 1, 60_000),
        ("pdo_timeout_ms", pdo_timeout_ms, 2, 60_000),
        ("step_margin_ms", step_margin_ms, 0, 600_000),
        ("heartbeat_ms", heartbeat_ms, 10, 10_000),
    ):
        if value is not None and not (isinstance(value, int) and lo <= value <= hi):
            raise ValueError(f"{name}: expected {lo} .. {hi}, got {value!r}")
    c = ControllerConfig()
    c.motion = motion_mode(motion)
    c.sync_period_ns = sync_ms * 1_000_000
    c.sdo_timeout_ns = sdo_timeout_ms * 1_000_000
    c.step_margin_ns = step_margin_ms * 1_000_000
    if pdo_timeout_ms is None:
        c.pdo_timeout_ns = max(c.pdo_timeout_ns, 10 * c.sync_period_ns)
    else:
        c.pdo_timeout_ns = max(pdo_timeout_ms * 1_000_000, 2 * c.sync_period_ns)
    c.host_heartbeat_ms = c.drive_heartbeat_ms = heartbeat_ms
    c.drive_consumer_ms = heartbeat_ms * 5 // 2
    c.set_point_timeout_ns = max(c.set_point_timeout_ns, 10 * c.sync_period_ns, c.pdo_timeout_ns)
    c.approach_start = bool(approach)
    c.hold_after_step = True
    c.last_step = -1 if steps is None else steps - 1
    return c


_MOTIONS = {"profile": _co.MotionMode.profile_position, "continuous": _co.MotionMode.continuous}


def motion_mode(motion: str):
    """``"profile"`` or ``"continuous"`` as the core's MotionMode (ValueError naming what is allowed)."""
    if motion not in _MOTIONS:
        raise ValueError(f"motion: expected 'profile' or 'continuous', got {motion!r}")
    return _MOTIONS[motion]


class MonotonicClock:
    """Real time: ``time.monotonic_ns()``; ``sleep_until`` sleeps to an absolute deadline."""

    simulated = False

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until(self, deadline_ns: int) -> None:
        while True:
            remaining = deadline_ns - time.monotonic_ns()
            if remaining <= 0:
                return
            time.sleep(remaining * 1e-9)


# SocketCAN error frames (linux/can/error.h): class bits in the id, controller details in data[1].
_ERR_CRTL, _ERR_PROT, _ERR_TRX, _ERR_ACK, _ERR_BUSOFF, _ERR_BUSERROR, _ERR_RESTARTED = (
    0x004,
    0x008,
    0x010,
    0x020,
    0x040,
    0x080,
    0x100,
)


def bus_event_of_error_frame(message) -> _co.BusEvent:
    """The :class:`BusEvent` an error frame reports (the SocketCAN error classes, which python-can
    passes on as the arbitration id; the most severe wins, as in the executable)."""
    id_ = message.arbitration_id
    data = bytes(message.data)
    controller = data[1] if len(data) > 1 else 0
    if id_ & _ERR_BUSOFF:
        return _BusEvent.bus_off
    if id_ & _ERR_CRTL:
        if controller & 0x03:
            return _BusEvent.controller_overflow
        if controller & 0x30:
            return _BusEvent.error_passive
        if controller & 0x0C:
            return _BusEvent.error_warning
    if id_ & (_ERR_PROT | _ERR_BUSERROR):
        return _BusEvent.protocol_violation
    if id_ & _ERR_ACK:
        return _BusEvent.no_ack
    if id_ & _ERR_TRX:
        return _BusEvent.transceiver
    if id_ & _ERR_RESTARTED:
        return _BusEvent.restarted
    return _BusEvent.other


_FULL_WORDS = (
    "buffer full",
    "queue full",
    "qxmtfull",
    "transmit buffer",
    "could not send message",
    "no buffer",
)


def _tx_full(exc: Exception) -> bool:
    """Whether a failed send means "TX queue full, try again" (ENOBUFS, EAGAIN, a send timeout)."""
    if isinstance(exc, can.CanTimeoutError):
        return True
    code = getattr(exc, "error_code", None)
    if code in (errno.ENOBUFS, errno.EAGAIN):
        return True
    text = str(exc).lower()
    return any(w in text for w in _FULL_WORDS)


class PlanRunner:
    """Runs a plan on a python-can bus with the core's :class:`Controller`.

    Parameters
    ----------
    plan : path, str or serpentine.plan.Plan
        The plan file (read with the Python reader for its checks and with the C++ reader for
        the controller, as the executable reads it), or a plan in memory.
    bus : can.BusABC
        Any python-can bus.
    config : ControllerConfig, optional
        Timing and policy (SYNC period, heartbeats, timeouts, windows, ``approach_start``, ...);
        default :func:`default_config`, the executable's. With a history, ``hold_after_step`` is
        switched on: a step starts only once the one before is durable.
    clock : optional
        :class:`MonotonicClock` (default) or a simulated clock (:meth:`SimulatedNetwork.clock`).
    period : float
        Cycle, s (default 1 ms, as the executable).
    history : path, optional
        SQLite history to write (the executable's schema; see :mod:`serpentine.can.history`).
    simulated : bool
        The drives are simulated: the history is marked ``dry_run=1`` so that serpentine-can never
        takes its steps for the arm's.
    progress : callable(RunProgress), optional
        Called after every completed step, phase change and fault (from the loop: keep it short).
    record_frames : bool
        Keep every frame sent and received in :attr:`frames` ((time_ns, frame, 'Tx'|'Rx')).
    on_cycle : callable(now_ns), optional
        Called at the start of every cycle (tests inject faults with it).
    expected : Manipulator, optional
        Refuse a plan made for another arm.
    time_limit : float, optional
        s: an operator stop after this long (a safety net for unattended runs).
    handle_signals : bool
        While :meth:`run` runs in the main thread, SIGINT (Ctrl-C) and SIGTERM are an operator stop:
        every axis halts on its ramps and the run ends with exit code 130 / 143, as serpentine-can.
    drives : list of DriveSetup, optional
        Per node: the PDO layout and the objects its EDS lists (:func:`serpentine.can.drive_setups`);
        other nodes get the default PDOs and are probed by SDO.
    motion : {"profile", "continuous"}, optional
        How the steps run, as serpentine-can's ``--motion``: ``"continuous"`` streams a set-point
        every SYNC in cyclic synchronous position (profile position for the whole run if a drive
        lacks it), ``"profile"`` runs them stop-and-go. Default: the plan's ``motion`` line. It
        replaces the configuration's motion field (that one is for a bare Controller).
    cycle_hook : callable(controller, now_ns), optional
        Called every cycle after the receive and the history's bookkeeping, just before the
        controller's tick: the executable's ``CycleHook`` (the teleop periods drive the online
        controller from it, :mod:`serpentine.can.teleop_runner`).
    """

    def __init__(
        self,
        plan,
        bus,
        *,
        config: ControllerConfig | None = None,
        clock=None,
        period: float = 0.001,
        history=None,
        progress: Callable[[RunProgress], None] | None = None,
        record_frames: bool = False,
        on_cycle: Callable[[int], None] | None = None,
        expected=None,
        time_limit: float | None = None,
        handle_signals: bool = True,
        simulated: bool = False,
        drives=None,
        motion: str | None = None,
        cycle_hook: Callable[[Controller, int], None] | None = None,
    ):
        self.simulated = simulated
        self.cycle_hook = cycle_hook
        if isinstance(plan, _plan.Plan):
            self.plan = plan
            self.plan_text = plan.to_text()
            self.plan_path = "<in memory>"
        else:
            self.plan_path = str(plan)
            self.plan = _plan.read_plan(plan, expected=expected)
            self.plan_text = Path(plan).read_bytes().decode("utf-8")
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"period: expected a cycle time > 0 s, got {period!r}")
        if motion is None:
            motion = "continuous" if self.plan.motion == "continuous" else "profile"
        self.config = default_config() if config is None else copy.copy(config)
        if drives is not None:
            self.config.drives = list(drives)
        self.config.motion = motion_mode(motion)
        self.history_path = None if history is None else str(history)
        if self.history_path is not None:
            self.config.hold_after_step = True
        error = self.config.validation_error()
        if error:
            raise ValueError(f"controller config: {error}")
        self.controller = Controller(
            self.plan_text, self.config, None if expected is None else expected.model, True
        )
        self.bus = bus
        self.clock = clock if clock is not None else MonotonicClock()
        self.period_ns = round(period * 1e9)
        self.progress = progress
        self.on_cycle = on_cycle
        self.time_limit_ns = None if time_limit is None else round(time_limit * 1e9)
        self.handle_signals = handle_signals
        self.frames: list = [] if record_frames else None
        self.meter = FollowingErrorMeter(self.plan)
        self.cycles = 0
        self.overruns = 0
        self.skipped_messages = 0
        self.bus_errors: list[str] = []
        self.notes: list[str] = []  # what a person should read
        self.bring_up_log: list[str] = []  # every note, routine ones too
        self._stop_reason: str | None = None
        self._signal = 0
        self._stop_requested = False
        self._t0 = 0
        self._end = 0

    # -- control from outside the loop ----------------------------------------------------------

    def request_stop(self, why: str = "operator stop requested", signal: int = 0) -> None:
        """Halt every axis at the next cycle (safe from a signal handler or another thread: the
        loop picks it up). ``signal`` sets the exit code (128 + signal)."""
        self._signal = signal
        self._stop_reason = why

    # -- the loop ---------------------------------------------------------------------------------

    def run(self) -> RunResult:
        """Runs the plan to the end or to a fault; returns the :class:`RunResult`. Once per runner."""
        c = self.controller
        if c.phase != _Phase.idle:
            raise RuntimeError("PlanRunner.run: this runner has run already; make a new one")
        history = None
        now = self.clock.now_ns()
        self._t0 = now
        if self.history_path is not None:
            history = self._open_history()
        try:
            recorder = self._recorder(history, now)
        except BaseException:
            if history is not None:
                history.close()
            raise
        deadline = now
        simulated = getattr(self.clock, "simulated", False)
        restore = self._catch_signals()
        try:
            c.start(now)
            while True:
                if self.on_cycle is not None:
                    self.on_cycle(now)
                if self._stop_reason is not None and not self._stop_requested:
                    self._stop_requested = True
                    c.request_stop(now, self._stop_reason)
                if (
                    self.time_limit_ns is not None
                    and now - self._t0 > self.time_limit_ns
                    and not self._stop_requested
                ):
                    self._stop_requested = True
                    c.request_stop(now, f"time limit of {self.time_limit_ns * 1e-9:g} s reached")
                self._receive(now)
                if recorder.failed:
                    c.history_failed(now, "the history could not be written")
                # Simulated time: the history keeps pace (stop-and-go holds, a stream gates by
                # recorded step + lookahead), so that a run is the same every time.
                if simulated and (
                    c.phase == _Phase.holding or (c.continuous and c.phase == _Phase.streaming)
                ):
                    recorder.wait_for(c.completed_step)
                c.step_recorded(recorder.recorded)
                if self.cycle_hook is not None:
                    self.cycle_hook(c, now)
                status = c.tick(now)
                self._flush(now)
                self._events(recorder, now)
                self.cycles += 1
                if status != _Status.running:
                    break
                deadline += self.period_ns
                if not simulated:
                    finished = self.clock.now_ns()
                    if finished > deadline:  # missed a deadline: count it, keep the phase
                        self.overruns += 1
                        while deadline <= finished:
                            deadline += self.period_ns
                self.clock.sleep_until(deadline)
                now = self.clock.now_ns() if not simulated else deadline
        finally:
            for number, handler in restore.items():
                signal.signal(number, handler)
            recorder.finish()
            self._end = now
            if history is not None:
                try:
                    self._log_end(history)
                except HistoryError:
                    pass
                history.close()
        return self._result(recorder)

    def _catch_signals(self) -> dict:
        """SIGINT / SIGTERM become an operator stop (halt on the ramps, exit 130 / 143) instead of
        an exception that would leave the drives running; only from the main thread."""
        if not self.handle_signals or threading.current_thread() is not threading.main_thread():
            return {}
        previous = {}
        for number in (signal.SIGINT, signal.SIGTERM):
            previous[number] = signal.getsignal(number)
            signal.signal(number, lambda n, _frame: self.request_stop(signal.Signals(n).name, signal=n))
        return previous

    def _open_history(self) -> History:
        """Opens the history as serpentine-can run does: refused when it holds steps beyond the
        start (the arm is not at a start: retract it first)."""
        history = History(self.history_path)
        try:
            recorded = history.steps()
            if recorded and recorded[-1] > 0:
                plan_path, sha = (_shown(history.meta(k)) for k in ("plan_path", "plan_sha256"))
                raise HistoryError(
                    f"history '{self.history_path}' holds steps {recorded[0]}..{recorded[-1]} of plan "
                    f"{plan_path} (sha256 {sha[:12]}): "
                    "the arm is not at a start; retract it first "
                    f"(serpentine-can retract --history {self.history_path} --bus ...) "
                    "or use another history file"
                )
            self._begin_run(history)
        except BaseException:
            history.close()
            raise
        return history

    def _begin_run(self, history: History) -> None:
        """The meta rows of this run and its first event (a teleop session writes its own)."""
        history.begin_run(self.plan, self.plan_path, self.plan_text, dry_run=self.simulated)
        bus = getattr(self.bus, "channel_info", None) or type(self.bus).__name__
        history.log_event("run", -1, f"plan {self.plan_path} on {bus}")

    def _recorder(self, history: History | None, now: int):
        """What commits the completed steps: the plan's rows, from a thread of its own (no
        history: nothing, a step counts as recorded once it completes)."""
        return ImmediateRecorder() if history is None else HistoryRecorder(history, self.plan, now)

    def _log_end(self, history: History) -> None:
        """The run's last event: completed, or the fault in words."""
        c = self.controller
        if c.status == _Status.completed:
            history.log_event("end", c.completed_step, "completed")
        elif c.fault:
            words = f"{_co.fault_class_name(c.fault.kind)}: {c.fault.description}"
            history.log_event("fault", c.fault.step, words)

    def _receive(self, now: int) -> None:
        c = self.controller
        while True:
            try:
                msg = self.bus.recv(timeout=0)
            except (can.CanError, OSError, ValueError) as exc:
                self.bus_errors.append(str(exc))
                c.bus_event(_BusEvent.io_error, now)
                return
            if msg is None:
                return
            if msg.is_error_frame:
                c.bus_event(bus_event_of_error_frame(msg), now)
                continue
            try:
                frame = from_message(msg)
            except UnsupportedFrame:
                self.skipped_messages += 1
                continue
            c.receive(frame, now)
            self.meter.received(frame)
            if self.frames is not None:
                self.frames.append((now, frame, "Rx"))

    def _flush(self, now: int) -> None:
        c = self.controller
        stamp = now * 1e-9
        while c.tx_pending:
            frame = c.tx_front()
            try:
                self.bus.send(to_message(frame, stamp), timeout=0)
            except (can.CanError, OSError) as exc:
                if _tx_full(exc):
                    c.tx_blocked(now)
                else:
                    self.bus_errors.append(str(exc))
                    c.bus_event(_BusEvent.io_error, now)
                return
            c.tx_pop(now)
            self.meter.sent(frame, now, c.step if c.phase in (_Phase.moving, _Phase.profiles) else -1)
            if self.frames is not None:
                self.frames.append((now, frame, "Tx"))

    def _events(self, recorder, now: int) -> None:
        c = self.controller
        for e in c.events():
            if e.kind == _Event.note:
                self.bring_up_log.append(e.text)
                if not e.routine:
                    self.notes.append(e.text)
                continue
            if e.kind == _Event.step_completed:
                recorder.submit(e.step, e.time_ns)
            elif e.kind == _Event.fault_raised:
                self.meter.active = False
            if self.progress is not None:
                fault = c.fault
                kind = {_Event.step_completed: "step", _Event.fault_raised: "fault"}.get(e.kind, "phase")
                self.progress(
                    RunProgress(
                        kind,
                        e.step if e.kind == _Event.step_completed else c.completed_step,
                        c.last_step,
                        _co.phase_name(e.phase if e.kind == _Event.phase_changed else c.phase),
                        (e.time_ns - self._t0) * 1e-9,
                        fault.description if fault else "",
                    )
                )

    def _result(self, recorder) -> RunResult:
        c = self.controller
        fault = c.fault
        stats = c.stats
        duration = (self._end - self._t0) * 1e-9
        motion = (self._end - c.enabled_ns) * 1e-9 if c.enabled_ns >= 0 else -1.0
        axis = self.meter.axis
        mm = 0.0
        if axis >= 0:
            m = self.plan.manipulator
            per_mm = m.counts_per_rev / (m.feed_lead if axis == m.axes - 1 else m.cable_lead)
            mm = self.meter.max / per_mm
        reason = fault.description if fault else ""
        if self.bus_errors and fault and fault.kind == _co.FaultClass.bus_error:
            reason += f" ({self.bus_errors[0]})"
        return RunResult(
            completed=c.status == _Status.completed,
            reason=reason,
            fault=fault if fault else None,
            completed_step=c.completed_step,
            last_step=c.last_step,
            duration_s=duration,
            motion_s=motion,
            frames_sent=stats.frames_sent,
            frames_received=stats.frames_received,
            # continuous: the controller's own check against the set-point of the SYNC before
            max_following_error=float(stats.max_following_error) if c.continuous else self.meter.max,
            following_error_axis=axis,
            following_error_step=self.meter.step,
            max_following_error_mm=mm,
            overruns=self.overruns,
            cycles=self.cycles,
            standstill_confirmed=c.standstill_confirmed,
            axes_standing_still=c.axes_standing_still,
            axes=c.axes,
            stats=stats,
            history=self.history_path,
            history_error=recorder.error,
            signal=self._signal,
            notes=tuple(self.notes),
            continuous=c.continuous,
        )

    def sent_frames(self) -> list[tuple[int, CanFrame]]:
        """(time_ns, frame) of every frame sent (needs ``record_frames=True``)."""
        if self.frames is None:
            raise RuntimeError("sent_frames: the runner was made without record_frames=True")
        return [(t, f) for t, f, d in self.frames if d == "Tx"]


def run_plan(plan, bus, **kwargs) -> RunResult:
    """``PlanRunner(plan, bus, **kwargs).run()``."""
    return PlanRunner(plan, bus, **kwargs).run()

"""``serpentine teleop``: fly the arm by hand, live (docs/design.md §14), on simulated drives or
any python-can bus.

Every operator period (default 50 ms) one command, from an input log, a gamepad or the terminal
keyboard, goes through the C++ online executor (the planner in the loop) into the Controller's
online continuous motion (cyclic synchronous position) inside the loop of ``serpentine run``
(:class:`serpentine.can.teleop_runner.TeleopRunner`, the executable's ``serpentine-can teleop``
semantics): waypoints are streamed as they come, the dead-man's release halts, every waypoint the
arm passes is committed to the history (row j = the planner's history entry j, so
``serpentine-can retract`` works afterwards), refusals and the other operator events are logged
with the planner's reason. Exit 0 when the session is done, 5 when the input is gone.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import threading

from .types import EXIT_BUS_UNAVAILABLE, EXIT_INVALID_INPUT, EXIT_USAGE

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    from .types import positive_float, whole_number

    p = sub.add_parser(
        "teleop",
        help="fly the arm by hand, live: an input log, a gamepad or the keyboard, on simulated or "
        "real drives",
        description="Manual navigation: each control period one operator command (t, yaw, pitch, feed, "
        "enable, and the buttons quick_stop, aim) goes through the online executor into the drives' "
        "continuous motion (cyclic synchronous position), every step committed to the history. Exit 0 "
        "when the session is done, 5 when the input is gone, else serpentine-can's codes.",
    )
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument(
        "--simulate",
        action="store_true",
        help="simulated CSP drives on python-can's virtual bus, simulated time",
    )
    where.add_argument(
        "--bus", metavar="INTERFACE:CHANNEL", help="python-can bus, e.g. socketcan:can0, pcan:PCAN_USBBUS1"
    )
    p.add_argument(
        "--bitrate", type=whole_number(10_000, 8_000_000), help="bit rate for adapters that need it"
    )
    p.add_argument(
        "--input",
        metavar="FILE.jsonl|js:DEV|evdev:DEV|keyboard",
        required=True,
        help="an input log to fly, or a gamepad flown live: js:/dev/input/jsN or evdev:/dev/input/eventN "
        "(Xbox layout: RB held = enable, right stick y = feed, left stick = yaw/pitch, LB = aim, "
        "B = quick stop), or the terminal keyboard: keyboard (space = enable, w/s = feed, arrows = "
        "yaw/pitch, a = aim, q = quick stop)",
    )
    p.add_argument("--history", metavar="FILE", help="SQLite history: one durable row per planner step")
    p.add_argument("--manipulator", metavar="FILE", help="manipulator TOML file (default: the prototype)")
    p.add_argument(
        "--record", metavar="FILE.jsonl", help="write the sample each period used (replays the same)"
    )
    p.add_argument(
        "--period-ms",
        type=whole_number(1, 1000),
        default=50,
        metavar="MS",
        help="operator period: one command, one step (default 50)",
    )
    p.add_argument("--tip-speed", type=positive_float, default=20.0, metavar="MM_S", help="mm/s at full feed")
    p.add_argument(
        "--turn-rate", type=positive_float, default=3.0, metavar="DEG_S", help="deg/s at full yaw/pitch"
    )
    p.add_argument(
        "--aim-rate", type=positive_float, default=10.0, metavar="DEG_S", help="deg/s while aiming"
    )
    p.add_argument(
        "--max-steps",
        type=whole_number(1, 10_000_000),
        default=100_000,
        metavar="N",
        help="the session's most moves (default 100000): the session ends there, as the log's end",
    )
    p.add_argument(
        "--cycle-us",
        type=whole_number(100, 100_000),
        default=1000,
        metavar="US",
        help="drive loop period (default 1000)",
    )
    p.add_argument(
        "--sync-ms", type=whole_number(1, 255), default=10, metavar="MS", help="SYNC = set-point period (10)"
    )
    p.set_defaults(run=_cmd_teleop)
    return p


def _cmd_teleop(args) -> int:
    from .. import can as scan
    from .. import teleop
    from ..can.teleop_runner import TeleopRunner
    from ..errors import InputError
    from ..manipulator import Manipulator
    from ..plan import PlanFileError

    def fail(code: int, words: str) -> int:
        print(f"serpentine teleop: error: {words}", file=sys.stderr)
        return code

    if args.sync_ms * 1000 < args.cycle_us:
        return fail(EXIT_USAGE, "--sync-ms: expected at least one loop cycle")
    if args.period_ms < args.sync_ms:
        return fail(
            EXIT_USAGE,
            f"--period-ms {args.period_ms} is shorter than --sync-ms {args.sync_ms}: expected at least one "
            "set-point per operator period",
        )
    live = args.input.startswith(("js:", "evdev:")) or args.input == "keyboard"
    try:
        if args.manipulator is not None:
            m = Manipulator.from_toml(args.manipulator)
        else:  # the history's arm (as serpentine-can teleop), else the prototype
            m = _history_manipulator(args.history) or Manipulator.prototype()
    except (scan.HistoryError, PlanFileError) as exc:
        return fail(EXIT_INVALID_INPUT, str(exc))
    except (OSError, ValueError) as exc:
        return fail(EXIT_INVALID_INPUT, f"--manipulator: {exc}")
    rates = teleop.Rates(args.period_ms * 1e-3, args.tip_speed, args.turn_rate, args.aim_rate)
    with contextlib.ExitStack() as stack:
        if args.input == "keyboard":
            try:
                stack.enter_context(teleop.cbreak(sys.stdin.fileno()))  # restored on any exit
            except OSError as exc:
                return fail(EXIT_USAGE, str(exc))
            source = teleop.KeyboardSource(sys.stdin.fileno())
            print(f"teleop: flying live from the keyboard: {teleop.keyboard.HELP}", file=sys.stderr)
        elif live:
            try:
                source = teleop.DeviceSource.open(args.input)
            except InputError as exc:  # not there, not readable: as an input file that is not
                return fail(EXIT_INVALID_INPUT, str(exc))
            stack.callback(source.close)
            print(
                f"teleop: flying live from {args.input}: hold RB (enable), right stick y feeds, left stick "
                "steers, LB aims, B quick stop; Ctrl-C ends the session",
                file=sys.stderr,
            )
        else:
            source = args.input
        if args.simulate:
            network = scan.SimulatedNetwork.for_manipulator(m, supported_modes=scan.CSP_DRIVE_MODES)
            stack.callback(network.close)
            bus = network.host_bus()
            if live:  # a person at the stick: the drives run in real time
                network.start(period=args.cycle_us * 1e-6)
                clock = scan.MonotonicClock()
                where = f"{len(network.drives)} simulated drives on virtual:{network.channel}, real time"
            else:
                clock = network.clock()
                where = f"{len(network.drives)} simulated drives on virtual:{network.channel}, simulated time"
        else:
            kwargs = {} if args.bitrate is None else {"bitrate": args.bitrate}
            try:
                bus = scan.open_bus(args.bus, **kwargs)
            except Exception as exc:  # python-can raises many kinds for a missing adapter or driver
                return fail(EXIT_BUS_UNAVAILABLE, f"cannot open --bus {args.bus}: {exc}")
            stack.callback(bus.shutdown)
            clock = scan.MonotonicClock()
            where = f"bus {args.bus}"
        status = _Status(m, sys.stderr)
        stack.callback(status.close)
        try:
            runner = TeleopRunner(
                m,
                bus,
                source,
                rates=rates,
                config=scan.default_config(sync_ms=args.sync_ms),
                clock=clock,
                period=args.cycle_us * 1e-6,
                history=args.history,
                simulated=args.simulate,
                handle_signals=True,
                tell=status.tell,
                on_period=status.period if status.tty else None,
                max_steps=args.max_steps,
            )
        except (InputError, ValueError) as exc:
            return fail(EXIT_INVALID_INPUT, str(exc))
        print(f"teleop: {args.input}, period {args.period_ms} ms, {m.axes} axes; {where}")
        try:
            result = runner.run()
        except scan.HistoryError as exc:
            return fail(EXIT_INVALID_INPUT, str(exc))
        status.close()
        if args.record is not None:
            teleop.write_input_log(args.record, result.flown.samples)
        for line in result.summary_lines():
            print(line)
        if args.record is not None:
            print(f"record             {args.record} ({len(result.flown.samples)} samples)")
        if result.end == "quick_stop":
            print(f"serpentine teleop: quick stop: {result.why}", file=sys.stderr)
        elif not result.run.completed:
            print(f"serpentine teleop: FAULT: {result.run.reason}", file=sys.stderr)
        elif result.end == "input_lost":
            print(f"serpentine teleop: input lost: {result.why}", file=sys.stderr)
        return result.exit_code


def _history_manipulator(path):
    """The manipulator of the plan an existing history holds, or None (no history, or a new one)."""
    from ..can import History
    from ..plan import parse_plan

    if path is None or not os.path.exists(path):
        return None
    history = History(path, create=False)
    try:
        text = history.meta("plan_text")
    finally:
        history.close()
    return parse_plan(text, source=f"history {path}: its plan").manipulator if text else None


class _Status:
    """What the operator sees: every event as a line on stdout; on a terminal, a one-line live status
    on stderr (time, tip, base, feed, the joint angle closest to its limit, the last refusal)."""

    def __init__(self, m, stream):
        self.stream = stream
        self.tty = stream.isatty()
        self.limits = _joint_limits(m)
        self.refusal = ""
        self._drawn = False
        self._lock = threading.Lock()  # tell() comes from the history's thread, period() from the loop

    def tell(self, line: str) -> None:
        with self._lock:
            if self.tty and self._drawn:
                self.stream.write("\r\033[K")
                self.stream.flush()
            print(line, flush=True)

    def period(self, result, arrangement, command) -> None:
        if result.event == "refused":
            self.refusal = result.message
        tip = ", ".join(f"{v:.1f}" for v in arrangement.tip)
        line = (
            f"t {result.time:7.2f} s  tip ({tip})  base {arrangement.base:7.2f} mm  "
            f"feed {command.feed:+.2f}  "
            f"{_closest_limit(arrangement.angles, self.limits)}  {self.refusal[:60]}"
        )
        with self._lock:
            self.stream.write(f"\r{line}\033[K")
            self.stream.flush()
            self._drawn = True

    def close(self) -> None:
        with self._lock:
            if self.tty and self._drawn:
                self.stream.write("\n")
                self._drawn = False


def _joint_limits(m):
    import numpy as np

    return np.column_stack([np.asarray(m.yaw_limit, float), np.asarray(m.pitch_limit, float)])


def _closest_limit(angles, limits) -> str:
    """The joint angle nearest its limit, as a share of it: ``J3 pitch 74%``."""
    import numpy as np

    share = np.abs(np.asarray(angles, float)) / limits
    j, c = np.unravel_index(int(np.argmax(share)), share.shape)
    return f"J{j + 1} {'pitch' if c else 'yaw'} {100 * share[j, c]:3.0f}%"

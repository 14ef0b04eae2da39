"""``serpentine teleop``: fly the arm by hand (docs/design.md §14), here from an input log on
simulated drives.

The C++ executor flies the log on the control clock (serpentine.teleop.replay): each period's
command becomes one planner motion within the drives' limits, or a refusal that holds the arm.
The arrangements it reaches are then executed on the simulated CiA 402 drives (the C++ drive
simulator, one per node, on python-can's virtual bus, simulated time) by the controller of
``serpentine run``, which commits every completed step to the SQLite history; the operator's
events (refusals with the planner's reason, dead-man, stale input) go into its events table.
Live sources: a gamepad (js:DEV, evdev:DEV) or the terminal keyboard (keyboard); real buses are
not wired yet.
"""

from __future__ import annotations

import argparse
import sys

from .types import EXIT_INVALID_INPUT

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    from .types import positive_float, whole_number

    p = sub.add_parser(
        "teleop",
        help="fly the arm by hand from an input log (JSON lines) on simulated drives",
        description="Manual navigation: an input log (one JSON object per control period: t, yaw, pitch, "
        "feed, enable, and the buttons quick_stop, aim) flown through the online executor and executed on "
        "simulated CiA 402 drives, every step committed to the history. Exit 0 when the session is done.",
    )
    p.add_argument("--simulate", action="store_true", help="simulated drives on python-can's virtual bus")
    p.add_argument(
        "--input",
        metavar="FILE.jsonl|js:DEV|evdev:DEV|keyboard",
        required=True,
        help="an input log to fly, or a gamepad flown live: js:/dev/input/jsN or evdev:/dev/input/eventN "
        "(Xbox layout: RB held = enable, right stick y = feed, left stick = yaw/pitch, LB = aim, "
        "B = quick stop), or the terminal keyboard: keyboard (space = enable, w/s = feed, arrows = "
        "yaw/pitch, a = aim, q = quick stop)",
    )
    p.add_argument("--history", metavar="FILE", help="SQLite history: one durable row per completed step")
    p.add_argument("--manipulator", metavar="FILE", help="manipulator TOML file (default: the prototype)")
    p.add_argument(
        "--record", metavar="FILE.jsonl", help="write the sample each period used (replays the same)"
    )
    p.add_argument(
        "--period-ms",
        type=whole_number(1, 1000),
        default=50,
        metavar="MS",
        help="control period (default 50)",
    )
    p.add_argument("--tip-speed", type=positive_float, default=20.0, metavar="MM_S", help="mm/s at full feed")
    p.add_argument(
        "--turn-rate", type=positive_float, default=3.0, metavar="DEG_S", help="deg/s at full yaw/pitch"
    )
    p.add_argument(
        "--aim-rate", type=positive_float, default=10.0, metavar="DEG_S", help="deg/s while aiming"
    )
    p.add_argument(
        "--cycle-us",
        type=whole_number(100, 100_000),
        default=1000,
        metavar="US",
        help="drive loop period (default 1000)",
    )
    p.set_defaults(run=_cmd_teleop)
    return p


def _cmd_teleop(args) -> int:
    from .. import can as scan
    from .. import teleop
    from ..manipulator import Manipulator
    from ..plan import plan_motion

    if not args.simulate:
        print(
            "serpentine teleop: error: expected --simulate (real buses are not wired to teleop yet)",
            file=sys.stderr,
        )
        return 2
    m = Manipulator.prototype() if args.manipulator is None else Manipulator.from_toml(args.manipulator)
    rates = teleop.Rates(args.period_ms / 1000.0, args.tip_speed, args.turn_rate, args.aim_rate)
    if args.input.startswith(("js:", "evdev:")) or args.input == "keyboard":
        try:
            flown = _fly_live(m, args.input, rates)
        except OSError as exc:
            print(f"serpentine teleop: error: {exc}", file=sys.stderr)
            return 2
    else:
        flown = teleop.replay(m, args.input, rates=rates)
    if args.record is not None:
        teleop.write_input_log(args.record, flown.samples)
    moves = len(flown.arrangements) - 1
    print(
        f"teleop: {args.input}: {flown.periods} periods of {args.period_ms} ms, {moves} moves, "
        f"{sum(e.kind == 'refused' for e in flown.events)} refused periods"
    )
    told = _told(flown.events)
    for e, periods in told:
        again = f" ({periods} periods)" if periods > 1 else ""
        print(f"  t = {e.time:8.3f} s  after move {e.moves}: {e.message}{again}")
    plan = plan_motion(m, flown.arrangements)
    network = scan.SimulatedNetwork.for_plan(plan)
    try:
        runner = scan.PlanRunner(
            plan,
            network.host_bus(),
            config=scan.default_config(),
            clock=network.clock(),
            period=args.cycle_us * 1e-6,
            history=args.history,
            simulated=True,
            handle_signals=True,
        )
        result = runner.run()
    except (ValueError, scan.HistoryError) as exc:
        print(f"serpentine teleop: error: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    finally:
        network.close()
    if args.history is not None and result.completed:
        with scan.History(args.history) as history:
            history.log_event(
                "teleop", None, f"input log {args.input}: {flown.periods} periods, {moves} moves"
            )
            for e, periods in told:
                again = (
                    f" ({periods} periods from t = {e.time:.3f} s)"
                    if periods > 1
                    else f" (t = {e.time:.3f} s)"
                )
                history.log_event(f"teleop_{e.kind}", e.moves, e.message + again)
    for line in result.summary_lines():
        print(line)
    if not result.completed:
        print(f"serpentine teleop: FAULT: {result.reason}", file=sys.stderr)
    return result.exit_code


def _fly_live(m, spec: str, rates):
    """The gamepad or the terminal keyboard flown live in the planner loop (wall clock), a
    one-line status on stderr, until quick stop, the device is gone or Ctrl-C."""
    import contextlib

    from .. import teleop

    with contextlib.ExitStack() as stack:
        if spec == "keyboard":
            stack.enter_context(teleop.cbreak(sys.stdin.fileno()))  # restored on any exit
            source = teleop.KeyboardSource(sys.stdin.fileno())
            help_line = f"teleop: flying live from the keyboard: {teleop.keyboard.HELP}"
        else:
            source = teleop.DeviceSource.open(spec)
            stack.callback(source.close)
            help_line = (
                f"teleop: flying live from {spec}: hold RB (enable), right stick y feeds, left stick "
                "steers, LB aims, B quick stop; Ctrl-C ends the session"
            )
        print(help_line, file=sys.stderr)
        return _fly_with_status(m, source, rates)


def _fly_with_status(m, source, rates):
    from .. import teleop

    tty = sys.stderr.isatty()
    last = [""]

    def status(result, arrangement) -> None:
        if result.event == "refused":
            last[0] = result.message
        if tty:
            tip = ", ".join(f"{v:.1f}" for v in arrangement.tip)
            line = f"t {result.time:7.2f} s  tip ({tip})  base {arrangement.base:7.2f} mm  {result.motion}"
            sys.stderr.write(f"\r{line}  {last[0][:60]}\033[K")
        elif result.event != "none":
            print(f"t {result.time:7.2f} s  {result.message}", file=sys.stderr)

    try:
        return teleop.fly_live(m, source, rates=rates, on_period=status)
    finally:
        if tty:
            sys.stderr.write("\n")


def _told(events) -> list:
    """The events as the operator is told them: a refusal repeated period after period (the
    operator holding the stick into a limit) once, with the number of periods it lasted."""
    out = []
    for e in events:
        if out and out[-1][0].message == e.message and out[-1][0].moves == e.moves:
            out[-1][1] += 1
        else:
            out.append([e, 1])
    return [(e, n) for e, n in out]

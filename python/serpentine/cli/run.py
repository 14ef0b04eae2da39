"""``serpentine run``: execute a motion plan on CiA 402 drives, simulated or real.

``--simulate`` runs the plan in this process against simulated drives (the C++ drive simulator,
one per node, standing at the plan's start) on python-can's virtual bus, in simulated time
unless ``--realtime``; ``--bus INTERFACE:CHANNEL`` runs it on real drives through any python-can
adapter (``socketcan:can0``, ``pcan:PCAN_USBBUS1``, ``slcan:/dev/ttyACM0``, ...). The
controller is the serpentine-can executable's; so are the options, the history file and the
exit codes (0 done, 10 + the fault class after a fault, 130 / 143 after SIGINT / SIGTERM).

A progress bar goes to stderr (tqdm on a terminal; one plain line per tenth of the run when
stderr is not one), the summary to stdout: steps, duration, frames sent and received, the largest
following error, and the fault in words.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from ..view import add_view_option, hold, open_beside
from .types import EXIT_BUS_UNAVAILABLE, EXIT_INVALID_INPUT, EXIT_USAGE, add_timing_options, whole_number

__all__ = ["add_parser", "ProgressBar"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser(
        "run",
        help="execute a motion plan on CiA 402 drives (simulated, or through a python-can bus)",
        description="Execute a plan file on the arm's CiA 402 drives as its motion line says (continuous: "
        "cyclic synchronous position; stop-and-go: profile position), with the controller of serpentine-can. "
        "--simulate: simulated drives in this process; --bus: "
        "real drives through python-can. Exit 0 when every step is done, 10 + the fault class after a fault.",
    )
    p.add_argument(
        "plan", metavar="PLAN", help="the plan file (serpentine follow ... --plan FILE, or plan.write_plan)"
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="simulated drives (one per node, at the plan's start) on python-can's virtual bus",
    )
    p.add_argument(
        "--bus",
        metavar="INTERFACE:CHANNEL",
        help="python-can bus, e.g. socketcan:can0, pcan:PCAN_USBBUS1, slcan:/dev/ttyACM0 "
        "(with --simulate: virtual:NAME names the virtual channel)",
    )
    p.add_argument(
        "--bitrate", type=whole_number(1000, 1_000_000), help="bit rate for adapters that set it, bit/s"
    )
    p.add_argument("--history", metavar="FILE", help="SQLite history: one durable row per completed step")
    p.add_argument(
        "--log", metavar="FILE", help="write every frame sent and received (candump -l; .asc: Vector ASC)"
    )
    p.add_argument(
        "--approach", action="store_true", help="move to the plan's start first instead of requiring it"
    )
    p.add_argument("--steps", type=whole_number(1, 100_000_000), metavar="N", help="run steps 0..N-1 only")
    p.add_argument(
        "--motion",
        choices=("profile", "continuous"),
        help="how the steps are run (default: the plan's motion line): profile: stop-and-go, one profile "
        "position move per step; continuous: set-points streamed every SYNC in cyclic synchronous "
        "position (if a drive lacks it, 0x6502 bit 7, the whole run is profile position and says so)",
    )
    p.add_argument(
        "--realtime", action="store_true", help="with --simulate: run on the wall clock, drives in a thread"
    )
    add_timing_options(p)
    p.add_argument(
        "--eds",
        action="append",
        default=[],
        metavar="NODE=FILE",
        help="the EDS / DCF of the drive at NODE: only objects it has are written (repeatable); "
        "drives without one are probed by SDO",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_view_option(p)
    p.set_defaults(run=_cmd_run)
    return p


class ProgressBar:
    """The progress of a run on stderr: a tqdm bar on a terminal; elsewhere (a pipe, a log file)
    one plain line per tenth of the run, a fault at once, and the end, with no escape codes."""

    def __init__(self, stream=None, label: str = "run"):
        self.stream = sys.stderr if stream is None else stream
        self.label = label
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty())
        self._tenth = -1
        self._bar = None

    def update(self, p) -> None:
        """Takes a :class:`serpentine.can.RunProgress`."""
        done = max(p.completed_step + 1, 0)
        total = p.last_step + 1
        what = f"step {p.completed_step} done" if p.event == "step" else p.phase
        status = f"{p.time_s:7.2f} s  {what}" + ("  FAULT" if p.fault else "")
        if self.tty:
            if self._bar is None:
                from tqdm import tqdm

                self._bar = tqdm(total=total, unit="step", desc=self.label, file=self.stream, leave=True)
            self._bar.set_postfix_str(status, refresh=False)
            self._bar.update(done - self._bar.n)
            return
        fraction = min(max(done / total if total else 1.0, 0.0), 1.0)
        tenth = int(math.floor(10 * fraction + 1e-9))
        if tenth > self._tenth or p.fault:
            self._tenth = tenth
            self.stream.write(f"{self.label}: {done}/{total} steps {100 * fraction:3.0f}%  {status}\n")
            self.stream.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _cmd_run(args) -> int:
    from .. import can as scan
    from ..plan import PlanFileError, read_plan

    if not args.simulate and args.bus is None:
        print(
            "serpentine run: error: expected --simulate (simulated drives) "
            "or --bus INTERFACE:CHANNEL (real drives)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.simulate and args.bus is not None and not args.bus.startswith("virtual:"):
        print(
            "serpentine run: error: --simulate runs the drives on python-can's virtual bus; "
            f"--bus {args.bus} "
            "is a real adapter (drop --simulate to use it)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.realtime and not args.simulate:
        print(
            "serpentine run: error: --realtime belongs to --simulate (real buses always run in real time)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.view is not None and args.history is None:
        print("serpentine run: error: --view follows the run's history: give --history FILE", file=sys.stderr)
        return EXIT_USAGE
    if args.sync_ms * 1000 < args.cycle_us:
        print("serpentine run: error: --sync-ms: expected at least one loop cycle", file=sys.stderr)
        return EXIT_USAGE
    try:
        plan = read_plan(args.plan)
    except PlanFileError as exc:
        print(f"serpentine run: error: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    config = scan.default_config(
        sync_ms=args.sync_ms,
        approach=args.approach,
        steps=args.steps,
        sdo_timeout_ms=args.sdo_timeout_ms,
        pdo_timeout_ms=args.pdo_timeout_ms,
        step_margin_ms=args.step_margin_ms,
        heartbeat_ms=args.heartbeat_ms,
    )
    try:
        eds = dict(scan.parse_eds_option(text) for text in args.eds)
        drives = scan.drive_setups(eds)
    except ValueError as exc:
        print(f"serpentine run: error: --eds: {exc}", file=sys.stderr)
        return EXIT_USAGE if "NODE" in str(exc) else EXIT_INVALID_INPUT

    network = bus = view = None
    try:
        if args.simulate:
            channel = args.bus.partition(":")[2] if args.bus else None
            network = scan.SimulatedNetwork.for_plan(plan, channel=channel)
            bus = network.host_bus()
            where = f"{len(network.drives)} simulated drives on virtual:{network.channel}"
            if args.realtime:
                network.start(period=args.cycle_us * 1e-6)
                clock = scan.MonotonicClock()
                where += ", real time"
            else:
                clock = network.clock()
                where += ", simulated time"
        else:
            kwargs = {} if args.bitrate is None else {"bitrate": args.bitrate}
            try:
                bus = scan.open_bus(args.bus, **kwargs)
            except Exception as exc:  # python-can raises many kinds for a missing adapter or driver
                print(f"serpentine run: error: cannot open --bus {args.bus}: {exc}", file=sys.stderr)
                return EXIT_BUS_UNAVAILABLE
            clock = scan.MonotonicClock()
            where = f"bus {args.bus}"
        bar = None if args.no_progress else ProgressBar()
        view = open_beside(args.history, args.view)
        try:
            runner = scan.PlanRunner(
                args.plan,
                bus,
                config=config,
                clock=clock,
                period=args.cycle_us * 1e-6,
                history=args.history,
                progress=None if bar is None else bar.update,
                record_frames=args.log is not None,
                simulated=args.simulate,
                drives=drives,
                motion=args.motion,
            )
        except (PlanFileError, ValueError, scan.HistoryError) as exc:
            print(f"serpentine run: error: {exc}", file=sys.stderr)
            return EXIT_INVALID_INPUT
        print(
            f"run: {args.plan}: steps 0..{runner.controller.last_step} (step 0: the start), "
            f"{plan.target.shape[1]} axes; {where}"
        )
        started = time.perf_counter()
        try:
            result = runner.run()
        except scan.HistoryError as exc:
            print(f"serpentine run: error: {exc}", file=sys.stderr)
            return EXIT_INVALID_INPUT
        finally:
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - started
        if args.log is not None:
            records = [scan.LogRecord(t, f, "can0", d) for t, f, d in runner.frames]
            if args.log.lower().endswith(".asc"):
                scan.write_asc(args.log, records)
            else:
                scan.write_candump_log(args.log, records)
        for line in result.summary_lines():
            print(line)
        if args.log is not None:
            print(f"frame log          {args.log} ({len(runner.frames)} frames)")
        if clock is not None and getattr(clock, "simulated", False):
            print(f"wall time          {wall:.3f} s for {result.duration_s:.3f} s simulated")
        if not result.completed:
            print(f"serpentine run: FAULT: {result.reason}", file=sys.stderr)
        hold(view)
        return result.exit_code
    finally:
        if view is not None:
            view.close()
        if network is not None:
            network.close()
        elif bus is not None:
            bus.shutdown()

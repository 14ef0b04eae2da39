"""``serpentine encoders``: read the joint encoders and print the angles per joint in degrees.

By default the chain is simulated: a :class:`~serpentine.simulated_arm.SimulatedArm` follows a
scenario (the helix unless told otherwise), one planner step per sample, and the sampler
reads it through the simulated chips and the real decoder. ``--ft232h URL`` reads a real chain
through an FTDI FT232H instead (pyftdi needed).

``--zero`` measures the zero offsets of the straight arm instead
(:func:`serpentine.encoder_zero.measure_zero_offsets`) and records them in the manipulator file
(``[encoders] zero_offset_counts``), keeping the rest of it. The simulated chain then stands
straight, its chips reading ``--sim-zero`` (default: the file's offsets) at zero angle.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from .types import EXIT_INVALID_INPUT, UsageError, nonnegative_float, positive_float, positive_int

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``encoders`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser(
        "encoders",
        help="read the joint encoders (simulated chain, or an FT232H) and print the angles in degrees",
        description="Sample the AS5048A encoder chain every encoder period and print the joint angles "
        "(degrees). Without --ft232h the chain is simulated, on an arm following a scenario.",
    )
    p.add_argument("-n", "--samples", type=positive_int, help="samples to take (default 10; with --zero 50)")
    p.add_argument(
        "--zero",
        action="store_true",
        help="measure the zero offsets of the straight, still arm and write them into --manipulator FILE",
    )
    p.add_argument(
        "--ft232h", metavar="URL", help="read a real chain through pyftdi, e.g. ftdi://ftdi:232h/1"
    )
    p.add_argument(
        "--spi-hz", type=positive_float, help="SPI clock, Hz (default the arm's spi_hz; at most 10 MHz)"
    )
    p.add_argument("--cs", type=int, default=0, help="FT232H chip-select line (default 0 = ADBUS3)")
    p.add_argument(
        "--manipulator", metavar="FILE", help="manipulator TOML file (encoder order, zero offsets)"
    )
    p.add_argument("--period", type=positive_float, help="sampling period, s (default the arm's period_s)")
    p.add_argument("--log", metavar="FILE", help="write the encoder log (JSON lines) to FILE")
    sim = p.add_argument_group("simulated chain")
    sim.add_argument("--scenario", default="helix", help="scenario the simulated arm follows (default helix)")
    sim.add_argument(
        "--noise", type=nonnegative_float, default=1.0, help="encoder noise, counts rms (default 1)"
    )
    sim.add_argument("--cable-stiffness", type=positive_float, help="cable stiffness, N/mm (default rigid)")
    sim.add_argument("--backlash", type=nonnegative_float, default=0.0, help="cable drive backlash, mm")
    sim.add_argument(
        "--sim-zero",
        type=_raw_count,
        nargs="+",
        metavar="COUNTS",
        help="raw reading of the simulated chips at zero angle: one, or one per device "
        "(default: the manipulator file's zero offsets)",
    )
    p.set_defaults(run=_cmd_encoders)
    return p


def _raw_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of counts, got {text!r}") from None
    if not 0 <= value < 16384:
        raise argparse.ArgumentTypeError(f"expected 0 .. 16383 counts, got {value}")
    return value


def _ft232h(args, m, chain):
    """The FT232H transport; UsageError when it cannot be opened."""
    from ..encoders import FT232HTransport

    try:
        return FT232HTransport(
            args.ft232h, chain.devices, frequency=args.spi_hz or m.spi_frequency, cs=args.cs
        )
    except ImportError as exc:
        raise UsageError(str(exc)) from None
    except Exception as exc:  # pyftdi's USB errors are of several unrelated types
        raise UsageError(f"--ft232h {args.ft232h}: cannot open it ({exc})") from None


def _cmd_encoders(args) -> int:
    from ..encoders import EncoderChain, EncoderLogWriter, Sampler
    from ..manipulator import Manipulator

    if args.zero:
        return _cmd_zero(args)
    if args.sim_zero is not None:
        raise UsageError("--sim-zero belongs to --zero (the simulated chain reads the file's offsets)")
    m = Manipulator.prototype() if args.manipulator is None else Manipulator.from_toml(args.manipulator)
    chain = EncoderChain(m)
    before = None
    if args.ft232h:
        transport = _ft232h(args, m, chain)
        source = args.ft232h
    else:
        transport, before = _simulation(m, chain, args)
        source = f"simulated chain, arm following {args.scenario!r}"
    log = EncoderLogWriter(args.log, chain, transport=source, period=args.period) if args.log else None
    sampler = Sampler(chain, transport, period=args.period, log=log)
    names = [f"{j}.{axis}" for j in range(1, m.sections + 1) for axis in ("yaw", "pitch")]
    print(f"{chain.devices} encoders from {source}, every {sampler.period * 1e3:g} ms; angles in degrees")
    print(f"{'sample':>6}  {'t s':>7}  " + "  ".join(f"{name:>8}" for name in names))
    t0 = None
    try:
        for s in sampler.iter_samples(args.samples or 10, before=before):
            t0 = s.t_ns if t0 is None else t0
            t = (s.t_ns - t0) / 1e9
            if s.ok:
                row = "  ".join(f"{math.degrees(v):>8.3f}" for v in s.angles.reshape(-1))
            else:
                row = f"rejected: {s.message}"
            print(f"{s.index:>6}  {t:>7.3f}  {row}")
            for note in s.notes:
                print(f"{'':>6}  {'':>7}  note: {note}")
    finally:
        transport.close()
        if log is not None:
            log.close()
    rejected = sum(sampler.rejections.values())
    reasons = ", ".join(f"{k} {v}" for k, v in sorted(sampler.rejections.items()))
    print(
        f"{sampler.samples_taken} samples, {rejected} rejected{' (' + reasons + ')' if reasons else ''}, "
        f"{sampler.overruns} overruns"
    )
    if log is not None:
        print(f"log: {args.log}")
    return 0


def _simulation(m, chain, args):
    """The simulated transport, and a ``before(i)`` moving a simulated arm along the scenario."""
    from .. import scenarios
    from ..encoders import SimulatedTransport
    from ..simulated_arm import SimulatedArm

    scenario = scenarios.get(args.scenario)
    if args.manipulator is not None:
        scenario = scenario.for_manipulator(m)
    _, arrangements = scenario.run()
    transport = SimulatedTransport(chain, noise_counts=args.noise)
    arm = SimulatedArm(
        m,
        cable_stiffness=math.inf if args.cable_stiffness is None else args.cable_stiffness,
        backlash=args.backlash,
        transport=transport,
    )
    last = len(arrangements) - 1

    def before(i: int):
        a = arrangements[min(i, last)]  # one planner step per sample, then hold the last
        arm.command(a.angles, a.base)
        return np.asarray(a.angles)

    return transport, before


def _cmd_zero(args) -> int:
    """``--zero``: measure the straight arm's zero offsets and write them into the file."""
    from ..encoder_zero import ZeroingError, measure_zero_offsets, write_zero_offsets
    from ..encoders import EncoderChain, SimulatedTransport
    from ..manipulator import Manipulator

    if args.manipulator is None:
        raise UsageError(
            "--zero writes the offsets into a manipulator file: give --manipulator FILE "
            "(`serpentine init FILE` makes one)"
        )
    if args.log is not None:
        raise UsageError("--log belongs to reading the encoders, not to --zero")
    m = Manipulator.from_toml(args.manipulator)
    samples = args.samples or 50
    if args.ft232h:
        if args.sim_zero is not None:
            raise UsageError("--sim-zero sets the simulated chips; a real chain reads what it reads")
        transport = _ft232h(args, m, EncoderChain(m))
        source = args.ft232h
    else:
        true_zero = m.encoder_zero if args.sim_zero is None else args.sim_zero
        if len(true_zero) not in (1, 2 * m.sections):
            raise UsageError(f"--sim-zero: expected 1 or {2 * m.sections} counts, got {len(true_zero)}")
        true_zero = list(true_zero) * (2 * m.sections if len(true_zero) == 1 else 1)
        chips = Manipulator(**{**m.keywords(), "encoder_zero": true_zero})
        transport = SimulatedTransport(EncoderChain(chips), noise_counts=args.noise)
        transport.set_joint_angles(np.zeros((m.sections, 2)))  # the straight arm
        source = "simulated chain on the straight arm"
    print(f"zero offsets of {2 * m.sections} encoders from {source}: {samples} samples")
    try:
        result = measure_zero_offsets(m, transport, samples, period=args.period)
    except ZeroingError as exc:
        print(f"serpentine encoders: error: {exc}; {args.manipulator} left as it was", file=sys.stderr)
        return EXIT_INVALID_INPUT
    finally:
        transport.close()
    chain = EncoderChain(m)
    print(f"{'device':>6}  {'joint':<8}  {'offset':>6}  {'spread':>6}  {'was':>6}")
    for d in range(chain.devices):
        print(
            f"{d:>6}  {chain.device_name(d):<8}  {result.offsets[d]:>6}  {result.spread[d]:>6.2f}  "
            f"{m.encoder_zero[d]:>6}"
        )
    rejected = sum(result.rejected.values())
    reasons = ", ".join(f"{k} {v}" for k, v in result.rejected.items())
    print(
        f"{result.samples} samples, {result.accepted} averaged, {rejected} rejected"
        + (f" ({reasons})" if reasons else "")
        + "; spread: standard deviation of the readings, counts"
    )
    old = write_zero_offsets(args.manipulator, result.offsets)
    print(
        f"wrote {args.manipulator}: [encoders] zero_offset_counts = "
        f"[{', '.join(map(str, result.offsets))}] (was {old}); the rest of the file, comments "
        "included, is unchanged"
    )
    return 0

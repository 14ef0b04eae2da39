"""The ``serpentine`` command line. Each subcommand is a small function over the library."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys

import numpy as np

from . import cli_encoders, cli_init, cli_run
from .analysis import check_bend_limit_deg, check_section_length
from .cli_types import UsageError, finite_float, output_file, positive_float, positive_int
from .demo import add_demo_command
from .errors import InputError, ManipulatorError
from .manipulator import Manipulator
from .urdf import add_urdf_command
from .view import add_view_command

__all__ = ["main"]


def _load(path: str | None) -> Manipulator:
    return Manipulator.prototype() if path is None else Manipulator.from_toml(path)


def _values(array, unit: str, fmt: str = "{:g}", scale: float = 1.0) -> str:
    values = np.asarray(array) / scale
    if np.all(values == values.flat[0]):
        return fmt.format(values.flat[0]) + f" {unit}" + (f" (all {values.size})" if values.size > 1 else "")
    return ", ".join(fmt.format(v) for v in values) + f" {unit}"


def info_text(m: Manipulator, source: str) -> str:
    """The readable table that ``serpentine info`` prints."""
    deg = math.pi / 180
    rows = [
        ("source", source),
        ("sections", f"{m.sections}"),
        ("section length", _values(m.length, "mm")),
        ("arm length", f"{m.arm_length:g} mm"),
        ("yaw limit", _values(m.yaw_limit, "deg", "{:.4g}", deg)),
        ("pitch limit", _values(m.pitch_limit, "deg", "{:.4g}", deg)),
        ("total bend limit", "none" if m.total_bend_limit is None else f"{m.total_bend_limit / deg:.4g} deg"),
        ("cables", f"{3 * m.sections} (3 per section, 120 deg apart)"),
        ("cable circle radius r", f"{m.cable_radius:g} mm"),
        ("disc offset h", f"{m.disc_offset:g} mm (straight gap {2 * m.disc_offset:g} mm)"),
        ("cable phase", _values(m.cable_phase, "deg", "{:.4g}", deg)),
        ("rail stroke", f"{m.rail_stroke:g} mm along +Y"),
        ("base height", f"{m.base_height:g} mm"),
        (
            "cable drives",
            f"lead {m.cable_lead:g} mm/rev, {m.counts_per_rev} counts/rev, "
            f"max {m.cable_max_velocity:g} mm/s, {m.cable_max_acceleration:g} mm/s^2",
        ),
        (
            "feed drive",
            f"lead {m.feed_lead:g} mm/rev, {m.counts_per_rev} counts/rev, "
            f"max {m.feed_max_velocity:g} mm/s, {m.feed_max_acceleration:g} mm/s^2",
        ),
        ("cable node ids", _node_ranges(m.cable_node_ids)),
        ("feed node id", f"{m.feed_node_id}"),
        (
            "encoders",
            f"{2 * m.sections} AS5048A in one SPI chain, every {m.encoder_period * 1e3:g} ms "
            f"at {m.spi_frequency / 1e6:g} MHz",
        ),
        ("encoder order", " ".join(f"{j}.{a}" for j, a in m.encoder_order)),
        ("encoder zero", _values(m.encoder_zero, "counts")),  # raw reading at zero angle
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"{k:<{width}}  {v}" for k, v in rows]
    lines.append("")
    lines.append(f"{'axis':>4}  {'node':>4}  {'what':<18}{'phi deg':>8}  {'counts/mm':>10}")
    for k in range(1, m.sections + 1):
        for i in range(3):
            axis = 3 * (k - 1) + i
            counts = m.cable_direction[axis] * m.counts_per_rev / m.cable_lead
            lines.append(
                f"{axis:>4}  {m.cable_node_ids[axis]:>4}  {f'section {k} cable {i}':<18}"
                f"{math.degrees(m.cable_angle(k, i)) % 360:>8.2f}  {counts:>10g}"
            )
    feed = m.feed_direction * m.counts_per_rev / m.feed_lead
    lines.append(f"{m.axes - 1:>4}  {m.feed_node_id:>4}  {'feed':<18}{'':>8}  {feed:>10g}")
    return "\n".join(lines)


def _node_ranges(ids) -> str:
    ids = list(ids)
    if ids == list(range(ids[0], ids[0] + len(ids))):
        return f"{ids[0]}..{ids[-1]}"
    return ", ".join(map(str, ids))


def _cmd_info(args) -> int:
    m = _load(args.file)
    print(info_text(m, args.file or "built-in prototype (the paper's arm)"))
    return 0


def _follow_setup(args):
    """The scenario to run, from a name or a CSV of points, on the arm the options describe.
    A named scenario keeps its shape on another arm; the points of a CSV stay where they are."""
    from . import scenarios

    named = args.scenario in scenarios.SCENARIOS
    if not named and not args.scenario.lower().endswith(".csv"):
        raise ValueError(
            f"{args.scenario!r} is neither a scenario ({', '.join(scenarios.SCENARIOS)}) "
            "nor a .csv file of points"
        )
    base = scenarios.get(args.scenario) if named else None
    m = _load(args.manipulator) if args.manipulator or not named else base.manipulator
    if args.sections is not None or args.length is not None:
        m = _resized(m, args.sections or m.sections, args.length or float(m.length[0]))
    if named:
        scenario = base if m is base.manipulator else base.for_manipulator(m)
    else:
        scenario = scenarios.Scenario(
            args.scenario, f"points of {args.scenario}", m, scenarios.load_points(args.scenario), step=5.0
        )
    if args.step is not None:
        scenario = dataclasses.replace(scenario, step=args.step)
    return scenario


def _resized(m: Manipulator, sections: int, length: float) -> Manipulator:
    """The arm with another number of uniform sections; per-section and per-axis values that no
    longer fit (phases, node ids, encoder order) go back to their defaults."""
    data = m.to_dict()
    data["arm"] = {"sections": sections, "length_mm": length}
    for section, key in (
        ("cables", "phase_deg"),
        ("drives", "cable_node_ids"),
        ("drives", "feed_node_id"),
        ("encoders", "order"),
    ):
        data[section].pop(key, None)
    for section, key in (
        ("joints", "yaw_limit_deg"),
        ("joints", "pitch_limit_deg"),
        ("drives", "cable_direction"),
        ("encoders", "zero_offset_counts"),
    ):
        if isinstance(data[section].get(key), list):
            data[section].pop(key)
    return Manipulator.from_dict(data, source="--sections/--length")


class _FollowProgress:
    """A progress bar (tqdm, on stderr) for a follow long enough to wait for; tqdm leaves it out
    when stderr is not a terminal."""

    def __init__(self, enabled: bool):
        self.enabled, self.bar = enabled, None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            if not self.enabled or total < PROGRESS_MIN_STEPS:
                return
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, unit="step", desc="follow", file=sys.stderr, disable=None, leave=False
            )
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


#: A follow of at least this many steps shows a progress bar (about a second of planning).
PROGRESS_MIN_STEPS = 100_000


def _cmd_follow(args) -> int:
    from .analysis import summarize
    from .planner import Planner

    plot = None if args.plot is None else output_file(args.plot, "--plot")
    plan_file = None if args.plan is None else output_file(args.plan, "--plan")
    scenario = _follow_setup(args)
    planner = Planner(scenario.manipulator, track_deviation=True)
    start = planner.current
    progress = _FollowProgress(not args.no_progress)
    try:
        _, arrangements = scenario.run(planner, progress=progress)
    finally:
        progress.close()
    summary = summarize(arrangements, start=start)
    m = scenario.manipulator
    print(f"{scenario.name}: {scenario.description}")
    print(
        f"arm: {m.sections} sections x {m.length[0]:g} mm, step {scenario.step:g} mm, "
        f"{len(scenario.targets)} target points"
    )
    for line in summary.lines():
        print(line)
    if scenario.chamber is not None:
        offsets = np.concatenate([scenario.chamber.crossing_offsets(a.joints) for a in arrangements])
        print(
            f"hole clearance: the backbone crosses the wall at most {offsets.max():.2f} mm from the hole "
            f"centre (hole radius {scenario.chamber.radius:g} mm)"
        )
    if plan_file is not None:
        from .plan import write_plan

        try:
            plan = write_plan(plan_file, m, planner.history)
        except OSError as exc:
            raise InputError(f"--plan {plan_file}: cannot write it: {exc.strerror or exc}") from None
        print(
            f"plan: {plan_file} ({plan.steps} steps, step 0 = the start; "
            f"{plan.duration.sum():.2f} s of motion; serpentine-can check {plan_file})"
        )
    if plot is not None:
        from .plots import plot_run

        try:
            out = plot_run(
                planner.path,
                arrangements,
                plot,
                chamber=scenario.chamber,
                targets=None if scenario.script else scenario.targets,
                title=f"{scenario.name}: {m.sections} x {m.length[0]:g} mm, "
                f"max deviation {summary.max_deviation:.2f} mm",
            )
        except OSError as exc:
            raise InputError(f"--plot {plot}: cannot write it: {exc.strerror or exc}") from None
        print(f"figure: {out}")
    return 0


def _cmd_table(args) -> int:
    from .analysis import deviation_table

    rows = deviation_table(args.lengths, args.limits)
    print(
        "closed forms: max chord deviation delta = (L/2) tan(theta/2), "
        "min turning radius R = L / (2 sin(theta/2))"
    )
    print(f"{'L mm':>7}  {'limit deg':>9}  {'delta mm':>9}  {'R mm':>9}")
    for r in rows:
        print(
            f"{r['length_mm']:>7g}  {r['limit_deg']:>9g}  {r['max_deviation_mm']:>9.2f}  "
            f"{r['min_turning_radius_mm']:>9.1f}"
        )
    return 0


def _argument(check):
    """An argparse type from a check of analysis (one rule for the library and the command)."""

    def parse(text: str) -> float:
        try:
            return check(finite_float(text))
        except InputError as exc:
            expected = str(exc).split(": ", 1)[1]  # "<name> = <value>: expected ..."
            raise argparse.ArgumentTypeError(f"{expected}, got {text}") from None

    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="serpentine", description="Follow-the-leader planning and analysis for serpentine manipulators."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    info = sub.add_parser("info", help="print a manipulator description as a table")
    info.add_argument("file", nargs="?", help="manipulator TOML file (default: the built-in prototype)")
    info.set_defaults(run=_cmd_info)

    from .scenarios import SCENARIOS

    follow = sub.add_parser("follow", help="plan a scenario or a CSV of target points, print a summary")
    follow.add_argument(
        "scenario",
        metavar="SCENARIO|points.csv",
        help="one of: " + ", ".join(SCENARIOS) + "; or a CSV of x, y, z rows in mm",
    )
    follow.add_argument("--manipulator", metavar="FILE", help="manipulator TOML file")
    follow.add_argument("--sections", type=positive_int, help="number of sections (keeps the path's shape)")
    follow.add_argument("--length", type=positive_float, help="section length, mm")
    follow.add_argument("--step", type=positive_float, help="largest tip move per step, mm")
    follow.add_argument("--plot", metavar="OUT.png", help="save a figure of the run")
    follow.add_argument(
        "--plan",
        metavar="FILE",
        help="write the motion plan (serpentine-plan 1) that serpentine-can run executes",
    )
    follow.add_argument("--no-progress", action="store_true", help="no progress bar on stderr for long runs")
    follow.set_defaults(run=_cmd_follow)

    table = sub.add_parser("table", help="closed-form max deviation and min turning radius over L and limits")
    table.add_argument(
        "--lengths",
        type=_argument(check_section_length),
        nargs="+",
        default=[90.0, 120.0, 150.0, 185.0, 220.0],
        metavar="L",
        help="section lengths, mm",
    )
    table.add_argument(
        "--limits",
        type=_argument(check_bend_limit_deg),
        nargs="+",
        default=[10.0, 15.0, 20.0, 30.0, 45.0],
        metavar="DEG",
        help="bend limits, degrees, each in (0, 90)",
    )
    table.set_defaults(run=_cmd_table)
    cli_init.add_parser(sub)
    cli_encoders.add_parser(sub)
    cli_run.add_parser(sub)
    add_urdf_command(sub)
    add_demo_command(sub)
    add_view_command(sub)
    return parser


#: Exit codes of every ``serpentine`` subcommand (those of serpentine-can where they meet):
#: 0 done; 1 an input file, or the numbers given, are invalid (a manipulator TOML, a plan file, a
#: CSV of points: :class:`ManipulatorError`, ``PlanFileError``, :class:`InputError`); 2 a usage
#: error: a bad argument or combination of them, an output path that cannot be written, or a
#: request that cannot be carried out as asked (argparse exits 2 for its own errors too).
#: ``serpentine run`` adds 3 (bus unavailable) and 10 + the fault class, as serpentine-can does.
EXIT_INVALID_INPUT = 1
EXIT_USAGE = 2


def exit_code(exc: BaseException) -> int | None:
    """The exit code for an exception a subcommand raised, or None for a bug (a traceback)."""
    from .plan import PlanFileError

    if isinstance(exc, (ManipulatorError, PlanFileError, InputError)):
        return EXIT_INVALID_INPUT
    if isinstance(exc, (UsageError, ValueError, OSError)):
        return EXIT_USAGE
    return None


def error_message(exc: BaseException) -> str:
    """One line naming what was wrong (an OSError by its path and reason, not its repr)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = exc.filename if exc.filename is not None else ""
        return f"{where}: {exc.strerror}" if where else exc.strerror
    return str(exc) or type(exc).__name__


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except BrokenPipeError:  # `serpentine info | head`: the reader left, which is not an error
        sys.stderr.close()
        return 0
    except Exception as exc:
        code = exit_code(exc)
        if code is None:
            raise
        print(f"serpentine {args.command}: error: {error_message(exc)}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())

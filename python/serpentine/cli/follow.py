"""``serpentine follow SCENARIO|points.csv``: plan a scenario (or a CSV of target points) on an
arm, print a summary, optionally write the plan file and a figure."""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

from ..errors import InputError
from ..manipulator import Manipulator
from .info import load
from .types import output_file, positive_float, positive_int

__all__ = ["add_parser", "follow_setup", "resized"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``follow`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    from ..scenarios import SCENARIOS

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
        help="write the motion plan (serpentine-plan 2) that serpentine-can run executes",
    )
    follow.add_argument(
        "--motion",
        choices=("continuous", "stop-and-go"),
        default="continuous",
        help="how the plan moves through its steps: without stopping (default; drives without cyclic "
        "synchronous position run it stop-and-go) or from rest to rest at every step",
    )
    follow.add_argument("--no-progress", action="store_true", help="no progress bar on stderr for long runs")
    follow.set_defaults(run=_cmd_follow)
    return follow


def follow_setup(args):
    """The scenario to run, from a name or a CSV of points, on the arm the options describe.
    A named scenario keeps its shape on another arm; the points of a CSV stay where they are."""
    from .. import scenarios

    named = args.scenario in scenarios.SCENARIOS
    if not named and not args.scenario.lower().endswith(".csv"):
        raise ValueError(
            f"{args.scenario!r} is neither a scenario ({', '.join(scenarios.SCENARIOS)}) "
            "nor a .csv file of points"
        )
    base = scenarios.get(args.scenario) if named else None
    m = load(args.manipulator) if args.manipulator or not named else base.manipulator
    if args.sections is not None or args.length is not None:
        m = resized(m, args.sections or m.sections, args.length or float(m.length[0]))
    if named:
        scenario = base if m is base.manipulator else base.for_manipulator(m)
    else:
        scenario = scenarios.Scenario(
            args.scenario, f"points of {args.scenario}", m, scenarios.load_points(args.scenario), step=5.0
        )
    if args.step is not None:
        scenario = dataclasses.replace(scenario, step=args.step)
    return scenario


def resized(m: Manipulator, sections: int, length: float) -> Manipulator:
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
    from ..analysis import summarize
    from ..planner import Planner

    plot = None if args.plot is None else output_file(args.plot, "--plot")
    plan_file = None if args.plan is None else output_file(args.plan, "--plan")
    scenario = follow_setup(args)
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
        from ..plan import write_plan

        try:
            plan = write_plan(plan_file, m, planner.history, motion=args.motion.replace("-", "_"))
        except OSError as exc:
            raise InputError(f"--plan {plan_file}: cannot write it: {exc.strerror or exc}") from None
        if plan.motion == "continuous":
            motion = (
                f"{plan.motion_duration:.2f} s of continuous motion, "
                f"{plan.stop_and_go_duration:.2f} s stop-and-go"
            )
        else:
            motion = f"{plan.motion_duration:.2f} s of stop-and-go motion"
        print(
            f"plan: {plan_file} ({plan.steps} steps, step 0 = the start; {motion}; "
            f"serpentine-can check {plan_file})"
        )
    if plot is not None:
        from ..plots import plot_run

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

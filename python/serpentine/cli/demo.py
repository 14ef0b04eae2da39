"""``serpentine demo``: the prototype following the helix end to end into a report folder
(:func:`serpentine.demo.run_demo`, which says what each stage does)."""

from __future__ import annotations

import argparse
import sys

from ..demo import EXECUTORS, QUICK_STEPS, ExecutionFailed, ExecutorUnavailable, run_demo
from ..view import add_view_option
from .types import output_folder, positive_int

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``demo`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser(
        "demo",
        help="the prototype following the helix end to end: plan, execution, simulated arm and "
        "encoders, analysis, report folder",
        description="Plan the helix, write the plan file, execute it against simulated drives, drive a "
        "simulated arm with imperfections, read its encoders with the real sampler, compare measured "
        "with ideal and write a report folder (figures, logs, summary.md, summary.json).",
    )
    p.add_argument(
        "--out", default="serpentine-demo", metavar="DIR", help="report folder (default ./serpentine-demo)"
    )
    p.add_argument(
        "--executor",
        default="auto",
        choices=("auto",) + EXECUTORS,
        help="how the plan is executed (default auto: python, else serpentine-can, else ideal-drives)",
    )
    p.add_argument("--steps", type=positive_int, metavar="K", help="run only the first K planner steps")
    p.add_argument("--quick", action="store_true", help=f"reduced run for CI (the first {QUICK_STEPS} steps)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_view_option(p)
    p.set_defaults(run=_cmd_demo)
    return p


def _cmd_demo(args) -> int:
    from ..view import hold, open_beside
    from ..view.sources import open_source

    out = output_folder(args.out, "--out")  # before the run, not after a minute of it
    view = open_beside(out / "history.sqlite", args.view)  # the run, live
    try:
        result = run_demo(
            out,
            executor=args.executor,
            steps=args.steps,
            quick=args.quick,
            progress=not args.no_progress,
        )
    except (ExecutorUnavailable, ExecutionFailed) as exc:
        print(f"serpentine demo: error: {exc}", file=sys.stderr)
        if view is not None:
            view.close()
        return 2
    for line in result.lines():
        print(line)
    if view is not None:  # then the report folder: the plan with the measured arm beside it
        view.show(open_source(out))
        hold(view)
    return 0

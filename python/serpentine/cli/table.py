"""``serpentine table``: the closed-form largest deviation and smallest turning radius over
section lengths and bend limits."""

from __future__ import annotations

import argparse

from ..analysis import check_bend_limit_deg, check_section_length
from ..errors import InputError
from .types import finite_float

__all__ = ["add_parser"]


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``table`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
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
    return table


def _cmd_table(args) -> int:
    from ..analysis import deviation_table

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

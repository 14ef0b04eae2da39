"""``serpentine drives``: what is on a CAN bus, and whether each drive is ready for serpentine.

The prober is the C++ core's (``serpentine-can probe`` runs the same one, and prints the same
tables): every node (1..127, the nodes of ``--plan`` or ``--nodes``) is asked at once by SDO
upload for its identity, device type, supported drive modes, heartbeat, error register and
code, the objects the bring-up needs or may skip and its current PDO maps. Nothing is written.
Exit 0 when the scan ran (with ``--plan`` / ``--nodes``: every node present and ready), 4 when
a node of the plan or list is absent or unfit, 3 when the bus cannot be opened.
"""

from __future__ import annotations

import argparse
import sys

from .types import EXIT_BUS_UNAVAILABLE, UsageError

__all__ = ["add_parser", "EXIT_DRIVE_UNFIT"]

EXIT_DRIVE_UNFIT = 4  # serpentine-can probe's code


def add_parser(sub) -> argparse.ArgumentParser:
    """Add the ``drives`` subcommand to the subparsers ``sub`` of the ``serpentine`` parser."""
    p = sub.add_parser(
        "drives",
        help="scan a CAN bus: identity, modes, PDO maps of each drive and whether it is ready for serpentine",
        description="Ask every node of a python-can bus (1..127, or the nodes of --plan / --nodes) at "
        "once, by SDO upload, what it is and how it is configured, and say whether it is ready for "
        "serpentine. Exit 4 when a node of the plan or list is absent or unfit.",
    )
    p.add_argument(
        "--bus",
        required=True,
        metavar="INTERFACE:CHANNEL",
        help="python-can bus, e.g. socketcan:can0, virtual:sim",
    )
    p.add_argument("--bitrate", type=int, help="bit rate for adapters that set it, bit/s")
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--plan", metavar="PLAN", help="the nodes of this plan: each must be present and ready"
    )
    which.add_argument(
        "--nodes", metavar="LIST", help="these nodes, e.g. 1-19,25: each must be present and ready"
    )
    p.add_argument(
        "--sdo-timeout-ms",
        type=float,
        default=100.0,
        help="how long a node has to answer each request (default 100; a silent node is absent after this)",
    )
    p.set_defaults(run=_cmd_drives)
    return p


def _cmd_drives(args) -> int:
    from ..can import drives, frames

    if not 1 <= args.sdo_timeout_ms <= 60_000:
        raise UsageError(f"--sdo-timeout-ms {args.sdo_timeout_ms:g}: expected 1 .. 60000")
    axis_of: dict[int, int] = {}
    nodes: list[int] = []
    if args.nodes:
        nodes = drives.parse_node_list(args.nodes)
    elif args.plan:
        from ..plan import read_plan

        nodes = [int(n) for n in read_plan(args.plan).node_ids]
        axis_of = {n: a for a, n in enumerate(nodes)}
    kwargs = {} if args.bitrate is None else {"bitrate": args.bitrate}
    try:
        bus = frames.open_bus(args.bus, **kwargs)
    except ValueError:
        raise
    except Exception as exc:  # python-can raises its own errors for a missing adapter or interface
        print(f"serpentine drives: error: bus {args.bus}: {exc}", file=sys.stderr)
        return EXIT_BUS_UNAVAILABLE
    try:
        prober = drives.probe_drives(bus, nodes, sdo_timeout_ms=args.sdo_timeout_ms)
    finally:
        bus.shutdown()
    unfit = 0
    for node in prober.nodes:
        verdict = node.verdict
        if verdict == drives.ProbeVerdict.absent and not nodes:
            continue  # a scan lists who answered
        text = node.describe(prober.sdo_timeout_ns)
        if node.node in axis_of:
            head = f"node {node.node}"
            text = f"{head} (axis {axis_of[node.node]})" + text[len(head) :]
        sys.stdout.write(text)
        if nodes and verdict != drives.ProbeVerdict.ready:
            unfit += 1
    sys.stdout.write(prober.describe_scan())
    if unfit:
        what = "drives of the plan are" if args.plan else "nodes asked are"
        print(
            f"serpentine drives: {unfit} of the {len(prober.nodes)} {what} absent or unfit for serpentine",
            file=sys.stderr,
        )
        return EXIT_DRIVE_UNFIT
    return 0

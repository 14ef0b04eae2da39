"""``serpentine view SOURCE``: the arm in 3-D in the browser (viser), from a scenario, a points
CSV, a plan file, a demo report folder or a history database, followed live while a run writes
it; and ``--view [PORT]`` of ``serpentine run`` and ``serpentine demo``, which open it beside the
job.

The data sources are :mod:`serpentine.view.sources`, the drawing :mod:`serpentine.view.scene`, the
server and its controls :mod:`serpentine.view.server`. viser is imported only when a view opens.
"""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

from ..cli.types import positive_float, positive_int

__all__ = ["add_view_command", "add_view_option", "source_from_args", "open_beside", "hold"]

DEFAULT_PORT = 8080  # as server.DEFAULT_PORT, without importing viser for the parser


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port 0 .. 65535 (0: any free port), got {value}")
    return value


def add_view_option(parser: argparse.ArgumentParser) -> None:
    """``--view [PORT]``: open the 3-D view of the job's history on http://127.0.0.1:PORT."""
    parser.add_argument(
        "--view",
        nargs="?",
        const=DEFAULT_PORT,
        type=_port,
        metavar="PORT",
        help=f"show the arm live in the browser at http://127.0.0.1:PORT (default {DEFAULT_PORT}; "
        "0: any free port) while the job runs, and after it until Ctrl-C",
    )


def add_view_command(sub) -> argparse.ArgumentParser:
    """Register the ``view`` subcommand on the CLI's subparsers."""
    from ..scenarios import SCENARIOS

    p = sub.add_parser(
        "view",
        help="show the arm in 3-D in the browser: a scenario, points CSV, plan, report folder or history",
        description="Serve a 3-D view of the arm on http://127.0.0.1:PORT (viser): rail, carriage, sections "
        "at their real diameter coloured by chord deviation, joints coloured by how near their limits "
        "are, the path travelled and ahead, the measured arm where encoder data exist; a timeline, "
        "play/pause and camera presets. A history database that a run is writing is followed live.",
    )
    p.add_argument(
        "source",
        metavar="SOURCE",
        help=f"a scenario ({', '.join(SCENARIOS)}), a points .csv, a plan file, a demo report folder, "
        "or a history database (.db, .sqlite; followed while another process writes it)",
    )
    p.add_argument(
        "--port", type=_port, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; 0: any free)"
    )
    p.add_argument(
        "--period", type=positive_float, default=0.1, metavar="S", help="poll period of a live history, s"
    )
    p.add_argument("--encoders", metavar="LOG", help="encoder log of the plan's run: draw the measured arm")
    p.add_argument("--drives", metavar="CSV", help="drive log of the same run (the feed), with --encoders")
    planned = p.add_argument_group("scenario or points CSV (as serpentine follow)")
    planned.add_argument("--manipulator", metavar="FILE", help="manipulator TOML file")
    planned.add_argument("--sections", type=positive_int, help="number of sections (keeps the path's shape)")
    planned.add_argument("--length", type=positive_float, help="section length, mm")
    planned.add_argument("--step", type=positive_float, help="largest tip move per step, mm")
    p.set_defaults(run=_cmd_view)
    return p


def source_from_args(args):
    """The Track or HistoryFollower that ``serpentine view`` options name (a scenario or a CSV is
    resolved as ``serpentine follow`` resolves it)."""
    from ..cli.follow import follow_setup
    from ..scenarios import SCENARIOS
    from .sources import open_source

    scenario = None
    if args.source in SCENARIOS or args.source.lower().endswith(".csv"):
        args.scenario = args.source
        scenario = follow_setup(args)
    return open_source(args.source, scenario=scenario, encoder_log=args.encoders, drive_log=args.drives)


def _cmd_view(args) -> int:
    view = _open(source_from_args(args), args.port, args.period)
    hold(view)
    return 0


def _open(source, port: int, period: float = 0.1):
    from .server import View

    try:
        view = View(source, port=port, period=period)
    except OSError as exc:
        raise ValueError(f"cannot serve the view on 127.0.0.1:{port}: {exc.strerror or exc}") from None
    view.server.on_client_connect(
        lambda client: print(f"view: browser connected (client {client.client_id})", flush=True)
    )
    print(f"view: {view.url}", flush=True)
    return view


def open_beside(history, port: int | None):
    """The view of a job's history (followed live), or None without ``--view``."""
    if port is None:
        return None
    from .sources import HistoryFollower

    return _open(HistoryFollower(Path(history)), port)


def hold(view, message: str = "") -> None:
    """Serve until Ctrl-C (or SIGTERM), then close the view."""
    if view is None:
        return
    try:  # Ctrl-C may come as soon as the line is out, even before the wait
        print(message or f"view: serving {view.url}; Ctrl-C to stop", file=sys.stderr, flush=True)
        forever = threading.Event()
        # Woken now and then: the kernel may hand SIGINT to one of the server's threads, and the
        # main thread runs Python's handler only once it wakes (a wait without end could miss it).
        while not forever.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        view.close()

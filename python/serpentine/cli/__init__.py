"""The ``serpentine`` command line: one module per subcommand, each a small function over the
library. ``main`` parses the arguments, runs the subcommand and maps the exceptions it raises on
purpose (:class:`~serpentine.errors.SerpentineError` and the rest, :func:`exit_code`) to an exit
code and one line on stderr.

Adding a subcommand (``serpentine teleop``, say):

1. write ``serpentine/cli/teleop.py`` (or any module) with ``add_parser(sub)``, which adds the
   subcommand to the argparse subparsers ``sub`` and sets ``run=`` to a function of the parsed
   arguments returning the exit code (see :mod:`.init` for a short one; the argument types and
   the output path checks are in :mod:`.types`);
2. add one line naming that module to :data:`COMMANDS` (its place is where ``--help`` lists it).

The module is imported when the parser is built, so keep heavy imports inside the ``run``
function. Raise :class:`~serpentine.errors.InputError` for invalid input (exit 1) and
:class:`.types.UsageError` for an impossible request (exit 2); anything else is a bug and shows
its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import InputError, ManipulatorError
from .types import EXIT_INVALID_INPUT, EXIT_USAGE, UsageError

__all__ = [
    "main",
    "build_parser",
    "COMMANDS",
    "EXIT_INVALID_INPUT",
    "EXIT_USAGE",
    "exit_code",
    "error_message",
]

#: The subcommands' modules (relative to this package), in the order ``serpentine --help`` lists
#: them; each has ``add_parser(sub)``. One line per subcommand.
COMMANDS = (
    ".info",
    ".follow",
    ".table",
    ".init",
    ".encoders",
    ".run",
    ".teleop",
    ".drives",
    ".urdf",
    ".demo",
    ".view",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="serpentine", description="Follow-the-leader planning and analysis for serpentine manipulators."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(name, __name__).add_parser(sub)
    return parser


# The exit codes (EXIT_INVALID_INPUT 1, EXIT_USAGE 2, ...) are in .types, with the words.


def exit_code(exc: BaseException) -> int | None:
    """The exit code for an exception a subcommand raised, or None for a bug (a traceback)."""
    from ..plan import PlanFileError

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

"""What the ``serpentine`` subcommands share: their exit codes; argument types, each parsing one
command-line word and saying what was expected when it cannot; the controller's timing options;
and the checks of output paths, made before any work so that a long run does not end in a
traceback because its report cannot be written."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..errors import SerpentineError

__all__ = [
    "EXIT_INVALID_INPUT",
    "EXIT_USAGE",
    "EXIT_BUS_UNAVAILABLE",
    "UsageError",
    "whole_number",
    "add_timing_options",
    "finite_float",
    "positive_float",
    "nonnegative_float",
    "positive_int",
    "output_folder",
    "output_file",
]


#: Exit codes of every ``serpentine`` subcommand (those of serpentine-can where they meet):
#: 0 done; 1 an input file, or the numbers given, are invalid, or the setup they describe cannot
#: be made (a manipulator TOML, a plan file, a CSV of points: :class:`ManipulatorError`,
#: ``PlanFileError``, :class:`InputError`; a history in the way, a drive setup refused); 2 a usage
#: error: a bad argument or combination of them, an output path that cannot be written, or a
#: request that cannot be carried out as asked (argparse exits 2 for its own errors too); 3 the
#: bus cannot be opened. ``serpentine run`` adds 10 + the fault class, as serpentine-can does.
EXIT_INVALID_INPUT = 1
EXIT_USAGE = 2
EXIT_BUS_UNAVAILABLE = 3


class UsageError(SerpentineError):
    """The command line asks for something that cannot be done as asked (an option combination,
    an output path that cannot be written): ``serpentine`` exits 2, as for a bad argument."""


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return value


def positive_float(text: str) -> float:
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    value = finite_float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text}")
    return value


def whole_number(lo: int, hi: int):
    """An argument type: a whole number ``lo .. hi`` (``expected 1 .. 1000, got 0``)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"expected {lo} .. {hi}, got {value}")
        return value

    return parse


#: The controller's timing options as serpentine-can has them: range, default (None: the
#: controller's own), placeholder and help.
TIMING_OPTIONS = {
    "--sync-ms": (1, 1000, 10, "MS", "SYNC period (default 10)"),
    "--cycle-us": (100, 100_000, 1000, "US", "loop period (default 1000)"),
    "--sdo-timeout-ms": (1, 60_000, 100, "MS", "SDO answer (default 100)"),
    "--pdo-timeout-ms": (
        2,
        60_000,
        None,
        "MS",
        "TPDO silence and set-point acknowledge (default 100 or 10 SYNC periods)",
    ),
    "--step-margin-ms": (
        0,
        600_000,
        100,
        "MS",
        "step deadline beyond duration + tolerance + 10%% (default 100)",
    ),
    "--heartbeat-ms": (
        10,
        10_000,
        100,
        "MS",
        "heartbeat period of the host and of every drive (default 100)",
    ),
}


def add_timing_options(parser: argparse.ArgumentParser, *names: str) -> None:
    """Adds the timing options ``names`` of :data:`TIMING_OPTIONS` (all of them when none is
    named) to ``parser``, each a whole number in its range."""
    for name in names or TIMING_OPTIONS:
        lo, hi, default, metavar, help = TIMING_OPTIONS[name]
        parser.add_argument(name, type=whole_number(lo, hi), default=default, metavar=metavar, help=help)


def output_folder(path: str | Path, option: str = "--out") -> Path:
    """``path`` as a folder to write into: made (with its parents) when missing. Raises
    :class:`UsageError` naming the option and the path when it is a file or cannot be written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path}: is a file, expected a folder (or a path to make one)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot make the folder ({_reason(exc)})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {path}: the folder is not writable")
    return path


def output_file(path: str | Path, option: str) -> Path:
    """``path`` as a file to write: its folder must exist and be writable, and it must not be a
    folder itself. Raises :class:`UsageError` naming the option and the path."""
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{option} {path}: is a folder, expected a file name")
    folder = path.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise UsageError(f"{option} {path}: the folder {folder} {what}")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{option} {path}: not writable")
    return path


def _reason(exc: OSError) -> str:
    """The words of an OSError without its repr (the path is named by the caller)."""
    return exc.strerror or type(exc).__name__

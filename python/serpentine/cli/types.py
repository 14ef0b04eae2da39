"""Argument types shared by the ``serpentine`` subcommands: each parses one command-line word
and says what was expected when it cannot; and the checks of output paths, made before any work
so that a long run does not end in a traceback because its report cannot be written."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from ..errors import SerpentineError

__all__ = [
    "UsageError",
    "finite_float",
    "positive_float",
    "nonnegative_float",
    "positive_int",
    "output_folder",
    "output_file",
]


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

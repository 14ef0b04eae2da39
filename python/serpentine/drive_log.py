"""The drive log: the drives' actual positions over a run, as :func:`write_drive_log` writes them
and :func:`read_drive_log` reads them back (the demo writes one; :mod:`serpentine.measured` reads it).

Drive log format
----------------
A CSV (UTF-8) of the drives' actual positions over a run, written by :func:`write_drive_log`::

    # serpentine drive log 1: actual position of every axis (counts), 3N cables section-major
    # then the feed; t_s on the clock of the encoder log (t_ns / 1e9); step = the step in progress
    t_s,step,node_1,node_2,...,node_19
    0.000000000,0,0,0,...,0
    0.050000000,1,12,-3,...,812

Lines starting with ``#`` are comments; the header row names the CANopen node of every axis.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .manipulator import Manipulator

__all__ = ["DriveLog", "write_drive_log", "read_drive_log"]

_DRIVE_LOG_MAGIC = "# serpentine drive log 1"


@dataclass(frozen=True, eq=False)
class DriveLog:
    """Actual positions of the drives over a run (R rows, A axes).

    Attributes
    ----------
    t : numpy.ndarray (R,)
        s, on the encoder log's clock.
    step : numpy.ndarray (R,) of int
        The step in progress.
    positions : numpy.ndarray (R, A) of int64
        Counts, 3N cables section-major then the feed.
    node_ids : tuple of int
    """

    t: np.ndarray
    step: np.ndarray
    positions: np.ndarray
    node_ids: tuple[int, ...]


def write_drive_log(path, m: Manipulator, t, step, positions) -> Path:
    """Write a drive log (its format is in the module docstring); positions are rounded to counts."""
    t = np.asarray(t, dtype=float).reshape(-1)
    step = np.asarray(step, dtype=np.int64).reshape(-1)
    positions = np.rint(np.asarray(positions, dtype=float)).astype(np.int64)
    if positions.shape != (t.shape[0], m.axes) or step.shape != t.shape:
        raise InputError(
            f"drive log: expected t (R,), step (R,), positions (R, {m.axes}); "
            f"got {t.shape}, {step.shape}, {positions.shape}"
        )
    path = Path(path)
    with path.open("w", encoding="utf-8", newline="") as f:
        f.write(
            f"{_DRIVE_LOG_MAGIC}: actual position of every axis (counts), 3N cables section-major then "
            "the feed\n# t_s on the clock of the encoder log (t_ns / 1e9); step = the step in progress\n"
        )
        out = csv.writer(f, lineterminator="\n")
        out.writerow(["t_s", "step"] + [f"node_{int(i)}" for i in m.node_ids])
        out.writerows(
            [f"{tt:.9f}", s, *(int(c) for c in row)] for tt, s, row in zip(t, step, positions, strict=True)
        )
    return path


def read_drive_log(path) -> DriveLog:
    """Read a drive log written by :func:`write_drive_log`; InputError names the line at fault."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file ({exc.strerror})") from None
    if not lines or not lines[0].startswith(_DRIVE_LOG_MAGIC):
        raise InputError(f"{path}:1: expected {_DRIVE_LOG_MAGIC!r}, got {lines[:1]}")
    header = None
    rows = []
    reader = csv.reader(lines)
    for fields in reader:
        number = reader.line_num
        line = lines[number - 1]
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if header is None:
            if fields[:2] != ["t_s", "step"] or not all(f.startswith("node_") for f in fields[2:]):
                raise InputError(f"{path}:{number}: expected the header t_s,step,node_<id>..., got {line!r}")
            header = fields
            continue
        if len(fields) != len(header):
            raise InputError(f"{path}:{number}: expected {len(header)} fields, got {len(fields)}")
        try:
            rows.append((float(fields[0]), int(fields[1]), [int(f) for f in fields[2:]]))
        except ValueError:
            raise InputError(f"{path}:{number}: expected numbers, got {line!r}") from None
    if header is None or not rows:
        raise InputError(f"{path}: no header or no rows")
    t = np.array([r[0] for r in rows])
    if np.any(np.diff(t) < 0):
        raise InputError(f"{path}: t_s goes backwards")
    return DriveLog(
        t=t,
        step=np.array([r[1] for r in rows], dtype=np.int64),
        positions=np.array([r[2] for r in rows], dtype=np.int64),
        node_ids=tuple(int(f[5:]) for f in header[2:]),
    )

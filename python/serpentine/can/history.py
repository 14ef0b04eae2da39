"""The run history: the SQLite database the serpentine-can executable keeps (schema
``serpentine-history``, version 1, documented in ``cpp/src/can/history.hpp``), written and read
through the executable's own code, bound as :mod:`serpentine._core.history`.

One row per completed step, committed durably (WAL, ``synchronous=FULL``) before the next step
starts, so that after a crash the database holds the steps completed and nothing else::

    meta(key TEXT PRIMARY KEY, value TEXT)   schema, schema_version, plan_path, plan_sha256,
                                             plan_text, plan_steps, axes, sections, node_ids,
                                             created_unix_s, dry_run ('1': simulated steps of
                                             a --dry-run, which serpentine-can refuses on a
                                             real bus; '0' or absent: the arm's)
    steps(step, time_unix_s, elapsed_s, duration_s, base_mm)
    step_axes(step, axis, node_id, target, velocity, acceleration)    PRIMARY KEY (step, axis)
    step_joints(step, joint, alpha_rad, theta_rad)                    PRIMARY KEY (step, joint)
    events(id, time_unix_s, kind, step, detail)                       informational

As in the executable (it is the same code), a History takes an exclusive ``flock(2)`` on the file
for as long as it is open (so the executable, another process or another History refuses it while
it is held), and refuses a damaged file (``PRAGMA quick_check``) before anything is written or
moves.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from .. import _core
from .._core import history as _history
from ..errors import SerpentineError

__all__ = ["SCHEMA", "SCHEMA_VERSION", "HistoryError", "HistoryRow", "History"]

SCHEMA = _history.SCHEMA
SCHEMA_VERSION = _history.SCHEMA_VERSION


class HistoryError(SerpentineError, RuntimeError):
    """The history database cannot be opened, is another program's, or a write failed."""


@contextmanager
def _failures():
    """The core's failures as HistoryError (the message names the file and what went wrong)."""
    try:
        yield
    except _history.HistoryFailure as exc:
        raise HistoryError(str(exc)) from None


@dataclass(frozen=True)
class HistoryRow:
    """One recorded step: its index, base displacement (mm) and the target of every axis (counts)."""

    step: int
    base_mm: float
    targets: np.ndarray


def _shown(text: str) -> str:
    """Text from the file as a message shows it: escaped and cut (the executable's excerpt)."""
    return _core.excerpt(str(text).encode("utf-8", errors="surrogateescape"))


class History:
    """A history database, opened (and created if needed, unless ``create`` is false) with WAL
    and ``synchronous=FULL``, under the executable's exclusive lock.

    Raises :class:`HistoryError` when the file cannot be opened, is missing and not to be
    created, is held by another process or History, is damaged, or belongs to another schema or
    version. The History may be handed to one other thread (the runner's writer thread) as long
    as only one uses it at a time; a write releases the GIL while it waits for the disk."""

    def __init__(self, path, *, create: bool = True):
        self.path = str(path)
        with _failures():
            self._h = _history.History(self.path, create)

    # -- reading -----------------------------------------------------------------------------------

    def meta(self, key: str) -> str:
        """The meta value, '' when absent."""
        return self._h.meta(key)

    def dry_run(self) -> bool:
        """Meta dry_run = '1': the rows are a dry run's simulated steps, not the arm's."""
        return self._h.dry_run()

    def steps(self) -> list[int]:
        """Recorded step indices, ascending."""
        with _failures():
            return self._h.steps()

    def rows(self) -> list[HistoryRow]:
        """Every recorded step with its targets."""
        with _failures():
            return [HistoryRow(step, base, targets) for step, base, targets in self._h.rows()]

    def events(self) -> list[tuple[float, str, int | None, str]]:
        """(time_unix_s, kind, step, detail) of every event, in order."""
        with _failures():
            return self._h.events()

    def pragma(self, name: str) -> str:
        return self._h.pragma(name)

    # -- writing -----------------------------------------------------------------------------------

    def begin_run(
        self,
        plan,
        plan_path: str,
        plan_text: str,
        dry_run: bool = False,
        *,
        session: str = "",
        reach=None,
        keep_start: bool = False,
    ) -> None:
        """Starts a run: deletes every step row (``keep_start``: all but step 0) and writes the meta
        rows of this plan (``dry_run``: the steps will be simulated ones, meta dry_run = '1'). A
        manual session passes ``session="teleop"`` and ``reach`` (counts per axis the arm may stand
        past the last row, meta teleop_reach): its rows are the planner's history entries, which
        retract flies back."""
        with _failures():
            self._h.begin_run(
                str(plan_path),
                plan_text,
                int(plan.steps),
                int(plan.manipulator.sections),
                [int(n) for n in plan.node_ids],
                keep_start=keep_start,
                dry_run=dry_run,
                session=session,
                reach="" if reach is None else " ".join(str(int(v)) for v in reach),
            )

    def insert_step(self, plan, step: int, time_unix_s: float, elapsed_s: float) -> None:
        """Records step ``step`` of ``plan`` in one transaction, replacing a row of that step
        (durable on return)."""
        step = int(step)
        with _failures():
            self._h.insert_step(
                step,
                float(time_unix_s),
                float(elapsed_s),
                float(plan.duration[step]),
                float(plan.base[step]),
                plan.node_ids,
                plan.target[step],
                plan.velocity[step],
                plan.acceleration[step],
                plan.angles[step],
            )

    def insert_arrangement(
        self, step: int, time_unix_s: float, elapsed_s: float, base_mm: float, node_ids, targets, angles
    ) -> None:
        """Records step ``step`` as an arrangement reached by streaming (no step profile: velocity
        and acceleration 0), ``angles`` alpha_1, theta_1, ... rad; durable on return."""
        zeros = np.zeros(len(targets), dtype=np.int64)
        with _failures():
            self._h.insert_step(
                int(step),
                float(time_unix_s),
                float(elapsed_s),
                0.0,
                float(base_mm),
                np.asarray(node_ids, dtype=np.int32),
                np.asarray(targets, dtype=np.int64),
                zeros,
                zeros,
                np.asarray(angles, dtype=float).ravel(),
            )

    def delete_step(self, step: int) -> None:
        """Deletes step ``step`` in one transaction."""
        with _failures():
            self._h.delete_step(int(step))

    def log_event(self, kind: str, step: int | None, detail: str) -> None:
        """An informational event (run start and end, faults in words)."""
        with _failures():
            self._h.log_event(kind, -1 if step is None or step < 0 else int(step), detail)

    def close(self) -> None:
        """Closes the database and releases the lock."""
        self._h = None

    def __enter__(self) -> History:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

"""The run history: the SQLite database the serpentine-can executable keeps, written and read with
Python's stdlib sqlite3 (schema ``serpentine-history``, version 1, defined by
``cpp/src/can/history.hpp``; the SQL below is the same).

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

As the executable does, a History takes an exclusive ``flock(2)`` on the file for as long as it
is open (so the executable, another process or another History refuses it while it is held),
and refuses a damaged file (``PRAGMA quick_check``) before anything is written or moves.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import os
import sqlite3
import time
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import SerpentineError

__all__ = ["SCHEMA", "SCHEMA_VERSION", "HistoryError", "HistoryRow", "History"]

SCHEMA = "serpentine-history"
SCHEMA_VERSION = 1

_SCHEMA_SQL = """
CREATE TABLE IF NOT EXISTS meta (
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS steps (
  step INTEGER PRIMARY KEY,
  time_unix_s REAL NOT NULL,
  elapsed_s REAL NOT NULL,
  duration_s REAL NOT NULL,
  base_mm REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS step_axes (
  step INTEGER NOT NULL REFERENCES steps(step),
  axis INTEGER NOT NULL,
  node_id INTEGER NOT NULL,
  target INTEGER NOT NULL,
  velocity INTEGER NOT NULL,
  acceleration INTEGER NOT NULL,
  PRIMARY KEY (step, axis)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS step_joints (
  step INTEGER NOT NULL REFERENCES steps(step),
  joint INTEGER NOT NULL,
  alpha_rad REAL NOT NULL,
  theta_rad REAL NOT NULL,
  PRIMARY KEY (step, joint)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS events (
  id INTEGER PRIMARY KEY,
  time_unix_s REAL NOT NULL,
  kind TEXT NOT NULL,
  step INTEGER,
  detail TEXT NOT NULL
);
"""


class HistoryError(SerpentineError, RuntimeError):
    """The history database cannot be opened, is another program's, or a write failed."""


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
    version. The connection may be handed to one other thread (the runner's writer thread) as
    long as only one uses it at a time."""

    def __init__(self, path, *, create: bool = True):
        self.path = str(path)
        self._db = None
        # Taken before SQLite opens the file and released after it closes it (closing any
        # descriptor of the file drops the process's fcntl locks, SQLite's included).
        try:
            self._lock = os.open(self.path, os.O_RDWR | os.O_CLOEXEC | (os.O_CREAT if create else 0), 0o644)
        except FileNotFoundError:
            raise HistoryError(f"history '{self.path}' does not exist (nothing was recorded there)") from None
        except OSError as exc:
            raise HistoryError(f"cannot open the history '{self.path}': {exc.strerror}") from None
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._lock)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise HistoryError(
                    f"history '{self.path}' is in use by another process (a run or retract on it is "
                    "still going): refusing to share it"
                ) from None
            raise HistoryError(f"history '{self.path}': cannot lock it: {exc.strerror}") from None
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False, timeout=2.0)
        except sqlite3.Error as exc:
            self.close()
            raise HistoryError(f"cannot open the history '{self.path}': {exc}") from None
        self._check_intact()
        try:
            mode = self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA_SQL)
        except sqlite3.Error as exc:
            self.close()
            raise HistoryError(f"cannot open the history '{self.path}': {exc}") from None
        if str(mode).lower() != "wal":
            self.close()
            raise HistoryError(f"history '{self.path}': cannot switch to WAL mode (journal_mode is {mode})")
        schema = self.meta("schema")
        if schema and schema != SCHEMA:
            self.close()
            raise HistoryError(
                f"history '{self.path}' is not a serpentine history (meta schema = '{_shown(schema)}')"
            )
        version = self.meta("schema_version")
        if version and version != str(SCHEMA_VERSION):
            self.close()
            raise HistoryError(
                f"history '{self.path}' has schema version {_shown(version)}; "
                f"this program writes version {SCHEMA_VERSION}"
            )

    def _check_intact(self) -> None:
        """A damaged page is found now, before anything moves, not when a step cannot be recorded."""
        try:
            problems = [r[0] for r in self._db.execute("PRAGMA quick_check(3)") if r[0] != "ok"]
        except sqlite3.DatabaseError as exc:
            problems = [str(exc)]
        if problems:
            self.close()
            raise HistoryError(
                f"history '{self.path}' is damaged (SQLite quick_check: "
                f"{_core.excerpt('; '.join(problems).encode(), 160)}): refusing to use it; keep it for "
                "inspection and use another history file"
            )

    # -- reading -----------------------------------------------------------------------------------

    def meta(self, key: str) -> str:
        """The meta value, '' when absent."""
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return "" if row is None else row[0]

    def dry_run(self) -> bool:
        """Meta dry_run = '1': the rows are a dry run's simulated steps, not the arm's."""
        return self.meta("dry_run") == "1"

    def steps(self) -> list[int]:
        """Recorded step indices, ascending."""
        return [r[0] for r in self._db.execute("SELECT step FROM steps ORDER BY step")]

    def rows(self) -> list[HistoryRow]:
        """Every recorded step with its targets."""
        out = []
        for step, base in self._db.execute("SELECT step, base_mm FROM steps ORDER BY step").fetchall():
            axes = self._db.execute(
                "SELECT axis, target FROM step_axes WHERE step = ? ORDER BY axis", (step,)
            )
            targets = []
            for axis, target in axes:
                if axis != len(targets):
                    raise HistoryError(f"history '{self.path}': step {step}: axis rows are not 0, 1, 2, ...")
                targets.append(target)
            out.append(HistoryRow(step, base, np.array(targets, dtype=np.int64)))
        return out

    def events(self) -> list[tuple[float, str, int | None, str]]:
        """(time_unix_s, kind, step, detail) of every event, in order."""
        return list(self._db.execute("SELECT time_unix_s, kind, step, detail FROM events ORDER BY id"))

    def pragma(self, name: str) -> str:
        return str(self._db.execute(f"PRAGMA {name}").fetchone()[0])

    # -- writing -----------------------------------------------------------------------------------

    def begin_run(self, plan, plan_path: str, plan_text: str, dry_run: bool = False) -> None:
        """Starts a run: deletes every step row and writes the meta rows of this plan (``dry_run``:
        the steps will be simulated ones, meta dry_run = '1')."""
        entries = {
            "schema": SCHEMA,
            "schema_version": str(SCHEMA_VERSION),
            "plan_path": str(plan_path),
            "plan_sha256": hashlib.sha256(plan_text.encode("utf-8")).hexdigest(),
            "plan_text": plan_text,
            "plan_steps": str(plan.steps),
            "axes": str(plan.target.shape[1]),
            "sections": str(plan.manipulator.sections),
            "node_ids": " ".join(str(int(n)) for n in plan.node_ids),
            "created_unix_s": f"{time.time():.6f}",
            "dry_run": "1" if dry_run else "0",
        }
        self._transaction(
            lambda db: (
                db.execute("DELETE FROM step_joints"),
                db.execute("DELETE FROM step_axes"),
                db.execute("DELETE FROM steps"),
                db.execute("DELETE FROM meta"),
                db.executemany("INSERT INTO meta(key, value) VALUES (?, ?)", entries.items()),
            )
        )

    def insert_step(self, plan, step: int, time_unix_s: float, elapsed_s: float) -> None:
        """Records step ``step`` of ``plan`` in one transaction (durable on return)."""
        step = int(step)
        axes = [
            (
                step,
                a,
                int(plan.node_ids[a]),
                int(plan.target[step, a]),
                int(plan.velocity[step, a]),
                int(plan.acceleration[step, a]),
            )
            for a in range(plan.target.shape[1])
        ]
        joints = [
            (step, j + 1, float(plan.angles[step, j, 0]), float(plan.angles[step, j, 1]))
            for j in range(plan.angles.shape[1])
        ]

        def write(db):
            db.execute(
                "INSERT INTO steps(step, time_unix_s, elapsed_s, duration_s, base_mm) VALUES (?, ?, ?, ?, ?)",
                (
                    step,
                    float(time_unix_s),
                    float(elapsed_s),
                    float(plan.duration[step]),
                    float(plan.base[step]),
                ),
            )
            db.executemany(
                "INSERT INTO step_axes(step, axis, node_id, target, velocity, acceleration) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                axes,
            )
            db.executemany(
                "INSERT INTO step_joints(step, joint, alpha_rad, theta_rad) VALUES (?, ?, ?, ?)", joints
            )

        self._transaction(write)

    def delete_step(self, step: int) -> None:
        """Deletes step ``step`` in one transaction."""
        self._transaction(
            lambda db: [
                db.execute(f"DELETE FROM {t} WHERE step = ?", (int(step),))
                for t in ("step_joints", "step_axes", "steps")
            ]
        )

    def log_event(self, kind: str, step: int | None, detail: str) -> None:
        """An informational event (run start and end, faults in words)."""
        try:
            self._db.execute(
                "INSERT INTO events(time_unix_s, kind, step, detail) VALUES (?, ?, ?, ?)",
                (time.time(), kind, None if step is None or step < 0 else int(step), detail),
            )
        except sqlite3.Error as exc:
            raise HistoryError(f"history '{self.path}': {exc}") from None

    def _transaction(self, body) -> None:
        try:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                body(self._db)
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
        except sqlite3.Error as exc:
            raise HistoryError(f"history '{self.path}': {exc}") from None

    def close(self) -> None:
        if self._db is not None:
            self._db.close()
            self._db = None
        if self._lock >= 0:
            os.close(self._lock)  # releases the flock
            self._lock = -1

    def __enter__(self) -> History:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

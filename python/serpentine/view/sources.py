"""Where the view's arm comes from: a scenario or a CSV of points (planned here), a plan file, a
demo report folder (plan plus encoder and drive logs: the measured arm too), or a history
database, finished or still being written by a run (followed live).

Every source becomes a :class:`Track`: the arm's steps as arrays, with the joint points by
forward kinematics of the recorded angles and base, the chord deviation of every section (the
planner's own figure for a planned scenario; for recorded steps, from the path the tip travelled,
:func:`serpentine.analysis.chord_deviation`), the path the tip is planned to take, and where
encoder data exist the measured arm at every step.

A history is read strictly read-only (``mode=ro``), in one short read transaction per poll, so that
the writer (``serpentine run``, ``serpentine-can run``, the demo) is never blocked or slowed: in WAL
mode a reader takes no lock a writer waits for, and a reader that holds no transaction open between
polls does not keep the writer's log from being checkpointed. A poll that meets a busy database
(the writer recovering its log) gives up at once and tries again on the next period.
"""

from __future__ import annotations

import math
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import chord_deviation
from ..errors import InputError
from ..kinematics import bend_angles, forward_kinematics
from ..manipulator import Manipulator

__all__ = ["Track", "LimitMargin", "open_source", "track_from_scenario", "track_from_plan", "HistoryFollower"]


@dataclass(frozen=True)
class LimitMargin:
    """The joint limit an arrangement comes closest to."""

    joint: int
    """1-based joint."""
    axis: str
    """``"yaw"``, ``"pitch"`` or ``"bend"`` (the total bend)."""
    value: float
    """abs(angle), rad."""
    limit: float
    """rad"""

    @property
    def used(self) -> float:
        """Fraction of the limit used, 0..1 (1 at the limit)."""
        return self.value / self.limit

    def __str__(self) -> str:
        return (
            f"joint {self.joint} {self.axis} {math.degrees(self.value):.1f} of "
            f"{math.degrees(self.limit):.1f} deg ({math.degrees(self.limit - self.value):.1f} deg left)"
        )


@dataclass(eq=False)
class Track:
    """The steps of an arm as the view shows them; a live source appends to it.

    Attributes
    ----------
    name : str
        What it is, for the title.
    manipulator : Manipulator
    step_numbers : numpy.ndarray, shape (T,)
        The step index of every entry (the plan's or the history's).
    angles : numpy.ndarray, shape (T, N, 2)
        rad
    base : numpy.ndarray, shape (T,)
        mm
    joints : numpy.ndarray, shape (T, N+1, 3)
        mm
    deviation : numpy.ndarray, shape (T, N)
        Chord deviation of every section, mm.
    planned_tips : numpy.ndarray, shape (M, 3)
        The tip at every planned step (M >= T for a run still going): the path ahead.
    targets : numpy.ndarray, shape (K, 3), or None
        The target points the plan follows, where known.
    measured_joints : numpy.ndarray, shape (T, N+1, 3), or None
        The measured arm (encoders, feed) at the end of every step, where encoder data exist.
    """

    name: str
    manipulator: Manipulator
    step_numbers: np.ndarray
    angles: np.ndarray
    base: np.ndarray
    joints: np.ndarray
    deviation: np.ndarray
    planned_tips: np.ndarray
    targets: np.ndarray | None = None
    measured_joints: np.ndarray | None = None
    live: bool = False
    notes: list[str] = field(default_factory=list)

    @property
    def steps(self) -> int:
        return int(self.angles.shape[0])

    def travelled(self, t: int) -> np.ndarray:
        """The path the tip has travelled by entry t: the arm of entry 0, then the tip of every
        entry up to t (mm)."""
        return np.vstack([self.joints[0], self.joints[1 : t + 1, -1]])

    def ahead(self, t: int) -> np.ndarray:
        """The tip's planned path from entry t on (mm; one point when nothing is ahead)."""
        k = int(self.step_numbers[t]) if self.steps else 0
        k = min(max(k, 0), len(self.planned_tips) - 1)
        return self.planned_tips[k:]

    def limit_usage(self, t: int) -> np.ndarray:
        """(N,): the fraction of its nearest limit every joint uses at entry t (1 = at the limit)."""
        return _usage(self.manipulator, self.angles[t])[0]

    def closest_limit(self, t: int) -> LimitMargin:
        """The joint limit entry t comes closest to."""
        used, value, limit, axis = _usage(self.manipulator, self.angles[t])
        j = int(np.argmax(used))
        return LimitMargin(j + 1, axis[j], float(value[j]), float(limit[j]))

    def append(self, step_numbers, angles, base) -> None:
        """Append recorded steps (their deviation from the path the tip travelled)."""
        m = self.manipulator
        joints = forward_kinematics(m, angles, base)
        self.step_numbers = np.concatenate([self.step_numbers, step_numbers])
        self.angles = np.concatenate([self.angles, angles])
        self.base = np.concatenate([self.base, base])
        first = self.joints.shape[0]
        self.joints = np.concatenate([self.joints, joints])
        new = [chord_deviation(self.joints[t], self.travelled(t)) for t in range(first, self.steps)]
        self.deviation = np.concatenate([self.deviation, np.array(new).reshape(-1, m.sections)])


def _usage(m: Manipulator, angles: np.ndarray):
    a = np.abs(np.asarray(angles))
    values = np.column_stack([a[:, 0], a[:, 1]])
    limits = np.column_stack([m.yaw_limit, m.pitch_limit])
    names = np.array(["yaw", "pitch"])
    if m.total_bend_limit is not None:
        values = np.column_stack([values, bend_angles(m, angles)])
        limits = np.column_stack([limits, np.full(m.sections, m.total_bend_limit)])
        names = np.append(names, "bend")
    fraction = values / limits
    k = np.argmax(fraction, axis=1)
    rows = np.arange(m.sections)
    return fraction[rows, k], values[rows, k], limits[rows, k], names[k]


def _empty_track(name: str, m: Manipulator, planned_tips: np.ndarray, live: bool) -> Track:
    n = m.sections
    return Track(
        name,
        m,
        np.zeros(0, dtype=np.int64),
        np.zeros((0, n, 2)),
        np.zeros(0),
        np.zeros((0, n + 1, 3)),
        np.zeros((0, n)),
        planned_tips,
        live=live,
    )


# -- planned: a scenario or a CSV of points ----------------------------------------------------------


def track_from_scenario(scenario) -> Track:
    """Plan a :class:`serpentine.scenarios.Scenario` (deviation tracked by the planner)."""
    from ..planner import Planner

    planner = Planner(scenario.manipulator, track_deviation=True)
    start = planner.current
    _, arrangements = scenario.run(planner)
    steps = [start, *arrangements]
    angles = np.array([a.angles for a in steps])
    joints = np.array([a.joints for a in steps])
    deviation = np.array([a.deviation for a in steps])
    deviation[0] = np.nan_to_num(deviation[0])  # the straight start: on the path
    return Track(
        f"{scenario.name}: {scenario.description}",
        scenario.manipulator,
        np.arange(len(steps)),
        angles,
        np.array([float(a.base) for a in steps]),
        joints,
        deviation,
        joints[:, -1].copy(),
        targets=None if scenario.script is not None else np.asarray(scenario.targets),
    )


# -- recorded: a plan file, a report folder --------------------------------------------------------


def track_from_plan(path, encoder_log=None, drive_log=None) -> Track:
    """A plan file's steps; with an encoder log and a drive log of its run, the measured arm too
    (the accepted sample nearest to the end of every step, :mod:`serpentine.measured`)."""
    from ..plan import read_plan

    plan = read_plan(path)
    m = plan.manipulator
    tips = forward_kinematics(m, plan.angles, plan.base)[:, -1]
    track = _empty_track(f"plan {Path(path).name}", m, tips, live=False)
    track.append(np.arange(plan.steps), plan.angles, plan.base)
    if (encoder_log is None) != (drive_log is None):
        raise InputError("the measured arm needs both an encoder log and a drive log of the run")
    if encoder_log is not None:
        from ..measured import from_logs

        run = from_logs(plan, encoder_log, drive_log)
        track.measured_joints = np.array(
            [run.measured_joints[run.sample_at_step(float(s))] for s in range(plan.steps)]
        )
        track.notes.append(f"measured: {Path(encoder_log).name}, {Path(drive_log).name}")
    return track


def _report_folder(folder: Path) -> Track:
    plans = sorted(folder.glob("*.plan"))
    if len(plans) != 1:
        raise InputError(
            f"{folder}: expected one .plan file in a report folder, found {len(plans)}"
            + (f" ({', '.join(p.name for p in plans)})" if plans else "")
        )
    encoders, drives = folder / "encoders.jsonl", folder / "drives.csv"
    if encoders.exists() and drives.exists():
        return track_from_plan(plans[0], encoders, drives)
    return track_from_plan(plans[0])


# -- a history database, finished or growing ----------------------------------------------------------


class HistoryFollower:
    """Follows a history database (``serpentine-history`` 1) that another process may be writing.

    Every :meth:`poll` opens the file read-only, reads the steps recorded since the last poll in
    one read transaction and closes it again; it never writes and never waits for a lock. Until
    the writer has created the file and written its plan, :attr:`track` is None. A new run in the
    same file (another plan, or the file deleted and made again) starts the track afresh.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.track: Track | None = None
        self._run_id: tuple[str, str] | None = None
        self.polls = 0
        self.busy_polls = 0

    def _connect(self) -> sqlite3.Connection:
        uri = f"{self.path.resolve().as_uri()}?mode=ro"
        # timeout=0: a busy database is skipped, never waited for (the writer keeps priority).
        return sqlite3.connect(uri, uri=True, timeout=0.0, isolation_level=None, check_same_thread=False)

    def poll(self) -> bool:
        """Read what is new; True when the track changed."""
        self.polls += 1
        if not self.path.exists():
            return False
        try:
            db = self._connect()
        except sqlite3.Error:
            self.busy_polls += 1
            return False
        try:
            db.execute("BEGIN")  # one snapshot for meta, steps and joints; held for this read only
            try:
                return self._read(db)
            finally:
                db.execute("COMMIT")
        except sqlite3.OperationalError as exc:
            if "no such table" in str(exc):
                return False  # the writer has not made its tables yet
            self.busy_polls += 1
            return False
        except sqlite3.DatabaseError as exc:
            raise InputError(f"{self.path}: not a readable history database ({exc})") from None
        finally:
            db.close()

    def _read(self, db: sqlite3.Connection) -> bool:
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
        if not meta.get("plan_text"):
            return False
        if meta.get("schema") != "serpentine-history":
            raise InputError(f"{self.path}: not a serpentine history (meta schema = {meta.get('schema')!r})")
        run_id = (meta.get("plan_sha256", ""), meta.get("created_unix_s", ""))
        changed = False
        if run_id != self._run_id:
            self._start(meta)
            self._run_id = run_id
            changed = True
        track = self.track
        last = int(track.step_numbers[-1]) if track.steps else -1
        steps = db.execute("SELECT step, base_mm FROM steps WHERE step > ? ORDER BY step", (last,)).fetchall()
        if not steps:
            return changed
        n = track.manipulator.sections
        rows = db.execute(
            "SELECT step, joint, alpha_rad, theta_rad FROM step_joints WHERE step > ? AND step <= ? "
            "ORDER BY step, joint",
            (last, steps[-1][0]),
        ).fetchall()
        angles = np.full((len(steps), n, 2), np.nan)
        index = {s: i for i, (s, _) in enumerate(steps)}
        for step, joint, alpha, theta in rows:
            if step in index and 1 <= joint <= n:
                angles[index[step], joint - 1] = (alpha, theta)
        complete = ~np.isnan(angles).any(axis=(1, 2))
        if not complete.all():  # the writer commits a step whole, so this is another program's file
            bad = steps[int(np.argmin(complete))][0]
            raise InputError(f"{self.path}: step {bad} lacks joint rows (expected joints 1..{n})")
        track.append(
            np.array([s for s, _ in steps], dtype=np.int64), angles, np.array([b for _, b in steps], float)
        )
        return True

    def _start(self, meta: dict) -> None:
        from ..plan import parse_plan

        plan = parse_plan(
            meta["plan_text"], source=f"{self.path} (meta plan_text)", verify_arrangements=False
        )
        m = plan.manipulator
        tips = forward_kinematics(m, plan.angles, plan.base)[:, -1]
        name = f"history {self.path.name}: plan {Path(meta.get('plan_path', '')).name or '(unnamed)'}"
        if meta.get("dry_run") == "1":
            name += " (dry run)"
        self.track = _empty_track(name, m, tips, live=True)


def _is_sqlite(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(16) == b"SQLite format 3\x00"
    except OSError:
        return False


def _is_plan(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(16).startswith(b"serpentine-plan")
    except OSError:
        return False


_HISTORY_SUFFIXES = (".db", ".sqlite", ".sqlite3", ".history")


def open_source(source: str, *, scenario=None, encoder_log=None, drive_log=None):
    """What ``serpentine view SOURCE`` shows: a :class:`Track`, or a :class:`HistoryFollower` for
    a history database (followed live; a history that does not exist yet is waited for).

    ``scenario``: the Scenario already resolved for a scenario name or a CSV (the CLI resolves it
    with the ``follow`` options); ``encoder_log`` and ``drive_log``: the measured arm of a plan."""
    if scenario is not None:
        return track_from_scenario(scenario)
    path = Path(source)
    if path.is_dir():
        return _report_folder(path)
    if path.suffix.lower() in _HISTORY_SUFFIXES and not path.exists():
        return HistoryFollower(path)
    if not path.exists():
        raise InputError(
            f"{source!r}: no such file; expected a scenario name, a points .csv, a plan file, a "
            f"history database ({', '.join(_HISTORY_SUFFIXES)}) or a report folder"
        )
    if _is_sqlite(path):
        if encoder_log is not None:
            raise InputError("--encoders/--drives go with a plan file or a report folder, not a history")
        return HistoryFollower(path)
    if _is_plan(path):
        return track_from_plan(path, encoder_log, drive_log)
    raise InputError(
        f"{source}: neither a plan file (first line 'serpentine-plan 1') nor an SQLite history database"
    )

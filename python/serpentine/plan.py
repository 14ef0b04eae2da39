"""Motion plans: from arrangements to drive set-points, and the plan file that carries them.

Every arrangement (angles, base) becomes 3N+1 absolute targets in counts (the cables through the
coupled cable model, the feed through its lead). Every step then gets, per axis, a CiA 402
profile-position trapezoid (profile velocity 0x6081 and acceleration 0x6083 = deceleration
0x6084) scaled by the axis's share of the move, so that all axes end together, as fast as the
slowest axis allows and within every drive's limits. The computation is the C++ core's
(``serpentine/motion.hpp``), so the Python tooling and the controller agree to the count.

A plan also says how the arm moves through its steps (``motion``): ``"continuous"`` (the
default), without stopping, along the set-point stream of the C++ core
(``setpoint_stream.hpp``, docs/design.md §15) through every step's targets, one set-point per SYNC
period; or ``"stop_and_go"``, every step from rest to rest. A continuous plan keeps the
stop-and-go profiles: they are what drives without cyclic synchronous position run.

The plan file (format ``serpentine-plan``, version 2)
=====================================================

A text file (UTF-8, ``\\n`` line ends; a ``\\r`` before it is ignored) written by
:func:`write_plan` through the C++ ``write_plan`` (``plan_writer.hpp``) and read by the C++
``read_plan`` (``plan_reader.hpp``), which :func:`read_plan` calls (one writer, one reader, one
set of checks; the manipulator lines by the description's own rules). Blank lines and
lines starting with ``#`` (after spaces) are ignored anywhere; line numbers count every physical
line. Fields are separated by spaces or tabs. Line by line::

    serpentine-plan 2
    # (comment lines describing the format, written by the writers)
    manipulator.arm.sections = 6
    manipulator.arm.length_mm = 185.0
    ...                                    every key of the manipulator description
    axes = 19
    node_ids = 1 2 ... 19
    units = counts counts/s counts/s^2 s mm rad
    min_position = <A integers>
    max_position = <A integers>
    max_velocity = <A integers>
    max_acceleration = <A integers>
    end_tolerance_s = 0.001000
    motion = continuous                    or stop_and_go (then no sync_period_s .. stream_capacity)
    sync_period_s = 0.010000
    stream_grid = 16
    stream_margin = 0.97
    stream_capacity = 64
    motion_duration_s = 19.841000
    steps = <M>
    columns = step duration_s time_s target[0] .. target[A-1] velocity[0] .. velocity[A-1]
              acceleration[0] .. acceleration[A-1] base_mm alpha_1 theta_1 .. alpha_N theta_N
    0 0.000000 0.000000 <A targets> <A velocities> <A accelerations> <base> <2N angles>
    1 0.316228 0.130000 ...
    ...                                    M step lines, numbered 0 .. M-1

(``columns`` is one line.) In detail:

1. ``serpentine-plan <version>``: the format name and a whole version number, 1 or 2; a reader
   refuses a version it does not know. Version 1 has no motion lines and no ``time_s`` column:
   it reads as a stop-and-go plan (and is written again as version 1, byte for byte).
2. ``manipulator.<table>.<key> = <value>``: the manipulator description exactly as its TOML file
   has it (``[arm] sections`` is ``manipulator.arm.sections``; file units mm and degrees; values
   are TOML integers, floats, strings, booleans or one-level arrays). Every key of the
   description is required except ``joints.total_bend_limit_deg`` (absent: no limit); each is
   checked as when a description file is loaded, and as a plan is for drives on one CAN bus,
   every node id is 1..127 (so at most 42 sections) and ``arm.sections`` is at most 10000.
3. ``axes`` (3N+1), ``node_ids`` (the CANopen node of every axis), the ``units`` line (fixed),
   ``min_position`` / ``max_position`` (the software position limits 0x607D that the joint
   limits imply, see :func:`software_position_limits`), ``max_velocity`` / ``max_acceleration``
   (the drive limits in counts/s and counts/s^2: the description's mm/s and mm/s^2 times the
   counts per mm, rounded down): all follow from the manipulator and must equal what it
   implies; they are in the file for the people and programs that read it.
4. ``end_tolerance_s``: how closely the axes of a step must end together (one control period);
   at most 0.1 s (:data:`MAX_END_TOLERANCE_S`), since the controller's step budget adds it.
5. ``motion``: ``stop_and_go`` or ``continuous``. A continuous motion gives the set-point
   stream's parameters: ``sync_period_s`` (the SYNC period, one set-point 0x607A per axis each;
   whole milliseconds, 0.001 .. 0.255 s, as 0x60C2:1 takes it; ``%.6f``), ``stream_grid``
   (phase-plane grid points per segment, 1 .. 4096), ``stream_margin`` (the share of every
   velocity and acceleration limit the motion uses, 0 < margin <= 1) and ``stream_capacity``
   (the waypoints the stream holds at once, its look-ahead window, 3 .. 4096, at most 65536 grid
   points in all: the path to a waypoint is final once the next one is held). Then
   ``motion_duration_s``: when the motion is at rest on the last step (``%.6f``).
6. ``steps``: the number of step lines, 1 .. 1000000 (``MAX_PLAN_STEPS``; readers keep what the
   lines hold, not what the header claims); ``columns``: their column names, fixed by N.
7. Step lines, in order, numbered from 0: ``duration_s`` (``%.6f``, the step's stop-and-go
   move); ``time_s`` (``%.6f``): when the motion passes the step; per axis (3N cables
   section-major, then the feed) the absolute target (counts), the profile velocity
   (counts/s) and the profile acceleration = deceleration (counts/s^2), all whole numbers;
   then the arrangement: ``base_mm`` and ``alpha_j theta_j`` (rad) of every joint, written
   ``%.17g`` so that they read back exactly.

Numbers: whole numbers are ``[+-]?[0-9]+`` (within int64); other numbers are decimal with an
optional exponent (``-0.25``, ``1e-05``); hexadecimal, digit separators, ``nan`` and ``inf``
are refused (``inf`` and ``nan`` are valid TOML in manipulator values, where the description's
own checks refuse them).

Meaning: step 0 is where the arm starts; it moves nothing (duration 0, every velocity and
acceleration 0) and the controller checks the drives are there. Step s > 0 moves every axis
from its target of step s-1, from rest to rest; the drive's trapezoid lasts d/v + v/a, or
2 sqrt(d/a) when it never reaches v. An axis that does not move has velocity 0 and acceleration
0 (the controller sends it no new set-point). ``duration_s`` is the synchronised end, rounded up
to the microsecond; every moving axis ends within ``end_tolerance_s`` of it (so a controller
waits ``duration_s + end_tolerance_s`` plus its margin), and may end earlier only when no
whole-number velocity and acceleration within its limits ends within the tolerance (a few counts
in a long step). Writers give every axis the same profile shape (velocity and acceleration in
proportion to its share of the move) as far as whole numbers allow; readers check the timing,
not the shape.

Times: stop and go, step s ends when the durations of steps 1 .. s have passed. Continuously,
the times are those of the set-point stream started at step 0 and fed the way the controller
feeds it: before every SYNC period, every step the window has room for (a repeated step is
passed with the one it repeats); step s is passed at the end of the period in which the stream
passes its targets (``plan_timing.hpp``). A reader computes them again and refuses a file whose
``time_s`` or ``motion_duration_s`` is more than one SYNC period off (1e-6 s for stop and go).

A reader checks all of this before anything moves and names the line and the field (header key
or column name) at fault: an unknown format or version, a bad or missing manipulator key, header
lines that disagree with the manipulator, a wrong number of values or columns, numbers that are
not whole where counts are due or not finite, targets outside the software limits, velocities
or accelerations above the drive limits (or non-zero on an axis that does not move), angles
beyond the joint limits, a base off the rail, targets that the arrangement does not give, and a
duration that the profiles do not keep, motion parameters out of range, and times the motion
does not keep. Given the arm it will run on (``expected``), it also
refuses a plan made for other node ids, drive scaling, cable geometry or joint limits (numbers
compared to 1e-9 relative, as the description file keeps degrees to 12 digits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _core
from ._arrays import as_array
from .errors import SerpentineError
from .manipulator import Manipulator, _of

__all__ = [
    "FORMAT",
    "VERSION",
    "MAX_END_TOLERANCE_S",
    "MAX_PLAN_STEPS",
    "MOTIONS",
    "DriveLimits",
    "StreamParameters",
    "Plan",
    "PlanFileError",
    "drive_limits",
    "software_position_limits",
    "axis_position_range",
    "plan_motion",
    "write_plan",
    "read_plan",
    "parse_plan",
    "format_plan",
]

FORMAT = "serpentine-plan"
#: The version the writers write (readers read 1 and 2).
VERSION = 2
#: How a plan moves through its steps.
MOTIONS = ("continuous", "stop_and_go")
#: The largest ``end_tolerance_s`` a plan file may give (s); as ``max_end_tolerance_s`` in C++.
MAX_END_TOLERANCE_S = 0.1
#: The most steps a plan file may give (``max_plan_steps`` in C++).
MAX_PLAN_STEPS = _core.MAX_PLAN_STEPS


class PlanFileError(SerpentineError):
    """A plan file that is malformed or inconsistent.

    Attributes
    ----------
    source : str
        The file (or ``"<text>"``).
    line : int
        1-based line at fault (the line after the last for an early end of file; 0 when the
        file cannot be read).
    field : str
        The header key (``"node_ids[3]"``, ``"manipulator.arm.length_mm"``) or column name
        (``"target[5]"``, ``"duration_s"``) at fault.
    reason : str
        What is wrong: the value and what is allowed.
    """

    def __init__(self, source: str, line: int, field: str, reason: str):
        self.source, self.line, self.field, self.reason = source, line, field, reason
        super().__init__(f"{source}:{line}: {field}: {reason}")


@dataclass(frozen=True, eq=False)
class DriveLimits:
    """The limits of every drive (3N cables section-major, then the feed), in drive units.

    Attributes
    ----------
    max_velocity, max_acceleration : numpy.ndarray of int64, shape (A,)
        counts/s and counts/s^2: no profile above them.
    min_position, max_position : numpy.ndarray of int64, shape (A,)
        Software position limits 0x607D, counts.
    end_tolerance : float
        s: how closely the axes of a step end together (one control period).
    """

    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    min_position: np.ndarray
    max_position: np.ndarray
    end_tolerance: float

    def _core_args(self):
        return (
            self.max_velocity,
            self.max_acceleration,
            self.min_position,
            self.max_position,
            self.end_tolerance,
        )


@dataclass(frozen=True)
class StreamParameters:
    """The set-point stream of a continuous motion (``StreamOptions`` in C++).

    Attributes
    ----------
    period : float
        s: the SYNC period, one set-point per axis each (whole milliseconds, 0.001 .. 0.255 s).
    grid : int
        Phase-plane grid points per segment between two steps.
    margin : float
        Share of every velocity and acceleration limit the motion uses, (0, 1].
    capacity : int
        Waypoints (steps) the stream holds at once: its look-ahead window.
    """

    period: float = 0.01
    grid: int = 16
    margin: float = 0.97
    capacity: int = 64


@dataclass(frozen=True, eq=False)
class Plan:
    """A motion plan: per step the set-points of every axis and the arrangement.

    Attributes
    ----------
    manipulator : Manipulator
        The arm the plan was made for (as the file describes it).
    limits : DriveLimits
    duration : numpy.ndarray, shape (M,)
        s per step; step 0 (the start) is 0.
    target, velocity, acceleration : numpy.ndarray of int64, shape (M, A)
        Absolute targets (counts), profile velocities (counts/s) and accelerations
        (counts/s^2); 0 velocity and acceleration for an axis that does not move.
    base : numpy.ndarray, shape (M,)
        Base displacement, mm.
    angles : numpy.ndarray, shape (M, N, 2)
        (alpha_j, theta_j) of every joint, rad.
    manipulator_entries : tuple of (str, str)
        The manipulator lines as written ("<table>.<key>", value text).
    motion : str
        ``"continuous"`` or ``"stop_and_go"``.
    stream : StreamParameters or None
        The set-point stream of a continuous motion (None for stop and go).
    time : numpy.ndarray, shape (M,)
        s: when the motion passes every step (stop and go: the durations summed).
    motion_duration : float
        s: when the motion is at rest on the last step.
    version : int
        The file version it was read from and is written as (1 only for stop and go).
    """

    manipulator: Manipulator
    limits: DriveLimits
    duration: np.ndarray
    target: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    base: np.ndarray
    angles: np.ndarray
    manipulator_entries: tuple
    motion: str
    stream: StreamParameters | None
    time: np.ndarray
    motion_duration: float
    version: int = VERSION

    @property
    def steps(self) -> int:
        """Number of steps M (the start included)."""
        return int(self.duration.shape[0])

    @property
    def node_ids(self) -> np.ndarray:
        """CANopen node id of every axis."""
        return self.manipulator.node_ids

    def end_times(self) -> np.ndarray:
        """(M, A): when every axis arrives in its step, s (0 for an axis that does not move)."""
        distance = np.diff(self.target, axis=0, prepend=self.target[:1])
        return _core.profile_durations(distance, self.velocity, self.acceleration)

    @property
    def end_spread(self) -> np.ndarray:
        """(M,): latest minus earliest arrival over the moving axes of every step, s."""
        ends = self.end_times()
        moving = np.diff(self.target, axis=0, prepend=self.target[:1]) != 0
        latest = np.where(moving, ends, -np.inf).max(axis=1)
        earliest = np.where(moving, ends, np.inf).min(axis=1)
        return np.where(moving.any(axis=1), latest - earliest, 0.0)

    def to_text(self) -> str:
        """The plan file's text (see :func:`format_plan`)."""
        return format_plan(self)

    @property
    def stop_and_go_duration(self) -> float:
        """s: the steps' profile-position moves one after the other (what drives without cyclic
        synchronous position take)."""
        return float(self.duration.sum())

    def __repr__(self) -> str:
        return (
            f"Plan(steps={self.steps}, axes={self.target.shape[1]}, motion={self.motion}, "
            f"duration={self.motion_duration:.3f} s)"
        )


# -- motion ---------------------------------------------------------------------------------------


def drive_limits(m: Manipulator, end_tolerance: float = 1e-3) -> DriveLimits:
    """The drive limits of ``m`` in counts (its mm/s and mm/s^2 rounded down to whole counts)
    and its software position limits; ``end_tolerance`` (s) is one control period."""
    if not (isinstance(end_tolerance, (int, float)) and math.isfinite(end_tolerance) and end_tolerance > 0):
        raise ValueError(f"end_tolerance = {end_tolerance!r}: expected a finite time > 0 s")
    d = _core.drive_limits(
        m.model,
        m.cable_max_velocity,
        m.cable_max_acceleration,
        m.feed_max_velocity,
        m.feed_max_acceleration,
        float(end_tolerance),
    )
    return DriveLimits(
        *(_frozen(np.asarray(d[k], dtype=np.int64)) for k in ("max_velocity", "max_acceleration")),
        *(_frozen(np.asarray(d[k], dtype=np.int64)) for k in ("min_position", "max_position")),
        float(d["end_tolerance"]),
    )


def software_position_limits(m: Manipulator) -> tuple[np.ndarray, np.ndarray]:
    """Software position limits 0x607D (min, max), int64 counts (A,), implied by the joint limits.

    For a cable of section k: the least and greatest displacement over the box of joint limits
    (the sum over joints 1..k of each joint's gap extremes minus 2h; the joints are independent
    within the box), through the drive scaling, rounded outward. The feed: 0 .. rail stroke.
    """
    lo, hi = _core.software_position_limits(m.model)
    return np.asarray(lo, dtype=np.int64), np.asarray(hi, dtype=np.int64)


def axis_position_range(m: Manipulator) -> tuple[np.ndarray, np.ndarray]:
    """Least and greatest position (mm) of every axis over the joint limits: (lo (A,), hi (A,))."""
    return _core.axis_position_range(m.model)


def plan_motion(
    m: Manipulator,
    arrangements,
    *,
    end_tolerance: float = 1e-3,
    motion: str = "continuous",
    stream: StreamParameters | None = None,
) -> Plan:
    """The plan of a sequence of arrangements, as :func:`write_plan` writes it.

    Parameters
    ----------
    m : Manipulator
    arrangements : sequence of Arrangement, or (angles, base)
        Objects with ``.angles`` (N, 2) and ``.base`` (mm), e.g. ``Planner.history``; or a pair of
        arrays: angles (M, N, 2) rad and base (M,) mm. The first is the start.
    end_tolerance : float
        s: how closely the axes of a step must end together (one control period); stored to the
        microsecond, at most ``MAX_END_TOLERANCE_S``.
    motion : str
        ``"continuous"`` (through the steps without stopping) or ``"stop_and_go"``.
    stream : StreamParameters, optional
        The set-point stream of a continuous motion (default: ``StreamParameters()``, a 10 ms
        SYNC); ignored for stop and go.

    The plan is computed for the manipulator as the file describes it (its TOML values), so that
    reading the file gives the same numbers.
    """
    tolerance = _tolerance(end_tolerance)
    if motion not in MOTIONS:
        raise ValueError(f"motion = {motion!r}: expected one of {', '.join(MOTIONS)}")
    if motion == "stop_and_go":
        stream = None
    elif stream is None:
        stream = StreamParameters()
    elif not isinstance(stream, StreamParameters):
        raise TypeError(f"stream: expected a serpentine.plan.StreamParameters, got {type(stream).__name__}")
    if not isinstance(m, Manipulator):
        raise TypeError(f"manipulator: expected a serpentine.Manipulator, got {type(m).__name__}")
    model, entries, _ = _core.plan_manipulator(m.model, tolerance)
    m_file = _of(model, None)
    entries = tuple(entries)
    angles, base = _arrangements(m_file, arrangements)
    for s in range(angles.shape[0]):
        v = _core.check_limits(m_file.model, angles[s])
        if v is not None:
            joint, axis, value, limit = v
            raise ValueError(
                f"arrangement {s}: joint {joint} {axis} = {value!r} rad beyond its limit {limit!r} rad"
            )
        if not 0.0 <= base[s] <= m_file.rail_stroke:
            raise ValueError(
                f"arrangement {s}: base = {base[s]!r} mm outside the rail 0 .. {m_file.rail_stroke} mm"
            )
    limits = drive_limits(m_file, tolerance)
    steps = _core.plan_steps(m_file.model, *limits._core_args(), angles, base)
    target = np.asarray(steps["target"], dtype=np.int64)
    duration = np.asarray(steps["duration"], dtype=float)
    time, motion_duration = _core.plan_timing(
        m_file.model, *limits._core_args(), target, duration, motion, *_stream_args(stream)
    )
    return Plan(
        manipulator=m_file,
        limits=limits,
        duration=duration,
        target=target,
        velocity=np.asarray(steps["velocity"], dtype=np.int64),
        acceleration=np.asarray(steps["acceleration"], dtype=np.int64),
        base=base,
        angles=angles,
        manipulator_entries=entries,
        motion=motion,
        stream=stream,
        time=np.asarray(time, dtype=float),
        motion_duration=float(motion_duration),
    )


def write_plan(
    path,
    manipulator: Manipulator,
    arrangements,
    *,
    end_tolerance: float = 1e-3,
    motion: str = "continuous",
    stream: StreamParameters | None = None,
) -> Plan:
    """Plan ``arrangements`` (see :func:`plan_motion`) and write the plan file to ``path``.

    The text is read back and validated before it is written, so a written file is always
    one that :func:`read_plan` (and the C++ reader) accepts. Returns the plan.
    """
    plan = plan_motion(manipulator, arrangements, end_tolerance=end_tolerance, motion=motion, stream=stream)
    text = format_plan(plan)
    parse_plan(text, source=str(path))
    Path(path).write_bytes(text.encode("utf-8"))
    return plan


def format_plan(plan: Plan) -> str:
    """The text of a plan file, format version 2, or 1 for a stop-and-go plan read from a version 1
    file (the C++ writer, ``plan_writer.hpp``)."""
    lim = plan.limits
    return _core.format_plan(
        plan.manipulator.model,
        list(plan.manipulator_entries),
        *lim._core_args(),
        plan.duration,
        plan.target,
        plan.velocity,
        plan.acceleration,
        plan.base,
        plan.angles.reshape(plan.steps, -1),
        plan.version,
        plan.motion,
        *_stream_args(plan.stream),
        plan.time,
        plan.motion_duration,
    )


# -- reading --------------------------------------------------------------------------------------


def read_plan(path, *, expected: Manipulator | None = None, verify_arrangements: bool = True) -> Plan:
    """Read and validate a plan file; raises :class:`PlanFileError` naming the line and field.

    Parameters
    ----------
    path : str or Path
    expected : Manipulator, optional
        The arm the plan will run on: its node ids, drive scaling, cable geometry and joint
        limits must match the plan's.
    verify_arrangements : bool
        Recompute every step's targets from its arrangement and require them equal.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise PlanFileError(str(path), 0, "file", f"cannot open ({exc.strerror})") from None
    return _read(data, str(path), expected, verify_arrangements)


def parse_plan(
    text: str,
    *,
    source: str = "<text>",
    expected: Manipulator | None = None,
    verify_arrangements: bool = True,
) -> Plan:
    """:func:`read_plan` of a plan file's text."""
    return _read(text.encode("utf-8", errors="surrogateescape"), source, expected, verify_arrangements)


def _read(data: bytes, source: str, expected: Manipulator | None, verify: bool) -> Plan:
    """The C++ reader (``plan_file.hpp``): the one set of checks, with its line and field."""
    if expected is not None and not isinstance(expected, Manipulator):
        raise TypeError(f"expected: a serpentine.Manipulator, got {type(expected).__name__}")
    error, plan = _core.read_plan_text(data, verify, None if expected is None else expected.model)
    if error is not None:
        raise PlanFileError(source, *error)
    entries = tuple((str(key), str(value)) for key, value in plan["manipulator_entries"])
    m = _of(plan["model"], None)
    limits = plan["limits"]
    steps = len(plan["duration"])
    return Plan(
        manipulator=m,
        limits=DriveLimits(
            *(_frozen(limits[k]) for k in ("max_velocity", "max_acceleration")),
            *(_frozen(limits[k]) for k in ("min_position", "max_position")),
            float(limits["end_tolerance"]),
        ),
        duration=np.asarray(plan["duration"], dtype=float),
        target=np.asarray(plan["target"], dtype=np.int64),
        velocity=np.asarray(plan["velocity"], dtype=np.int64),
        acceleration=np.asarray(plan["acceleration"], dtype=np.int64),
        base=np.asarray(plan["base"], dtype=float),
        angles=np.asarray(plan["angles"], dtype=float).reshape(steps, m.sections, 2),
        manipulator_entries=entries,
        motion=str(plan["motion"]),
        stream=None
        if plan["motion"] == "stop_and_go"
        else StreamParameters(
            float(plan["period"]), int(plan["grid"]), float(plan["margin"]), int(plan["capacity"])
        ),
        time=np.asarray(plan["time"], dtype=float),
        motion_duration=float(plan["motion_duration"]),
        version=int(plan["version"]),
    )


# -- small helpers --------------------------------------------------------------------------------


def _stream_args(stream: StreamParameters | None) -> tuple:
    """(period, grid, margin, capacity) for the C++ core; the defaults for stop and go."""
    s = StreamParameters() if stream is None else stream
    return float(s.period), int(s.grid), float(s.margin), int(s.capacity)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.int64)
    a.flags.writeable = False
    return a


def _tolerance(end_tolerance) -> float:
    if isinstance(end_tolerance, bool) or not isinstance(end_tolerance, (int, float)):
        raise ValueError(f"end_tolerance = {end_tolerance!r}: expected a time in s")
    value = float(f"{float(end_tolerance):.6f}")
    if not (math.isfinite(value) and 0 < value <= MAX_END_TOLERANCE_S):
        raise ValueError(f"end_tolerance = {end_tolerance!r}: expected a finite time >= 1e-6 s and <= 0.1 s")
    return value


def _arrangements(m: Manipulator, arrangements) -> tuple[np.ndarray, np.ndarray]:
    if (
        isinstance(arrangements, tuple)
        and len(arrangements) == 2
        and not hasattr(arrangements[0], "angles")
        and not hasattr(arrangements[1], "angles")
    ):
        angles = as_array("angles", arrangements[0], (m.sections, 2))
        if angles.ndim != 3:
            raise ValueError(f"angles: expected shape (M, {m.sections}, 2), got {angles.shape}")
        base = as_array("base", arrangements[1], (angles.shape[0],), batched=False)
    else:
        items = list(arrangements)
        if not all(hasattr(a, "angles") and hasattr(a, "base") for a in items):
            raise TypeError("arrangements: expected objects with .angles and .base, or a pair (angles, base)")
        angles = as_array("angles", np.array([a.angles for a in items]), (m.sections, 2))
        base = as_array("base", np.array([float(a.base) for a in items]), (len(items),), batched=False)
    if angles.shape[0] < 1:
        raise ValueError("arrangements: expected at least one (the start)")
    # + 0.0 turns -0 into 0, so that the file says 0 (the C++ writer does the same).
    return np.ascontiguousarray(angles + 0.0), np.ascontiguousarray(base + 0.0)

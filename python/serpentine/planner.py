"""The geometric follow-the-leader planner (docs/design.md §5), over the C++ core.

The tip is steered; every joint slides along the path the tip has travelled. Each step returns an
:class:`Arrangement`; a step that would break a limit raises :class:`PlanningError` and leaves
the planner exactly as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import _core
from ._arrays import as_array
from .errors import InputError, SerpentineError
from .manipulator import Manipulator

__all__ = ["Planner", "Arrangement", "PlanningError", "FeasibilityReport", "MAX_FOLLOW_STEPS", "MIN_STEP"]

#: The most steps one :meth:`Planner.follow` may take; a follow that needs more is refused before
#: it moves (reason ``"too_many_steps"``). The C++ core's ``max_follow_steps``.
MAX_FOLLOW_STEPS = int(_core.max_follow_steps)
#: The shortest tip move of a step, mm (the invariants' length tolerance); the C++ ``min_step``.
MIN_STEP = float(_core.min_step)
#: Steps per slice of a follow that reports progress (a few ms of work each).
_PROGRESS_SLICE = 2000


class PlanningError(SerpentineError):
    """A refused planner step. The planner's state is unchanged.

    Attributes
    ----------
    reason : str
        ``"angle_limit"``, ``"rail_exit"``, ``"stroke"``, ``"backward"`` (the tip would move back:
        use retract), ``"unreachable"``, ``"invalid_input"``, ``"capacity"`` or ``"history"``;
        for :meth:`Planner.follow`, refused before it moves, also ``"out_of_reach"`` (a target
        farther from the rail than the arm is long; ``value`` is by how much, ``limit`` the arm
        length) and ``"too_many_steps"`` (``value`` the steps it takes, ``limit``
        :data:`MAX_FOLLOW_STEPS`).
    step : int
        Index in the history the step would have had.
    joint : int
        1-based joint at fault (joint 1 sits on the base; 0 for none).
    axis : str or None
        ``"yaw"``, ``"pitch"`` or ``"bend"`` for angle limits, else None.
    value, limit : float
        The offending value and the limit it breaks (rad for angles, mm for lengths).
    target : int or None
        For :meth:`Planner.follow`: the index of the target being approached.
    """

    def __init__(self, result, target: int | None = None):
        self.reason = result.status.name
        self.step, self.joint = result.step, result.joint
        self.axis = result.axis if result.status == _core.Status.angle_limit else None
        self.value, self.limit = result.value, result.limit
        if target is None and result.target >= 0:
            target = result.target
        self.target = target
        message = result.message
        if target is not None and f"target {target} " not in message:
            message += f" (approaching target {target})"
        super().__init__(message)


class Arrangement(NamedTuple):
    """One configuration of the arm along its path: immutable (a named tuple of read-only
    arrays, the cheapest immutable record to make, once per step) and compared by identity.

    Attributes
    ----------
    angles : numpy.ndarray, shape (N, 2)
        (alpha_j, theta_j) of every joint, rad.
    base : float
        Base displacement along the rail, mm.
    joints : numpy.ndarray, shape (N+1, 3)
        Joint points a_0..a_N on the path, mm.
    deviation : numpy.ndarray, shape (N,)
        Chord deviation of every section from the path, mm (NaN when not tracked).
    """

    angles: np.ndarray
    base: float
    joints: np.ndarray
    deviation: np.ndarray

    @property
    def tip(self) -> np.ndarray:
        """The tip point a_N, mm."""
        return self.joints[-1]

    def __repr__(self) -> str:
        tip = ", ".join(f"{v:.3f}" for v in self.tip)
        return f"Arrangement(base={self.base:.3f}, tip=({tip}))"

    # Two arrangements are the same only if they are one (their arrays do not compare to a bool).
    def __eq__(self, other) -> bool:
        return self is other

    def __ne__(self, other) -> bool:
        return self is not other

    __hash__ = object.__hash__


@dataclass(frozen=True)
class FeasibilityReport:
    """Outcome of :meth:`Planner.feasibility`.

    Attributes
    ----------
    feasible : bool
    steps : int
        Steps the whole path takes (when feasible) or takes before the refusal.
    target : int or None
        Index of the first offending target.
    reason : str
        The refusal in words ("" when feasible).
    path_radius : float
        Turning radius of the target path at that target, mm (circle through it and its
        neighbours; inf on a straight).
    required_radius : float
        The smallest turning radius the arm can follow there, L / (2 sin(limit / 2)), mm.
    """

    feasible: bool
    steps: int
    target: int | None = None
    reason: str = ""
    path_radius: float = math.inf
    required_radius: float = math.nan

    def __bool__(self) -> bool:
        return self.feasible


class Planner:
    """Follow-the-leader planner: straight on the rail, base at 0, to begin with.

    Parameters
    ----------
    m : Manipulator
    track_deviation : bool
        Record the chord deviation of every section at every step (``Arrangement.deviation``;
        NaN when off). It costs one distance per path point between the joints, about
        L / step per section, so it is off by default and on for analysis.
    """

    def __init__(self, m: Manipulator, *, track_deviation: bool = False):
        if not isinstance(m, Manipulator):
            raise InputError(f"m: expected a Manipulator, got {type(m).__name__}")
        self.manipulator = m
        self._core = _core.Planner(m.model, track_deviation=track_deviation)
        self._history = [_arrangement(self._core.current())]

    # -- state -----------------------------------------------------------------------------------

    @property
    def history(self) -> list[Arrangement]:
        """The initial arrangement, then one per step taken (a copy of the list)."""
        return list(self._history)

    @property
    def current(self) -> Arrangement:
        """The arrangement now (the last history entry)."""
        return self._history[-1]

    @property
    def path(self) -> np.ndarray:
        """The path polyline (M, 3), from its start far back on the rail to the tip."""
        return self._core.path

    @property
    def rail_exit(self) -> np.ndarray:
        """The last path point still on the rail axis."""
        return self.path[self._core.rail_exit]

    @property
    def tip_direction(self) -> np.ndarray:
        """Unit direction of the distal section."""
        return np.asarray(self._core.tip_direction)

    # -- modes -----------------------------------------------------------------------------------

    # Single steps are the planner's inner loop (a joystick calls one every control period), so
    # their checks are the compiled module's: numbers go straight to the C++ step, which refuses
    # what is not finite or > 0; vectors are converted and their shape checked by the binding.
    # Only when a call fails are the Python checks run, to name what was wrong as they always did.

    def advance(self, step: float) -> Arrangement:
        """Mode 1: advance ``step`` mm along the distal section's direction."""
        if type(step) is not float:
            step = _scalar("step", step)
        result = self._core.advance(step)
        return self._now() if result.ok else self._refused(result, self._core.advance, step)

    def steer(self, direction, step: float) -> Arrangement:
        """Mode 2: advance ``step`` mm along ``direction`` (3-vector, base frame, any length)."""
        if type(step) is not float:
            step = _scalar("step", step)
        try:
            result = self._core.steer(direction, step)
        except (TypeError, ValueError):  # not a (3,) array of numbers that converts safely
            return self._vector_step(self._core.steer, "direction", direction, step)
        return (
            self._now()
            if result.ok
            else self._vector_refused(result, self._core.steer, "direction", direction, step)
        )

    def steer_relative(self, yaw: float, pitch: float, step: float) -> Arrangement:
        """Mode 2 as a joystick gives it: yaw then pitch (rad) relative to the distal frame."""
        if type(yaw) is not float or type(pitch) is not float or type(step) is not float:
            yaw, pitch, step = _scalar("yaw", yaw), _scalar("pitch", pitch), _scalar("step", step)
        result = self._core.steer_relative(yaw, pitch, step)
        return (
            self._now() if result.ok else self._refused(result, self._core.steer_relative, yaw, pitch, step)
        )

    def move_tip_to(self, point) -> Arrangement:
        """One step that puts the tip exactly on ``point`` (any distance; appended to the path)."""
        try:
            result = self._core.move_tip_to(point)
        except (TypeError, ValueError):
            return self._vector_step(self._core.move_tip_to, "point", point)
        return (
            self._now() if result.ok else self._vector_refused(result, self._core.move_tip_to, "point", point)
        )

    def aim(self, direction) -> Arrangement:
        """Mode 4: turn the distal section about its joint to point along ``direction``.

        Only the last joint moves; the path is re-laid from that joint along the new direction.
        """
        try:
            result = self._core.aim(direction)
        except (TypeError, ValueError):
            return self._vector_step(self._core.aim, "direction", direction)
        return (
            self._now() if result.ok else self._vector_refused(result, self._core.aim, "direction", direction)
        )

    def follow(self, targets, step: float, *, progress=None) -> list[Arrangement]:
        """Mode 3: pass through every target point in turn.

        The tip lands exactly on each target; if the first target is not the current tip, the tip
        goes to it in a straight line first. A leg of length d takes ``ceil(d / step)`` equal
        steps (a ratio within a relative 1e-9 of a whole number counts as that number, so rounding
        never adds a step), and a target within :data:`MIN_STEP` of the tip takes none.

        Parameters
        ----------
        targets : array_like, shape (M, 3)
        step : float
            Largest tip move per step, mm.
        progress : callable, optional
            ``progress(steps_done, total_steps)``, called after every slice of a few thousand
            steps (and at the end), e.g. to update a progress bar.

        Returns
        -------
        list of Arrangement
            One per step taken.

        Raises
        ------
        PlanningError
            Before any step, for a target beyond the reach of the rail and the arm
            (``"out_of_reach"``) or a follow of more than :data:`MAX_FOLLOW_STEPS` steps
            (``"too_many_steps"``); else at the first refused step, naming the step and the
            target. The planner is then returned to its state before the call.
        """
        t = _targets(targets)
        step = _scalar("step", step)
        total = self._core.follow_steps(t, step)
        if total <= MAX_FOLLOW_STEPS:  # else the core refuses it up front
            self._reserve(int(total))
        begin, cursor = len(self._history), _core.FollowCursor()
        slice_steps = _PROGRESS_SLICE if progress is not None else MAX_FOLLOW_STEPS + 1
        done = False
        while not done:
            start = self._core.history_size
            result, done = self._core.follow_slice(t, step, cursor, slice_steps)
            self._collect(start)
            if not result.ok:
                self.retract(len(self._history) - begin)
                raise PlanningError(result)
            if progress is not None:
                progress(cursor.steps_taken, int(cursor.total_steps))
        return self._history[begin:]

    def follow_steps(self, targets, step: float) -> int:
        """The steps :meth:`follow` would take from here (the planner does not move)."""
        return int(self._core.follow_steps(_targets(targets), _scalar("step", step)))

    def retract(self, n_steps: int) -> list[Arrangement]:
        """Mode 5: step back ``n_steps`` entries of the history.

        Returns the arrangements passed through, most recent first, ending at the one the planner
        is now in. Raises :class:`PlanningError` (state unchanged) if the history is shorter.
        """
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise InputError(f"n_steps: expected a whole number >= 0, got {n_steps!r}")
        if n_steps >= 2**31:  # beyond any history the core can hold
            raise InputError(
                f"n_steps: expected at most {len(self._history) - 1} (the history), got {n_steps}"
            )
        result = self._core.retract(int(n_steps))
        if not result.ok:
            raise PlanningError(result)
        passed = self._history[len(self._history) - 1 - int(n_steps) : -1][::-1]
        del self._history[len(self._history) - int(n_steps) :]
        return passed

    def feasibility(self, targets, step: float) -> FeasibilityReport:
        """Check a whole target path before any motion (the planner does not move).

        Returns a :class:`FeasibilityReport` naming the first offending target and the turning
        radius the path has there against the smallest the arm can follow.
        """
        t = _targets(targets)
        step = _scalar("step", step)
        trial = self._core.copy()
        total = trial.follow_steps(t, step)
        if total <= MAX_FOLLOW_STEPS:
            trial.reserve(trial.path_size + int(total) + 2, trial.history_size + int(total) + 1)
        result, target, taken = trial.follow(t, step)
        if result.ok:
            return FeasibilityReport(True, taken)
        if result.status in (_core.Status.out_of_reach, _core.Status.too_many_steps):
            return FeasibilityReport(False, 0, result.target if result.target >= 0 else None, result.message)
        # The refused step lies on the leg into target i of `points`: the turns at both ends of
        # that leg are what the arm could not follow.
        points = np.vstack([self.current.tip[None], t])
        i = target + 1
        radius = min(
            (_circumradius(*points[v - 1 : v + 2]) for v in (i - 1, i) if 1 <= v <= len(points) - 2),
            default=math.inf,
        )
        m = self.manipulator
        j = max(result.joint, 1) - 1
        limit = min(m.yaw_limit[j], m.pitch_limit[j])
        if m.total_bend_limit is not None:
            limit = min(limit, m.total_bend_limit)
        required = float(m.length[j] / (2 * math.sin(limit / 2)))
        return FeasibilityReport(False, taken, target, result.message, radius, required)

    # -- internals -------------------------------------------------------------------------------

    def _now(self) -> Arrangement:
        """The arrangement after a step, appended to the history."""
        arrangement = _arrangement(self._core.current())
        self._history.append(arrangement)
        return arrangement

    def _vector_step(self, method, name: str, vector, *args) -> Arrangement:
        """A step whose 3-vector the binding could not take: the Python checks name what was
        wrong, or convert what the binding would not convert by itself."""
        vector = as_array(name, vector, (3,), batched=False)
        result = method(vector, *args)
        return self._now() if result.ok else self._vector_refused(result, method, name, vector, *args)

    def _vector_refused(self, result, method, name: str, vector, *args) -> Arrangement:
        """A refused step taking a 3-vector: a non-finite vector is an InputError, as the
        Python checks always said; else as :meth:`_refused`."""
        if result.status == _core.Status.invalid_input:
            as_array(name, vector, (3,), batched=False)
        return self._refused(result, method, vector, *args)

    def _refused(self, result, method, *args) -> Arrangement:
        """A step that did not succeed: out of reserved storage, grow it and take the step again;
        else raise its PlanningError (the state is unchanged)."""
        if result.status == _core.Status.capacity:
            self._grow()
            result = method(*args)
            if result.ok:
                return self._now()
        raise PlanningError(result)

    def _grow(self) -> None:
        path, history, undo = self._core.capacities
        self._core.reserve(2 * path + 16, 2 * history + 16, 2 * undo + 16)

    def _reserve(self, steps: int) -> None:
        """Room for ``steps`` more steps (at least doubling, so that many short follows stay
        linear in their steps)."""
        path, history, undo = self._core.capacities
        need_path = self._core.path_size + steps + 2
        need_history = self._core.history_size + steps + 1
        if need_path > path or need_history > history:
            self._core.reserve(max(need_path, 2 * path), max(need_history, 2 * history), undo)

    def _collect(self, start: int) -> list[Arrangement]:
        """Arrangements of history entries [start, now) that the core took in one call."""
        stop = self._core.history_size
        angles, base, deviation = self._core.history_arrays(start, stop)
        joints = self._core.history_joints(start, stop)
        new = [
            _arrangement((angles[k], float(base[k]), joints[k], deviation[k])) for k in range(stop - start)
        ]
        self._history.extend(new)
        return new


def _arrangement(fields: tuple) -> Arrangement:
    """An Arrangement of (angles, base, joints, deviation), the arrays read-only as the core
    makes them; without the named tuple's Python-level __new__, a tenth of a single step."""
    return _new_tuple(Arrangement, fields)


_new_tuple = tuple.__new__


def _scalar(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a number, got {value!r}")
    return float(value)


def _targets(targets) -> np.ndarray:
    t = as_array("targets", targets, (3,), batched=True)
    if t.ndim != 2:
        raise InputError(f"targets: expected shape (M, 3), got {t.shape}")
    return t


def _circumradius(a, b, c) -> float:
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    area2 = np.linalg.norm(np.cross(b - a, c - a))  # twice the triangle's area
    if area2 <= 1e-12 * max(ab * bc, 1e-300):
        return math.inf
    return float(ab * bc * ca / (2 * area2))

"""The geometric follow-the-leader planner (docs/design.md §5), over the C++ core.

The tip is steered; every joint slides along the path the tip has travelled. Each step returns an
:class:`Arrangement`; a step that would break a limit raises :class:`PlanningError` and leaves
the planner exactly as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._arrays import as_array
from .errors import InputError
from .manipulator import Manipulator

__all__ = ["Planner", "Arrangement", "PlanningError", "FeasibilityReport"]


class PlanningError(ValueError):
    """A refused planner step. The planner's state is unchanged.

    Attributes
    ----------
    reason : str
        ``"angle_limit"``, ``"rail_exit"``, ``"stroke"``, ``"backward"`` (the tip would move back:
        use retract), ``"unreachable"``, ``"invalid_input"``, ``"capacity"`` or ``"history"``.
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
        self.target = target
        message = result.message
        if target is not None:
            message += f" (approaching target {target})"
        super().__init__(message)


@dataclass(frozen=True, eq=False)
class Arrangement:
    """One configuration of the arm along its path.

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
        self._history = [self._arrangement_now()]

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

    def advance(self, step: float) -> Arrangement:
        """Mode 1: advance ``step`` mm along the distal section's direction."""
        return self._step(lambda: self._core.advance(_scalar("step", step)))

    def steer(self, direction, step: float) -> Arrangement:
        """Mode 2: advance ``step`` mm along ``direction`` (3-vector, base frame, any length)."""
        d = as_array("direction", direction, (3,), batched=False)
        return self._step(lambda: self._core.steer(d, _scalar("step", step)))

    def steer_relative(self, yaw: float, pitch: float, step: float) -> Arrangement:
        """Mode 2 as a joystick gives it: yaw then pitch (rad) relative to the distal frame."""
        return self._step(
            lambda: self._core.steer_relative(
                _scalar("yaw", yaw), _scalar("pitch", pitch), _scalar("step", step)
            )
        )

    def move_tip_to(self, point) -> Arrangement:
        """One step that puts the tip exactly on ``point`` (any distance; appended to the path)."""
        p = as_array("point", point, (3,), batched=False)
        return self._step(lambda: self._core.move_tip_to(p))

    def aim(self, direction) -> Arrangement:
        """Mode 4: turn the distal section about its joint to point along ``direction``.

        Only the last joint moves; the path is re-laid from that joint along the new direction.
        """
        d = as_array("direction", direction, (3,), batched=False)
        return self._step(lambda: self._core.aim(d))

    def follow(self, targets, step: float) -> list[Arrangement]:
        """Mode 3: pass through every target point in turn.

        The tip moves at most ``step`` mm per step and lands exactly on each target; if the first
        target is not the current tip, the tip goes to it in a straight line first.

        Parameters
        ----------
        targets : array_like, shape (M, 3)
        step : float
            Largest tip move per step, mm.

        Returns
        -------
        list of Arrangement
            One per step taken.

        Raises
        ------
        PlanningError
            At the first refused step, naming the step and the target; the planner is then
            returned to its state before the call (the whole follow is refused).
        """
        t = as_array("targets", targets, (3,), batched=True)
        if t.ndim != 2:
            raise InputError(f"targets: expected shape (M, 3), got {t.shape}")
        step = _scalar("step", step)
        begin, offset, new = len(self._history), 0, []
        while True:
            start = self._core.history_size
            result, target, _ = self._core.follow(t[offset:], step)
            new += self._collect(start)
            if result.status != _core.Status.capacity:
                break
            # Out of reserved storage: grow, then go on towards the target it stopped short of.
            self._grow()
            offset += target
        if not result.ok:
            self.retract(len(self._history) - begin)
            raise PlanningError(result, target=offset + target)
        return new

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
        t = as_array("targets", targets, (3,), batched=True)
        if t.ndim != 2:
            raise InputError(f"targets: expected shape (M, 3), got {t.shape}")
        step = _scalar("step", step)
        trial = self._core.copy()
        bound = _steps_bound(self.current.tip, t, step)
        trial.reserve(trial.path.shape[0] + bound, trial.history_size + bound)
        result, target, taken = trial.follow(t, step)
        if result.ok:
            return FeasibilityReport(True, taken)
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

    def _step(self, call) -> Arrangement:
        result = call()
        if result.status == _core.Status.capacity:
            self._grow()
            result = call()
        if not result.ok:
            raise PlanningError(result)
        arrangement = self._arrangement_now()
        self._history.append(arrangement)
        return arrangement

    def _grow(self) -> None:
        path, history, undo = self._core.capacities
        self._core.reserve(2 * path + 16, 2 * history + 16, 2 * undo + 16)

    def _arrangement_now(self) -> Arrangement:
        return _frozen(*self._core.current())

    def _collect(self, start: int) -> list[Arrangement]:
        """Arrangements of history entries [start, now) that the core took in one call."""
        stop = self._core.history_size
        angles, base, deviation = self._core.history_arrays(start, stop)
        joints = self._core.history_joints(start, stop)
        new = [_frozen(angles[k], base[k], joints[k], deviation[k]) for k in range(stop - start)]
        self._history.extend(new)
        return new


def _frozen(angles, base, joints, deviation) -> Arrangement:
    for a in (angles, joints, deviation):
        a.flags.writeable = False
    return Arrangement(angles, float(base), joints, deviation)


def _scalar(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a number, got {value!r}")
    return float(value)


def _steps_bound(tip, targets, step) -> int:
    points = np.vstack([tip[None], targets])
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return int(np.sum(np.ceil(lengths / max(float(step), 1e-9)))) + len(targets) + 1


def _circumradius(a, b, c) -> float:
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    area2 = np.linalg.norm(np.cross(b - a, c - a))  # twice the triangle's area
    if area2 <= 1e-12 * max(ab * bc, 1e-300):
        return math.inf
    return float(ab * bc * ca / (2 * area2))

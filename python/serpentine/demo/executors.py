"""The demo's executors: what ran the plan and the drives' positions it gave
(:class:`Execution`). ``python`` runs the plan with the Python CANopen runner against simulated
drives in simulated time; ``ideal-drives`` takes the plan's trapezoids as the drives' motion (no
CAN); ``serpentine-can`` (:mod:`.serpentine_can`) runs the executable in real time."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _core
from ..errors import SerpentineError

__all__ = [
    "EXECUTORS",
    "Execution",
    "ExecutorUnavailable",
    "ExecutionFailed",
    "ideal_drive_execution",
    "trapezoid_positions",
]

#: Executors in the order ``auto`` tries them.
EXECUTORS = ("python", "serpentine-can", "ideal-drives")


class ExecutorUnavailable(SerpentineError, RuntimeError):
    """The requested executor cannot run here; the message says what is missing."""


@dataclass(eq=False)
class Execution:
    """What an executor did: the drives' actual positions over time.

    Attributes
    ----------
    executor : str
        One of :data:`EXECUTORS`.
    label : str
        What ran, in a few words (says "not CAN" when it was not).
    description : str
        What ran, in a sentence, for the report.
    over_can : bool
        True when the positions came from drives commanded over CAN frames.
    step_start, step_end : numpy.ndarray (M,)
        When every step started and ended, s (step 0, the start, at 0).
    files : dict of str -> Path
        Logs the executor wrote (CAN log, history), by what they are.
    notes : list of str
    """

    executor: str
    label: str
    description: str
    over_can: bool
    step_start: np.ndarray
    step_end: np.ndarray
    files: dict[str, Path] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    #: Recorded positions per axis: [(t (R_a,) s, positions (R_a,) counts)], interpolated
    #: linearly in time (held before the first and after the last record).
    timeline: list[tuple[np.ndarray, np.ndarray]] | None = None
    #: Or the exact positions at any times: times (K,) -> positions (K, A) counts.
    profile: Callable[[np.ndarray], np.ndarray] | None = None

    @property
    def duration(self) -> float:
        return float(self.step_end[-1])

    def positions_at(self, times) -> np.ndarray:
        """(K, A) actual positions (counts, float) at ``times`` (K,) s."""
        times = np.asarray(times, dtype=float).reshape(-1)
        if self.profile is not None:
            return self.profile(times)
        return np.column_stack([np.interp(times, t, p) for t, p in self.timeline])

    def step_at(self, times) -> np.ndarray:
        """(K,) the step in progress at ``times``: s while step s runs, the last one after the end."""
        times = np.asarray(times, dtype=float).reshape(-1)
        s = np.searchsorted(self.step_end, times, side="left")
        return np.clip(s, 0, len(self.step_end) - 1).astype(np.int64)


def trapezoid_positions(plan, times) -> np.ndarray:
    """Positions (K, A) counts of every axis at ``times`` (K,) s when each axis runs exactly the
    profile the plan gives it (the drives' trapezoid, ``trapezoid_position`` of the C++ core):
    from rest at its previous target to rest on its target; the steps back to back, each starting
    when the previous one's duration is over."""
    times = np.asarray(times, dtype=float).reshape(-1)
    start = np.concatenate([[0.0], np.cumsum(plan.duration)[:-1]])
    step = np.clip(np.searchsorted(start, times, side="right") - 1, 0, plan.steps - 1)
    origin = plan.target[np.maximum(step - 1, 0)]  # step 0 (the start) moves nothing
    travel = _core.trapezoid_position(
        plan.target[step] - origin,
        plan.velocity[step],
        plan.acceleration[step],
        (times - start[step])[:, None],
    )
    return origin + travel


def continuous_positions(plan):
    """The set-points of a continuous plan's motion (``serpentine.trajectory``, the plan's SYNC
    period, grid and margin), as a function of time: times (K,) -> positions (K, A) counts."""
    from ..trajectory import plan_trajectory

    s = plan.stream
    motion = plan_trajectory(plan, period=s.period, grid=s.grid, margin=s.margin)
    times = np.arange(motion.positions.shape[0]) * motion.period

    def positions(at):
        at = np.asarray(at, dtype=float).reshape(-1)
        return np.column_stack(
            [np.interp(at, times, motion.positions[:, a]) for a in range(plan.target.shape[1])]
        )

    return positions


def ideal_drive_execution(plan) -> Execution:
    """The ``ideal-drives`` executor: no CAN; the drives run the plan's motion exactly: its
    trapezoids stop and go, or the continuous motion's set-points."""
    if plan.motion == "continuous":
        end = np.maximum.accumulate(np.asarray(plan.time, dtype=float))
        end[-1] = max(end[-1], plan.motion_duration)
        return Execution(
            executor="ideal-drives",
            label="ideal drives, NOT CAN (the plan's continuous set-points taken as the drives' motion)",
            description=(
                "no CAN frame was sent: every axis was taken to follow the plan's continuous motion "
                "(the set-point stream through the steps' targets, every SYNC period) exactly, which is "
                "what simulated drives in cyclic synchronous position do within their following error"
            ),
            over_can=False,
            step_start=np.concatenate([[0.0], end[:-1]]),
            step_end=end,
            profile=continuous_positions(plan),
        )
    end = np.cumsum(plan.duration)
    start = np.concatenate([[0.0], end[:-1]])
    return Execution(
        executor="ideal-drives",
        label="ideal drives, NOT CAN (the plan's trapezoids taken as the drives' motion)",
        description=(
            "no CAN frame was sent: every axis was taken to follow the trapezoid of the plan file "
            "exactly and to end on its target, which is what simulated drives reach when every step "
            "completes"
        ),
        over_can=False,
        step_start=start,
        step_end=end,
        profile=lambda times: trapezoid_positions(plan, times),
    )


class ExecutionFailed(SerpentineError, RuntimeError):
    """The executor ran but the plan did not complete; the message says why."""


def _remove_history(path: Path) -> None:
    for suffix in ("", "-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)


def _axis_timelines(plan, log_path: Path, t0_ns: int) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """Per axis (times s since ``t0_ns``, position actual counts) from the TPDO1s of a CAN log,
    each position dated to the SYNC it answers; and the number of TPDO1s."""
    from .. import can as scan

    timelines = scan.read_timelines(log_path)
    offset = (timelines.t0_ns - t0_ns) * 1e-9
    sync = np.asarray(timelines.sync, dtype=float)
    out = []
    count = 0
    for node, start in zip(plan.node_ids, plan.target[0], strict=True):
        if int(node) not in timelines:
            out.append((np.array([0.0]), np.array([float(start)])))
            continue
        t, p = timelines[int(node)].positions()
        count += t.size
        if t.size == 0:
            out.append((np.array([0.0]), np.array([float(start)])))
            continue
        if sync.size:
            k = np.searchsorted(sync, t, side="right") - 1
            t = np.where(k >= 0, sync[np.maximum(k, 0)], t)
        out.append((t + offset, p.astype(float)))
    return out, count


def _python_can_execution(plan, plan_path: Path, out: Path, progress) -> Execution:
    """The Python runner on python-can against simulated drives, in simulated time."""
    from .. import can as scan

    history = out / "history.sqlite"
    _remove_history(history)
    network = scan.SimulatedNetwork.for_plan(plan)  # with CSP for a continuous plan
    ends: dict[int, float] = {}
    progress.stage("executing (python CAN)", plan.steps)

    def on_progress(p) -> None:
        if p.event == "step":
            ends[p.completed_step] = p.time_s
            progress.update(p.completed_step + 1)

    bus = network.host_bus()
    try:
        runner = scan.PlanRunner(
            str(plan_path),
            bus,
            clock=network.clock(0),
            history=history,
            progress=on_progress,
            record_frames=True,
            simulated=True,
        )
        result = runner.run()
    finally:
        bus.shutdown()
        network.close()
    if not result.completed:
        raise ExecutionFailed(f"executor 'python': the plan did not complete: {result.reason}")
    log_path = out / "can.log"
    frames = [(t, f) for t, f, _ in runner.frames]
    scan.write_candump_log(log_path, frames, interface="vcan0")
    timelines, tpdos = _axis_timelines(plan, log_path, 0)
    end = np.array([ends.get(k, math.nan) for k in range(plan.steps)])
    if np.isnan(end).any():
        raise ExecutionFailed(
            f"executor 'python': no completion time for steps {np.flatnonzero(np.isnan(end))}"
        )
    return Execution(
        executor="python",
        label="CAN: the Python runner serpentine.can over python-can, simulated CiA 402 drives"
        + (", continuous (CSP)" if runner.controller.continuous else ""),
        description=(
            "the plan file was run by serpentine.can.PlanRunner (the C++ sans-IO controller of "
            "serpentine-can) on a python-can virtual bus against 19 simulated CiA 402 drives "
            "(serpentine.can.SimulatedNetwork) in simulated time, "
            + (
                "in cyclic synchronous position (a set-point every SYNC, the steps passed without stopping)"
                if runner.controller.continuous
                else "in profile position (every step from rest to rest)"
            )
            + "; the drives' positions are their "
            f"TPDO1 position actual values in the CAN log ({tpdos} TPDO1s)"
        ),
        over_can=True,
        step_start=np.concatenate([[0.0], end[:-1]]),
        step_end=end,
        files={"CAN log (candump -l)": log_path, "history (SQLite)": history},
        notes=[line.rstrip() for line in result.summary_lines()],
        timeline=timelines,
    )

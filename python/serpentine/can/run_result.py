"""How a plan run ended (:class:`RunResult`, with the summary ``serpentine run`` prints), what a
progress callback is told along the way (:class:`RunProgress`), and serpentine-can's exit codes."""

from __future__ import annotations

from dataclasses import dataclass

from .._core import canopen as _co

__all__ = ["exit_code_of", "RunProgress", "RunResult"]


def exit_code_of(fault, signal: int = 0) -> int:
    """serpentine-can's exit code of a fault: 0 for none, 10 + its class (heartbeat missing 10 ...
    history failure 24), an operator stop 128 + the signal (130 SIGINT, 143 SIGTERM)."""
    if fault is None or not fault:
        return 0
    if fault.kind == _co.FaultClass.operator_stop:
        return 128 + (signal if signal > 0 else 15)
    return 9 + int(fault.kind)


@dataclass(frozen=True)
class RunProgress:
    """What a progress callback is told: after every completed step, phase change and fault."""

    event: str  #: "step" (a step completed), "phase" (the controller's phase changed) or "fault"
    completed_step: int  #: last step completed (-1: none yet)
    last_step: int  #: the run ends after this step
    phase: str  #: the controller's phase in words ("configuring", "moving", "stopping", ...)
    time_s: float  #: since the run began
    fault: str  #: the fault in words, "" while there is none

    @property
    def fraction(self) -> float:
        """Steps done / steps in the run."""
        return (self.completed_step + 1) / (self.last_step + 1)


@dataclass(frozen=True)
class RunResult:
    """How a run ended.

    Attributes
    ----------
    completed : bool
        Every step done and the drives disarmed.
    reason : str
        The fault in words ('' when completed), e.g. ``"heartbeat of node 5 (axis 4) missing for
        more than 2.5 producer periods (263 ms)"``.
    fault : Fault or None
        The controller's fault record (kind, axis, node, step, code, reaction, ...).
    completed_step, last_step : int
        The last step done (-1: none) and the last step of the run.
    duration_s, motion_s : float
        From the start of the run, and from the end of the bring-up (-1 when it never ended), to
        the end.
    frames_sent, frames_received : int
    max_following_error : float
        counts: the largest |position actual - demand| over the TPDO1s of every move, the demand
        being the plan's trapezoid from the instant its set-point was sent, sampled when the
        SYNC was sent (on real drives it includes the bus latency).
    following_error_axis, following_error_step : int
        Where it was (-1 when nothing moved).
    max_following_error_mm : float
    overruns : int
        Cycles whose work ended after the next deadline (real time only).
    cycles : int
    standstill_confirmed : bool
        After a fault: every axis reported standstill in time.
    axes_standing_still : int
    stats : ControllerStats
    history : str or None
        The history database written, if any.
    continuous : bool
        The steps were streamed in cyclic synchronous position (``max_following_error`` is then the
        controller's own check, without axis and step).
    notes : tuple of str
        What the bring-up found that is not a fault, in words: optional objects a drive lacks
        (skipped), a non-zero error register or error code, a full 0x1016 (the routine notes,
        PDOs written and read back, where our consumer entry went: ``PlanRunner.bring_up_log``).
    """

    completed: bool
    reason: str
    fault: object
    completed_step: int
    last_step: int
    duration_s: float
    motion_s: float
    frames_sent: int
    frames_received: int
    max_following_error: float
    following_error_axis: int
    following_error_step: int
    max_following_error_mm: float
    overruns: int
    cycles: int
    standstill_confirmed: bool
    axes_standing_still: int
    axes: int
    stats: object
    history: str | None = None
    history_error: str = ""
    notes: tuple = ()
    continuous: bool = False

    @property
    def steps_completed(self) -> int:
        return self.completed_step + 1

    signal: int = 0

    @property
    def exit_code(self) -> int:
        """serpentine-can's exit code: 0 when completed, else that of the fault (:func:`exit_code_of`)."""
        return 0 if self.completed else exit_code_of(self.fault, self.signal)

    def summary_lines(self) -> list[str]:
        """The summary ``serpentine run`` prints."""
        steps = self.last_step + 1
        lines = [f"steps              {self.steps_completed} of {steps} completed"]
        bring_up = self.duration_s - self.motion_s if self.motion_s >= 0 else self.duration_s
        motion = f", steps {self.motion_s:.3f} s" if self.motion_s >= 0 else ", the drives never got enabled"
        lines.append(f"duration           {self.duration_s:.3f} s (bring-up {bring_up:.3f} s{motion})")
        lines.append(f"frames             {self.frames_sent} sent, {self.frames_received} received")
        if self.continuous:
            lines.append(
                f"max following error {self.max_following_error:.0f} counts (against the set-point of the "
                "SYNC before, cyclic synchronous position)"
            )
        elif self.following_error_axis >= 0:
            lines.append(
                f"max following error {self.max_following_error:.1f} counts "
                f"({self.max_following_error_mm:.4f} mm), axis {self.following_error_axis} "
                f"in step {self.following_error_step}"
            )
        else:
            lines.append("max following error -- (no axis moved)")
        if self.completed:
            lines.append("faults             none")
        else:
            lines.append(f"fault              {self.reason}")
            if self.fault is not None:
                reaction = _co.reaction_name(self.fault.reaction)
                still = "confirmed" if self.standstill_confirmed else "NOT confirmed"
                lines.append(
                    f"reaction           {reaction}; standstill {still} "
                    f"({self.axes_standing_still} of {self.axes} axes)"
                )
        for note in self.notes:
            lines.append(f"bring-up note      {note}")
        if self.overruns:
            lines.append(f"cycle overruns     {self.overruns} of {self.cycles} cycles")
        if self.history:
            lines.append(
                f"history            {self.history}"
                + (f" ({self.history_error})" if self.history_error else "")
            )
        return lines

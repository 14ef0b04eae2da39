"""The demo: the prototype following the helix of 40 target points, end to end, into a report.

Stages (``serpentine demo`` runs them all; :func:`run_demo` is the same from Python):

1. **plan**: the follow-the-leader planner takes the scenario's targets (the helix: 200 steps of
   at most 5 mm) and the arrangements become a plan file (:func:`serpentine.plan.write_plan`:
   19 absolute targets per step, synchronised trapezoids).
2. **execute** the plan against simulated drives, through one of the executors:

   ``python``
       the Python CANopen runner :mod:`serpentine.can` (``PlanRunner``, the C++ controller) on
       a python-can virtual bus against 19 simulated CiA 402 drives, in simulated time (a few
       seconds for the helix); it leaves ``can.log`` (candump) and ``history.sqlite``;
   ``serpentine-can``
       ``serpentine-can run PLAN --bus fd:N --history history.sqlite --rt`` against
       ``serpentine-can-sim --fd M`` (found in ``$SERPENTINE_CAN_BIN_DIR``, on PATH or in a
       build tree of the checkout, ``build*/[cpp/]cpp/src/can``), on the two ends of one
       ``socketpair(AF_UNIX, SOCK_SEQPACKET)``, ``--log can.log`` writing every frame; in
       **real time** (the plan's duration, about 62 s for the helix, plus bring-up); it leaves
       ``can.log``, ``history.sqlite``, the programs' output and the drive simulator's report;
   ``ideal-drives``
       **no CAN at all**: every axis follows the trapezoid the plan gives it and ends exactly on
       its target, which is what simulated drives do when every step completes. The report
       says so in words.

   ``auto`` (the default) takes the first of these that is available and states which it took
   and why. The drives' positions come from their TPDO1 position actual values in the CAN log
   (dated to the SYNC they answer), or from the trapezoids for ``ideal-drives``.
3. **the arm**: a :class:`~serpentine.simulated_arm.SimulatedArm` with the imperfections of
   :class:`Imperfections` (cable elasticity under the arm's weight, small backlash, assembly
   offsets, vibration noise) is driven by the drives' positions (counts -> mm through
   :func:`serpentine.counts_to_mm`) at every encoder period.
4. **the encoders**: the simulated AS5048A chain is read by the real
   :class:`~serpentine.encoders.Sampler` at the encoder period (50 ms), on a simulated clock
   that the sampler's own sleep advances, so a minute of motion is not waited for; the sampler
   writes the encoder log. A few encoder faults are injected (a recovered parity error, a short
   MISO dropout) so the analysis has rejected samples to cope with.
5. **the analysis** (:mod:`serpentine.measured`) and the **report** folder: figures, the plan
   file, the encoder and drive logs, the CAN log or history when the executor made them, and
   ``summary.md`` / ``summary.json``.
"""

from __future__ import annotations

import json
import math
import socket
import sys
import time
from pathlib import Path

import numpy as np

from ..cables import counts_to_mm
from ..errors import InputError
from .executors import (
    EXECUTORS,
    Execution,
    ExecutionFailed,
    ExecutorUnavailable,
    _python_can_execution,
    ideal_drive_execution,
    trapezoid_positions,
)
from .report import DemoResult, imperfections_json, markdown
from .serpentine_can import CAN_EXECUTABLE, CAN_HARNESS, _serpentine_can_execution, find_executable
from .world import EncoderFault, Imperfections

__all__ = [
    "Imperfections",
    "EncoderFault",
    "Execution",
    "ExecutorUnavailable",
    "ExecutionFailed",
    "EXECUTORS",
    "executor_status",
    "choose_executor",
    "ideal_drive_execution",
    "trapezoid_positions",
    "DemoResult",
    "Progress",
    "run_demo",
]

#: Steps of the reduced (``--quick``) run.
QUICK_STEPS = 30
#: Samples taken at rest after the last step, so the end of the run is measured settled.
SETTLE_SAMPLES = 10


class Progress:
    """The demo's progress on a stream (stderr): a tqdm bar per stage, each completed when the
    next one starts; silent when ``enabled`` is False."""

    def __init__(self, stream=None, enabled: bool = True):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._bar = None

    def stage(self, name: str, total: int = 1) -> None:
        self.close()
        if self.enabled:
            from tqdm import tqdm

            tty = bool(getattr(self.stream, "isatty", lambda: False)())
            self._bar = tqdm(
                total=max(int(total), 1),
                desc=name,
                file=self.stream,
                dynamic_ncols=True,
                mininterval=0.1 if tty else 10.0,  # into a log file: every 10 s, not ten times a second
            )

    def update(self, done: int) -> None:
        """``done`` of the stage's total are done (a count, not an increment)."""
        if self._bar is not None:
            self._bar.update(min(max(int(done), 0), self._bar.total) - self._bar.n)

    def done(self) -> None:
        """The current stage is complete."""
        if self._bar is not None:
            self.update(self._bar.total)

    def close(self) -> None:
        if self._bar is not None:
            self.done()
            self._bar.close()
            self._bar = None


def _python_can_status() -> str | None:
    try:
        import serpentine.can as scan
    except ImportError as exc:
        return f"the Python CANopen runner serpentine.can cannot be imported ({exc})"
    missing = [
        n
        for n in ("SimulatedNetwork", "PlanRunner", "write_candump_log", "read_timelines")
        if not hasattr(scan, n)
    ]
    if missing:
        return f"serpentine.can lacks {', '.join(missing)}"
    return None


def executor_status() -> dict[str, str | None]:
    """Per executor: None when it can run here, else what is missing (in words)."""
    status: dict[str, str | None] = {"ideal-drives": None}
    status["python"] = _python_can_status()
    exe = find_executable(CAN_EXECUTABLE)
    harness = find_executable(CAN_HARNESS)
    if exe is None:
        status["serpentine-can"] = (
            f"the {CAN_EXECUTABLE} executable was not found ($SERPENTINE_CAN_BIN_DIR, PATH, a build tree)"
        )
    elif harness is None:
        status["serpentine-can"] = f"found {exe}, but not the drive simulator harness {CAN_HARNESS}"
    elif not hasattr(socket, "AF_UNIX"):
        status["serpentine-can"] = "no AF_UNIX sockets on this system"
    else:
        try:
            import serpentine.can  # noqa: F401  (the CAN log is decoded with it)
        except ImportError as exc:
            status["serpentine-can"] = (
                f"serpentine.can, which decodes the CAN log, cannot be imported ({exc})"
            )
        else:
            status["serpentine-can"] = None
    return status


def choose_executor(requested: str = "auto") -> tuple[str, list[str]]:
    """The executor to use and notes on the choice; raises ExecutorUnavailable when a requested
    one cannot run."""
    status = executor_status()
    if requested != "auto":
        if requested not in EXECUTORS:
            raise InputError(f"executor: expected one of auto, {', '.join(EXECUTORS)}, got {requested!r}")
        if status[requested] is not None:
            raise ExecutorUnavailable(f"executor {requested!r} is not available: {status[requested]}")
        return requested, []
    skipped = []
    for name in EXECUTORS:
        if status[name] is None:
            if name == "ideal-drives":
                return name, [
                    "fallback: no CAN executor is available, so the drives were idealised ("
                    + "; ".join(f"{k}: {v}" for k, v in skipped)
                    + ")"
                ]
            return name, [f"executor {k} skipped: {v}" for k, v in skipped]
        skipped.append((name, status[name]))
    raise AssertionError("ideal-drives is always available")


def _execute(name: str, plan, plan_path: Path, out: Path, progress: Progress) -> Execution:
    if name == "ideal-drives":
        return ideal_drive_execution(plan)
    if name == "python":
        return _python_can_execution(plan, plan_path, out, progress)
    if name == "serpentine-can":
        return _serpentine_can_execution(plan, plan_path, out, progress)
    raise InputError(f"executor: unknown {name!r}")


#: Every file a report may hold but its plan (globs), removed before a run writes the folder.
_REPORT_FILES = (
    "encoders.jsonl",
    "drives.csv",
    "can.log",
    "history.sqlite*",
    "serpentine-can.txt",
    "drive-simulator.json",
    "run.png",
    "arm_ideal_vs_measured.png",
    "position_error.png",
    "joint_angles.png",
    "max_error.png",
    "summary.md",
    "summary.json",
)


def run_demo(
    out: str | Path = "serpentine-demo",
    *,
    executor: str = "auto",
    steps: int | None = None,
    quick: bool = False,
    scenario: str = "helix",
    imperfections: Imperfections | None = None,
    progress: bool | Progress = True,
    stream=None,
    figures: bool = True,
) -> DemoResult:
    """Run the demo end to end and write the report folder ``out`` (created; files replaced).

    Parameters
    ----------
    out : path of the report folder
    executor : ``"auto"`` or one of :data:`EXECUTORS`
    steps : int, optional
        Run only the first ``steps`` planner steps (default all; ``quick`` means 30).
    quick : bool
        The reduced run for CI: the first :data:`QUICK_STEPS` steps, encoder faults kept within it.
    scenario : str
        A scenario name of :mod:`serpentine.scenarios` (the demo is made for ``"helix"``).
    imperfections : Imperfections, optional
    progress : bool or Progress
        A progress bar on ``stream`` (default stderr).
    figures : bool
        Draw the figures (False: logs and summaries only, for batch use and tests).
    """
    from .. import measured, plots, scenarios
    from ..can.network import SimulatedClock
    from ..encoders import EncoderChain, EncoderLogWriter, Sampler, SimulatedTransport
    from ..plan import write_plan
    from ..planner import Planner
    from ..report_plots import save_report_figures

    wall = time.perf_counter()
    timings: dict[str, float] = {}
    bar = progress if isinstance(progress, Progress) else Progress(stream, enabled=bool(progress))
    imperfections = imperfections or Imperfections()
    if steps is None and quick:
        steps = QUICK_STEPS
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or steps < 1):
        raise InputError(f"steps: expected a whole number >= 1, got {steps!r}")
    out = Path(out)
    name, choice_notes = choose_executor(executor)
    out.mkdir(parents=True, exist_ok=True)
    for stale in (f"{scenario}.plan", *_REPORT_FILES):  # no file of an earlier run may stay
        for path in out.glob(stale):
            path.unlink()

    # 1. plan
    bar.stage("planning", 1)
    t0 = time.perf_counter()
    sc = scenarios.get(scenario)
    m = sc.manipulator
    planner = Planner(m, track_deviation=True)
    _, arrangements = sc.run(planner)
    history = planner.history
    if steps is not None:
        history = history[: steps + 1]
    plan_path = out / f"{sc.name}.plan"
    plan = write_plan(plan_path, m, history)
    bar.update(1)
    timings["plan"] = time.perf_counter() - t0

    # 2. execute
    t0 = time.perf_counter()
    status = executor_status()
    failed_files: dict[str, Path] = {}
    while True:
        bar.stage(f"executing ({name})", 1)
        try:
            execution = _execute(name, plan, plan_path, out, bar)
            break
        except ExecutionFailed as exc:
            # auto: say so and take the next executor; a requested one fails the demo
            later = [n for n in EXECUTORS[EXECUTORS.index(name) + 1 :] if status[n] is None]
            if executor != "auto" or not later:
                raise
            choice_notes.append(f"executor {name} failed ({exc}); {later[0]} was used instead")
            for stale in ("can.log", "history.sqlite*"):  # not this run's: the next one's or none
                for path in out.glob(stale):
                    path.unlink()
            for kept in ("serpentine-can.txt", "drive-simulator.json"):  # why it failed
                if (out / kept).is_file():
                    failed_files[f"failed {name} attempt: {kept}"] = out / kept
            name = later[0]
    execution.notes[:0] = choice_notes
    bar.done()
    timings["execute"] = time.perf_counter() - t0

    # 3.-4. the arm and its encoders on the simulated clock
    t0 = time.perf_counter()
    period = m.encoder_period
    count = int(math.floor(execution.duration / period)) + 1 + SETTLE_SAMPLES
    times = np.arange(count) * period
    positions = np.rint(execution.positions_at(times))  # drives report whole counts
    step_of = execution.step_at(times)
    mm = counts_to_mm(m, positions)
    chain = EncoderChain(m)
    transport = SimulatedTransport(
        chain, noise_counts=imperfections.encoder_noise_counts, seed=imperfections.seed
    )
    arm = imperfections.arm(m, transport)
    clock = SimulatedClock()
    encoder_path = out / "encoders.jsonl"
    faults = {f.sample: f for f in imperfections.encoder_faults if f.sample < count}
    miso_low_until = -1
    ideal, _ = measured.ideal_angles(plan.angles, plan.base, mm[:, -1], step_of)
    bar.stage("arm + encoders", count)

    def sleep(seconds: float) -> None:  # the sampler's sleep moves the simulated clock
        clock.sleep_until(clock.now_ns() + round(seconds * 1e9))

    def before(i: int):
        nonlocal miso_low_until
        arm.move(mm[i, :-1].reshape(m.sections, 3), mm[i, -1])
        if i == miso_low_until:
            transport.set_miso("normal")
        fault = faults.get(i)
        if fault is not None and fault.kind == "miso_low":
            transport.set_miso("stuck_low")
            miso_low_until = i + fault.samples
        elif fault is not None and fault.kind == "bit_flip":
            # the angle window is the sample's second exchange (third on a diagnostics sample)
            window = 2 if i % sampler.diagnostics_every == 0 else 1
            transport.flip_bit(fault.device, bit=3, window=window)
        bar.update(i)
        return ideal[i]

    with EncoderLogWriter(
        encoder_path,
        chain,
        transport=f"simulated chain on a simulated arm ({execution.executor})",
        period=period,
    ) as log:
        sampler = Sampler(chain, transport, period=period, clock=clock.now_ns, sleep=sleep, log=log)
        sampler.run(count, before=before)
    drive_path = measured.write_drive_log(out / "drives.csv", m, times, step_of, positions)
    bar.update(count)
    timings["arm+encoders"] = time.perf_counter() - t0

    # 5. analysis and report
    bar.stage("analysis", 1)
    t0 = time.perf_counter()
    run = measured.from_logs(plan, encoder_path, drive_path)
    numbers = measured.summary_dict(run)
    bar.update(1)
    timings["analysis"] = time.perf_counter() - t0

    files: dict[str, Path] = {"plan": plan_path, "encoder log": encoder_path, "drive log": drive_path}
    files.update(execution.files)
    files.update({k: v for k, v in failed_files.items() if v not in files.values()})
    if figures:
        t0 = time.perf_counter()
        bar.stage("figures", 2)
        shown = arrangements[: len(history) - 1]
        files["figure: planner run"] = plots.plot_run(
            planner.path,
            shown,
            out / "run.png",
            targets=sc.targets,
            title=f"{sc.name}: the plan, {len(shown)} steps on {m.sections} x {m.length[0]:g} mm",
        )
        bar.update(1)
        names = {
            "arm": "ideal and measured arm",
            "position_error": "position error per section",
            "joint_angles": "joint angles against the feed",
            "max_error": "maximum error per section",
        }
        for key, path in save_report_figures(run, out, title=sc.name).items():
            files[f"figure: {names.get(key, key)}"] = path
        bar.update(2)
        timings["figures"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - wall

    summary = {
        "scenario": sc.name,
        "description": sc.description,
        "arm": f"{m.sections} sections x {m.length[0]:g} mm, {m.axes} axes",
        "executor": {
            "name": execution.executor,
            "over_can": execution.over_can,
            "label": execution.label,
            "description": execution.description,
            "notes": list(execution.notes),
        },
        "plan": {
            "file": plan_path.name,
            "steps": plan.steps - 1,
            "duration_s": float(plan.duration.sum()),
            "base_travel_mm": float(plan.base[-1] - plan.base[0]),
        },
        "encoder_period_s": period,
        "simulated_time_s": clock.now_ns() / 1e9,
        "imperfections": imperfections_json(imperfections, m),
        "sampler": {"overruns": sampler.overruns, "events": len(sampler.events)},
        "measured": numbers,
        "files": {k: v.name for k, v in files.items()},
        "timings_s": timings,
    }
    files["summary json"] = out / "summary.json"
    files["summary markdown"] = out / "summary.md"
    summary["files"] = {k: v.name for k, v in files.items()}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "summary.md").write_text(
        markdown(summary, run, imperfections, m, execution, sampler), encoding="utf-8"
    )
    bar.close()
    return DemoResult(out, files, summary, run, execution, timings)

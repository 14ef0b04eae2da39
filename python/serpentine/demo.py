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
       build tree of the checkout, ``build*/[cpp/]cpp/src/can``), each on a
       ``socketpair(AF_UNIX, SOCK_SEQPACKET)`` whose other end this process relays to the
       other and logs (SCHED_FIFO for the simulator and the relay when allowed); in **real
       time** (the plan's duration,
       about 62 s for the helix, plus bring-up); it leaves ``can.log``, ``history.sqlite``, the
       programs' output and the drive simulator's report;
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
import os
import re
import shutil
import socket
import struct
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .cables import counts_to_mm
from .errors import InputError, SerpentineError
from .manipulator import Manipulator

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
    "run_demo",
]

#: Executors in the order ``auto`` tries them.
EXECUTORS = ("python", "serpentine-can", "ideal-drives")
#: Steps of the reduced (``--quick``) run.
QUICK_STEPS = 30
#: Samples taken at rest after the last step, so the end of the run is measured settled.
SETTLE_SAMPLES = 10


# ---------------------------------------------------------------------------------------------
# The simulated world


@dataclass(frozen=True)
class EncoderFault:
    """An encoder fault injected at a sample.

    kind ``"bit_flip"`` corrupts one bit of ``device``'s answer in the sample's angle window (a
    parity error the sampler recovers from by reading again); ``"miso_low"`` holds MISO low for
    ``samples`` samples (a connector dropout: the samples are rejected as ``miso_stuck_low``).
    """

    sample: int
    kind: str
    device: int = 0
    samples: int = 1

    def __post_init__(self):
        if self.kind not in ("bit_flip", "miso_low"):
            raise InputError(f"EncoderFault kind: expected 'bit_flip' or 'miso_low', got {self.kind!r}")
        if self.sample < 1 or self.samples < 1:
            raise InputError(
                f"EncoderFault: expected sample >= 1 and samples >= 1, got {self.sample}, {self.samples}"
            )


@dataclass(frozen=True)
class Imperfections:
    """The simulated arm's imperfections (defaults: a plausible, well-built prototype).

    Attributes
    ----------
    cable_ea : float
        Axial stiffness EA of every cable, N: 2 mm 7x19 steel wire rope (1.9 mm^2 metallic area at
        an effective modulus of about 115 GPa). A cable's stiffness is EA over its free length.
    cable_lead_in : float
        Free cable length from a drive to the base joint, mm; a cable of section s is this plus
        sections 1..s long, so distal cables are softer (155 N/mm for section 6 of the
        prototype, 450 N/mm for section 1).
    section_mass : float
        Mass of every section, kg (carbon tube, discs, joint).
    payload : float
        Mass at the tip, kg.
    backlash : float
        Dead band of every cable drive, mm.
    assembly_offset_deg : float
        Standard deviation of every joint's fixed assembly offset (yaw and pitch), degrees; the
        offsets are drawn once from ``seed``.
    angle_noise_deg : float
        Standard deviation of the jitter (vibration) on every actual joint angle, degrees.
    encoder_noise_counts : float
        Standard deviation of the encoder chips' noise, counts (1 count = 0.022 deg).
    encoder_faults : tuple of EncoderFault
        Faults injected into the encoder chain (see :class:`EncoderFault`).
    seed : int
    """

    cable_ea: float = 2.2e5
    cable_lead_in: float = 300.0
    section_mass: float = 0.25
    payload: float = 0.0
    backlash: float = 0.02
    assembly_offset_deg: float = 0.2
    angle_noise_deg: float = 0.01
    encoder_noise_counts: float = 0.5
    encoder_faults: tuple[EncoderFault, ...] = (
        EncoderFault(sample=45, kind="bit_flip", device=3),
        EncoderFault(sample=123, kind="miso_low", samples=3),
        EncoderFault(sample=301, kind="bit_flip", device=10),
        EncoderFault(sample=702, kind="miso_low", samples=2),
    )
    seed: int = 2019

    def cable_stiffness(self, m: Manipulator) -> np.ndarray:
        """(N, 3) N/mm: EA over each cable's free length (lead-in plus the sections it spans)."""
        if math.isinf(self.cable_ea):
            return np.full((m.sections, 3), math.inf)
        free = self.cable_lead_in + np.cumsum(m.length)
        return np.repeat((self.cable_ea / free)[:, None], 3, axis=1)

    def assembly_offsets(self, m: Manipulator) -> np.ndarray:
        """(N, 2) rad, drawn from ``seed``."""
        rng = np.random.default_rng(self.seed)
        return rng.normal(0.0, math.radians(self.assembly_offset_deg), (m.sections, 2))

    def arm(self, m: Manipulator, transport=None):
        """The :class:`~serpentine.simulated_arm.SimulatedArm` with these imperfections."""
        from .simulated_arm import SimulatedArm

        return SimulatedArm(
            m,
            cable_stiffness=self.cable_stiffness(m),
            section_mass=self.section_mass,
            payload=self.payload,
            backlash=self.backlash,
            assembly_offsets=self.assembly_offsets(m),
            angle_noise=math.radians(self.angle_noise_deg),
            seed=self.seed + 1,
            transport=transport,
        )

    def lines(self, m: Manipulator, samples: int | None = None) -> list[str]:
        """The imperfections in words, for the report (faults within ``samples`` samples)."""
        k = self.cable_stiffness(m)[:, 0]
        off = np.degrees(np.abs(self.assembly_offsets(m)))
        stiff = (
            "rigid"
            if np.isinf(k).all()
            else f"{k[0]:.0f} N/mm (section 1) .. {k[-1]:.0f} N/mm (section {m.sections})"
        )
        faults = ", ".join(
            f"{f.kind} at sample {f.sample}" + (f" for {f.samples} samples" if f.kind == "miso_low" else "")
            for f in self.encoder_faults
            if samples is None or f.sample < samples
        )
        return [
            f"cable elasticity: EA {self.cable_ea:g} N over each cable's free length "
            f"({self.cable_lead_in:g} mm lead-in + the sections it spans): {stiff}; "
            f"sections {self.section_mass:g} kg each, payload {self.payload:g} kg, gravity along -Z",
            f"backlash: {self.backlash:g} mm on every cable drive",
            f"assembly offsets: {self.assembly_offset_deg:g} deg rms per joint axis "
            f"(drawn with seed {self.seed}; largest {off.max():.3f} deg)",
            f"vibration noise: {self.angle_noise_deg:g} deg rms on every joint angle",
            f"encoder noise: {self.encoder_noise_counts:g} counts rms (1 count = {360 / 16384:.4f} deg)",
            f"encoder faults injected: {faults or 'none'}",
        ]


class _SimulatedClock:
    """A monotonic clock in ns that only moves when something sleeps on it."""

    def __init__(self, start_ns: int = 0):
        self.now_ns = int(start_ns)

    def __call__(self) -> int:
        return self.now_ns

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.now_ns += round(seconds * 1e9)


# ---------------------------------------------------------------------------------------------
# Executors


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
    profile the plan gives it: from rest at its previous target, accelerating with its profile
    acceleration to its profile velocity (or a triangle when the move is too short), to rest on
    its target; the steps back to back, each starting when the previous one's duration is over.
    """
    times = np.asarray(times, dtype=float).reshape(-1)
    target = plan.target.astype(float)
    start = np.concatenate([[0.0], np.cumsum(plan.duration)[:-1]])
    steps = plan.steps
    s = np.clip(np.searchsorted(start, times, side="right") - 1, 0, steps - 1)
    out = np.empty((times.size, target.shape[1]))
    for k, (step, t) in enumerate(zip(s, times, strict=True)):
        if step == 0:
            out[k] = target[0]
            continue
        d = target[step] - target[step - 1]
        v = plan.velocity[step].astype(float)
        a = plan.acceleration[step].astype(float)
        out[k] = target[step - 1] + np.sign(d) * _trapezoid_travel(np.abs(d), v, a, t - start[step])
    return out


def _trapezoid_travel(distance, v, a, tau):
    """Distance covered after ``tau`` s of a rest-to-rest trapezoid (numpy over the axes)."""
    moving = (distance > 0) & (v > 0) & (a > 0)
    d = np.where(moving, distance, 1.0)
    a = np.where(moving, a, 1.0)
    peak = np.minimum(np.where(moving, v, 1.0), np.sqrt(d * a))
    ramp = peak / a
    total = d / peak + ramp
    tau = np.clip(tau, 0.0, total)
    rising = 0.5 * a * tau**2
    cruising = 0.5 * peak * ramp + peak * (tau - ramp)
    falling = d - 0.5 * a * (total - tau) ** 2
    travel = np.where(tau < ramp, rising, np.where(tau < total - ramp, cruising, falling))
    return np.where(moving, np.minimum(travel, d), 0.0)


def ideal_drive_execution(plan) -> Execution:
    """The ``ideal-drives`` executor: no CAN; the drives run the plan's trapezoids exactly."""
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


#: The executable and its drive simulator harness (``cpp/src/can``).
CAN_EXECUTABLE = "serpentine-can"
CAN_HARNESS = "serpentine-can-sim"


def _find_executable(name: str) -> str | None:
    """``name`` in ``$SERPENTINE_CAN_BIN_DIR`` (as the serpentine-can tests look), on PATH, or in
    a CMake build tree of this checkout (``build*/cpp/src/can/``, ``build*/cpp/cpp/src/can/`` as
    scripts/test.sh builds)."""
    env = os.environ.get("SERPENTINE_CAN_BIN_DIR")
    candidates = [Path(env) / name] if env else []
    found = shutil.which(name)
    if found:
        candidates.append(Path(found))
    repo = Path(__file__).resolve().parents[2]
    for pattern in (f"build*/cpp/src/can/{name}", f"build*/cpp/cpp/src/can/{name}"):
        candidates += sorted(repo.glob(pattern))
    for candidate in candidates:
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    return None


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
    exe = _find_executable(CAN_EXECUTABLE)
    harness = _find_executable(CAN_HARNESS)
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


class ExecutionFailed(SerpentineError, RuntimeError):
    """The executor ran but the plan did not complete; the message says why."""


def _remove_history(path: Path) -> None:
    for suffix in ("", "-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)


def _axis_timelines(plan, log_path: Path, t0_ns: int) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """Per axis (times s since ``t0_ns``, position actual counts) from the TPDO1s of a CAN log,
    each position dated to the SYNC it answers; and the number of TPDO1s."""
    from . import can as scan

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


def _python_can_execution(plan, plan_path: Path, out: Path, progress: Progress) -> Execution:
    """The Python runner on python-can against simulated drives, in simulated time."""
    from . import can as scan

    history = out / "history.sqlite"
    _remove_history(history)
    network = scan.SimulatedNetwork.for_plan(plan)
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
        label="CAN: the Python runner serpentine.can over python-can, simulated CiA 402 drives",
        description=(
            "the plan file was run by serpentine.can.PlanRunner (the C++ sans-IO controller of "
            "serpentine-can) on a python-can virtual bus against 19 simulated CiA 402 drives "
            "(serpentine.can.SimulatedNetwork) in simulated time; the drives' positions are their "
            f"TPDO1 position actual values in the CAN log ({tpdos} TPDO1s)"
        ),
        over_can=True,
        step_start=np.concatenate([[0.0], end[:-1]]),
        step_end=end,
        files={"CAN log (candump -l)": log_path, "history (SQLite)": history},
        notes=[line.rstrip() for line in result.summary_lines()],
        timeline=timelines,
    )


def _serpentine_can_execution(plan, plan_path: Path, out: Path, progress: Progress) -> Execution:
    """serpentine-can run PLAN --bus fd:N against serpentine-can-sim --fd M, in real time, with
    this process relaying (and logging) the 16-byte can_frame records between the two socketpairs."""
    import subprocess
    import threading

    from . import can as scan

    exe, harness = _find_executable(CAN_EXECUTABLE), _find_executable(CAN_HARNESS)
    history = out / "history.sqlite"
    _remove_history(history)
    report = out / "drive-simulator.json"
    host_end, host_relay = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    sim_end, sim_relay = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    records: list[tuple[int, bytes, str]] = []
    t0_ns = time.monotonic_ns()
    unix_minus_monotonic = time.time() - time.monotonic()
    # Their output goes to files, not pipes: nobody reads a pipe while they run.
    sim_log, host_log = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
    sim = subprocess.Popen(
        [harness, "--plan", str(plan_path), "--fd", str(sim_end.fileno()), "--report", str(report)],
        pass_fds=(sim_end.fileno(),),
        stdout=sim_log,
        stderr=subprocess.STDOUT,
    )
    realtime = [_realtime(sim.pid, "the drive simulator")]
    host = subprocess.Popen(
        [exe, "run", str(plan_path), "--bus", f"fd:{host_end.fileno()}", "--history", str(history), "--rt"],
        pass_fds=(host_end.fileno(),),
        stdout=host_log,
        stderr=subprocess.STDOUT,
    )
    host_end.close()
    sim_end.close()
    relay = threading.Thread(target=_relay, args=(host_relay, sim_relay, records, realtime), daemon=True)
    relay.start()
    expected = float(plan.duration.sum())
    progress.stage("executing (serpentine-can, real time)", max(1, round(expected)))
    limit = 1.5 * expected + 30.0
    try:
        while host.poll() is None:
            elapsed = (time.monotonic_ns() - t0_ns) * 1e-9
            if elapsed > limit:
                host.terminate()
                raise ExecutionFailed(
                    f"executor 'serpentine-can': still running after {limit:.0f} s; stopped"
                )
            progress.update(min(round(elapsed), round(expected)))
            time.sleep(0.2)
        relay.join(timeout=5.0)
        try:
            sim.wait(timeout=10.0)  # it lingers 0.5 s after the session, then writes its report
        except subprocess.TimeoutExpired:
            sim.terminate()
            sim.wait()
    finally:
        for p in (host, sim):
            if p.poll() is None:
                p.kill()
                p.wait()
        host_relay.close()
        sim_relay.close()
        outputs = []
        for f in (host_log, sim_log):
            f.seek(0)
            outputs.append(f.read())
            f.close()
    host_output, sim_output = outputs
    output = out / "serpentine-can.txt"
    output.write_text(
        f"$ {exe} run {plan_path.name} --bus fd:N --history {history.name} --rt\n{host_output}\n"
        f"$ {harness} --plan {plan_path.name} --fd M --report {report.name}\n{sim_output}",
        encoding="utf-8",
    )
    if host.returncode != 0:
        said = [line for line in host_output.splitlines() if "FAULT" in line] or host_output.splitlines()[-1:]
        raise ExecutionFailed(
            f"executor 'serpentine-can': exit code {host.returncode}: {'; '.join(said)} "
            f"(all of it in {output})"
        )
    frames, errors = _frames_of_records(records, scan)
    log_path = out / "can.log"
    scan.write_candump_log(log_path, frames, interface="fd")
    timelines, tpdos = _axis_timelines(plan, log_path, t0_ns)
    import sqlite3

    with sqlite3.connect(history) as db:
        rows = db.execute("SELECT step, time_unix_s FROM steps ORDER BY step").fetchall()
    done = {step: unix - unix_minus_monotonic - t0_ns * 1e-9 for step, unix in rows}
    end = np.array([done.get(k, math.nan) for k in range(plan.steps)])
    if np.isnan(end).any():
        raise ExecutionFailed(
            f"executor 'serpentine-can': the history lacks steps {np.flatnonzero(np.isnan(end)).tolist()}"
        )
    files = {"CAN log (candump -l)": log_path, "history (SQLite)": history, "serpentine-can output": output}
    if report.is_file():
        files["drive simulator report"] = report
    notes = [
        line
        for line in host_output.splitlines()
        if line.strip() and not re.search(r"step \d+ completed", line)  # every step: in the output file
    ]
    notes += [r for r in realtime if r]
    if errors:
        notes.append(f"{errors} error frames on the bus (not in the candump log)")
    return Execution(
        executor="serpentine-can",
        label="CAN: the serpentine-can executable over a socketpair fd, simulated CiA 402 drives",
        description=(
            f"`{CAN_EXECUTABLE} run {plan_path.name} --bus fd:N --history {history.name} --rt` ran the "
            f"plan in real time against `{CAN_HARNESS}` (19 simulated CiA 402 drives) on socketpair(AF_UNIX, "
            "SOCK_SEQPACKET) ends carrying 16-byte struct can_frame records, this process relaying and "
            f"logging them; the drives' positions are their TPDO1 position actual values ({tpdos} TPDO1s)"
        ),
        over_can=True,
        step_start=np.concatenate([[0.0], end[:-1]]),
        step_end=end,
        files=files,
        notes=notes,
        timeline=timelines,
    )


_CAN_FRAME = struct.Struct("<IB3x8s")
_CAN_ERR_FLAG, _CAN_EFF_FLAG, _CAN_RTR_FLAG = 0x20000000, 0x80000000, 0x40000000


def _realtime(pid: int, what: str) -> str:
    """Put ``pid`` (0: the calling thread) on SCHED_FIFO below serpentine-can's own priority, so
    that a busy machine delays the simulated bus no more than the controller; "" when done, else
    the refusal in words (the run goes on)."""
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(_HELPER_PRIORITY))
    except (OSError, AttributeError) as exc:
        return f"{what} runs without SCHED_FIFO ({exc}); a busy machine may delay it"
    return ""


_HELPER_PRIORITY = 40


def _relay(host: socket.socket, sim: socket.socket, records: list, notes: list) -> None:
    """Copy can_frame records both ways until the host side closes; log (time_ns, record, dir)."""
    import select

    notes.append(_realtime(0, "the relay"))

    poller = select.poll()
    poller.register(host, select.POLLIN)
    poller.register(sim, select.POLLIN)
    ends = {host.fileno(): (host, sim, "Tx"), sim.fileno(): (sim, host, "Rx")}
    while True:
        for fd, _ in poller.poll(200):
            src, dst, direction = ends[fd]
            try:
                data = src.recv(64)
            except OSError:
                data = b""
            if not data:
                if src is host:  # the run is over: end the drives' session too
                    try:
                        sim.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
                    return
                poller.unregister(sim)
                continue
            records.append((time.monotonic_ns(), data, direction))
            try:
                dst.send(data)
            except OSError:
                if dst is host:
                    return


def _frames_of_records(records, scan) -> tuple[list, int]:
    frames, errors = [], 0
    for t, data, _ in records:
        if len(data) < _CAN_FRAME.size:
            continue
        can_id, length, payload = _CAN_FRAME.unpack_from(data)
        if can_id & (_CAN_ERR_FLAG | _CAN_EFF_FLAG | _CAN_RTR_FLAG):
            errors += 1
            continue
        frames.append((t, scan.CanFrame(can_id & 0x7FF, bytes(payload[: min(length, 8)]))))
    return frames, errors


# ---------------------------------------------------------------------------------------------
# Progress


class Progress:
    """A plain-text progress bar on a stream (stderr): redrawn in place on a terminal, a few
    lines per stage otherwise; silent when ``enabled`` is False."""

    def __init__(self, stream=None, enabled: bool = True, width: int = 30):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.width = width
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._stage = ""
        self._total = 1
        self._shown = -1
        self._last = 0.0

    def stage(self, name: str, total: int = 1) -> None:
        self._finish()
        self._stage, self._total, self._shown = name, max(int(total), 1), -1
        self.update(0)

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        fraction = min(max(done / self._total, 0.0), 1.0)
        if self.tty:
            now = time.monotonic()
            if done < self._total and now - self._last < 0.1 and self._shown >= 0:
                return
            self._last = now
            full = int(round(fraction * self.width))
            bar = "#" * full + "." * (self.width - full)
            self.stream.write(f"\r{self._stage:<24} [{bar}] {fraction * 100:5.1f}% ({done}/{self._total})")
            self._shown = done
        else:
            quarter = int(fraction * 4)
            if quarter > self._shown and (self._total > 1 or quarter == 4):
                self.stream.write(f"{self._stage}: {quarter * 25}% ({done}/{self._total})\n")
                self._shown = quarter
        self.stream.flush()

    def done(self) -> None:
        """The current stage is complete."""
        self.update(self._total)

    def _finish(self) -> None:
        if self.enabled and self.tty and self._stage:
            self.update(self._total)
            self.stream.write("\n")
            self.stream.flush()
        self._stage = ""

    def close(self) -> None:
        self._finish()


# ---------------------------------------------------------------------------------------------
# The demo


@dataclass(eq=False)
class DemoResult:
    """What :func:`run_demo` made.

    Attributes
    ----------
    out : Path
        The report folder.
    files : dict of str -> Path
        Every file of the report, by what it is.
    summary : dict
        The numbers (``summary.json``).
    run : serpentine.measured.MeasuredRun
    execution : Execution
    timings : dict of str -> float
        Wall time of every stage, s.
    """

    out: Path
    files: dict[str, Path]
    summary: dict
    run: object
    execution: Execution
    timings: dict[str, float]

    def lines(self) -> list[str]:
        """The terminal summary."""
        s = self.summary
        m = s["measured"]
        rows = [
            ("scenario", f"{s['scenario']}: {s['description']}"),
            ("arm", s["arm"]),
            ("executor", s["executor"]["label"]),
            (
                "plan",
                f"{s['plan']['steps']} steps after step 0 (the start), "
                f"{s['plan']['duration_s']:.2f} s of motion",
            ),
            (
                "encoder samples",
                f"{m['samples']} every {s['encoder_period_s'] * 1e3:g} ms, {m['accepted']} accepted, "
                f"{sum(m['rejected'].values())} rejected"
                + (f" ({', '.join(f'{k} {v}' for k, v in m['rejected'].items())})" if m["rejected"] else ""),
            ),
            ("max error", f"{m['max_error_mm']:.3f} mm (section {m['max_error_section']})"),
            ("per section", " ".join(f"{r['max_error_mm']:.2f}" for r in m["sections"]) + " mm (max)"),
            ("tip at the end", f"{m['tip_final_error_mm']:.3f} mm"),
            (
                "wall time",
                f"{self.timings['total']:.1f} s ("
                + ", ".join(f"{k} {v:.1f}" for k, v in self.timings.items() if k != "total")
                + ")",
            ),
            ("report", str(self.out)),
        ]
        width = max(len(k) for k, _ in rows)
        return [f"{k:<{width}}  {v}" for k, v in rows]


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
    from . import measured, plots, scenarios
    from .encoders import EncoderChain, EncoderLogWriter, Sampler, SimulatedTransport
    from .plan import write_plan
    from .planner import Planner
    from .report_plots import save_report_figures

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
    clock = _SimulatedClock()
    encoder_path = out / "encoders.jsonl"
    faults = {f.sample: f for f in imperfections.encoder_faults if f.sample < count}
    miso_low_until = -1
    ideal, _ = measured.ideal_angles(plan.angles, plan.base, mm[:, -1], step_of)
    bar.stage("arm + encoders", count)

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
        sampler = Sampler(chain, transport, period=period, clock=clock, sleep=clock.sleep, log=log)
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
        "simulated_time_s": clock.now_ns / 1e9,
        "imperfections": _imperfections_json(imperfections, m),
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
        _markdown(summary, run, imperfections, m, execution, sampler), encoding="utf-8"
    )
    bar.close()
    return DemoResult(out, files, summary, run, execution, timings)


def _imperfections_json(imp: Imperfections, m: Manipulator) -> dict:
    d = asdict(imp)
    d["encoder_faults"] = [asdict(f) for f in imp.encoder_faults]
    d["cable_stiffness_n_per_mm"] = imp.cable_stiffness(m)[:, 0].tolist()
    d["assembly_offsets_deg"] = np.degrees(imp.assembly_offsets(m)).tolist()
    return d


def _markdown(summary: dict, run, imp: Imperfections, m: Manipulator, execution: Execution, sampler) -> str:
    from .measured import format_summary_table, summary_rows

    s = summary
    meas = s["measured"]
    lines = [
        f"# serpentine demo: {s['scenario']}",
        "",
        f"{s['description']}; arm {s['arm']}.",
        "",
        "## What ran",
        "",
        f"- plan: `{s['plan']['file']}`, {s['plan']['steps']} steps after step 0 (the start), "
        f"{s['plan']['duration_s']:.2f} s of "
        f"motion, base travel {s['plan']['base_travel_mm']:.1f} mm",
        f"- execution: **{execution.label}**: {execution.description}",
    ]
    lines += [f"  - {note}" for note in execution.notes]
    if not execution.over_can:
        lines.append("  - **No CAN frames were exchanged in this run.**")
    lines += [
        f"- the simulated arm, driven by the drives' positions every {s['encoder_period_s'] * 1e3:g} ms:",
    ]
    lines += [f"  - {line}" for line in imp.lines(m, meas["samples"])]
    rejected = ", ".join(f"{k} {v}" for k, v in meas["rejected"].items()) or "none"
    lines += [
        f"- encoders: the real sampler on the simulated chain, {meas['samples']} samples over "
        f"{s['simulated_time_s']:.2f} s of simulated time; {meas['accepted']} accepted, "
        f"rejected: {rejected}; {s['sampler']['events']} faulty reads in all (recovered ones "
        f"included), {s['sampler']['overruns']} overruns",
        "",
        "## Measured against ideal",
        "",
        f"Largest position error **{meas['max_error_mm']:.3f} mm** (section {meas['max_error_section']}); "
        f"the tip is {meas['tip_final_error_mm']:.3f} mm from where the plan puts it at the end. "
        "Position error of section j: distance of the measured joint point a_j (its distal end) from the "
        "ideal one, by forward kinematics of the encoder angles and the feed drive's position, against "
        "the planned arrangement at the same feed. Rejected samples are left out.",
        "",
    ]
    lines += format_summary_table(summary_rows(run), markdown=True)
    lines += [
        "",
        "*in step*: the plan step under way when the maximum was measured (step s moves the arm "
        "from arrangement s - 1 to s); *at t s*: its time from the first sample.",
    ]
    lines += ["", "## Figures", ""]
    for key, name in s["files"].items():
        if key.startswith("figure: "):
            lines += [f"### {key[8:].capitalize()}", "", f"![{key[8:]}]({name})", ""]
    lines += ["## Files", ""]
    lines += [f"- `{name}`: {key}" for key, name in s["files"].items()]
    lines += [
        "",
        "## Wall time",
        "",
        ", ".join(f"{k} {v:.2f} s" for k, v in s["timings_s"].items()),
        "",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The command line

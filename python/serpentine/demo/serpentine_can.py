"""The demo's ``serpentine-can`` executor: the executable runs the plan in real time against its
drive simulator harness ``serpentine-can-sim``, the two on the ends of one
``socketpair(AF_UNIX, SOCK_SEQPACKET)``; ``serpentine-can --log`` writes the CAN log (the TPDO1
positions) that the report reads."""

from __future__ import annotations

import math
import os
import re
import shutil
import socket
import tempfile
import time
from pathlib import Path

import numpy as np

from .executors import Execution, ExecutionFailed, _axis_timelines, _remove_history

__all__ = ["CAN_EXECUTABLE", "CAN_HARNESS", "find_executable"]


#: The executable and its drive simulator harness (``cpp/src/can``).
CAN_EXECUTABLE = "serpentine-can"
CAN_HARNESS = "serpentine-can-sim"


def find_executable(name: str) -> str | None:
    """``name`` in ``$SERPENTINE_CAN_BIN_DIR`` (as the serpentine-can tests look), on PATH, or in
    a CMake build tree of this checkout (``build*/cpp/src/can/``, ``build*/cpp/cpp/src/can/`` as
    scripts/test.sh builds)."""
    env = os.environ.get("SERPENTINE_CAN_BIN_DIR")
    candidates = [Path(env) / name] if env else []
    found = shutil.which(name)
    if found:
        candidates.append(Path(found))
    repo = Path(__file__).resolve().parents[3]
    for pattern in (f"build*/cpp/src/can/{name}", f"build*/cpp/cpp/src/can/{name}"):
        candidates += sorted(repo.glob(pattern))
    for candidate in candidates:
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    return None


def _serpentine_can_execution(plan, plan_path: Path, out: Path, progress) -> Execution:
    """serpentine-can run PLAN --bus fd:N --rt --log can.log against serpentine-can-sim --fd M on
    the other end of a socketpair, in real time."""
    import sqlite3
    import subprocess

    exe, harness = find_executable(CAN_EXECUTABLE), find_executable(CAN_HARNESS)
    history = out / "history.sqlite"
    _remove_history(history)
    report = out / "drive-simulator.json"
    log_path = out / "can.log"
    host_end, sim_end = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    t0_ns = time.time_ns()  # the log's and the history's times are the wall clock's
    t0_monotonic = time.monotonic()
    # Their output goes to files, not pipes: nobody reads a pipe while they run.
    sim_log, host_log = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
    host_args = ["--history", str(history), "--rt", "--log", str(log_path)]
    try:
        sim = subprocess.Popen(
            [harness, "--plan", str(plan_path), "--fd", str(sim_end.fileno()), "--report", str(report)],
            pass_fds=(sim_end.fileno(),),
            stdout=sim_log,
            stderr=subprocess.STDOUT,
        )
        host = subprocess.Popen(
            [exe, "run", str(plan_path), "--bus", f"fd:{host_end.fileno()}", *host_args],
            pass_fds=(host_end.fileno(),),
            stdout=host_log,
            stderr=subprocess.STDOUT,
        )
    finally:
        host_end.close()  # the children hold them now: the session ends when either one exits
        sim_end.close()
    expected = float(plan.duration.sum())
    progress.stage("executing (serpentine-can, real time)", max(1, round(expected)))
    limit = 1.5 * expected + 30.0
    try:
        while host.poll() is None:
            elapsed = time.monotonic() - t0_monotonic
            if elapsed > limit:
                host.terminate()
                raise ExecutionFailed(
                    f"executor 'serpentine-can': still running after {limit:.0f} s; stopped"
                )
            progress.update(min(round(elapsed), round(expected)))
            time.sleep(0.2)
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
        outputs = []
        for f in (host_log, sim_log):
            f.seek(0)
            outputs.append(f.read())
            f.close()
    host_output, sim_output = outputs
    output = out / "serpentine-can.txt"
    output.write_text(
        f"$ {exe} run {plan_path.name} --bus fd:N --history {history.name} --rt --log {log_path.name}\n"
        f"{host_output}\n"
        f"$ {harness} --plan {plan_path.name} --fd M --report {report.name}\n{sim_output}",
        encoding="utf-8",
    )
    if host.returncode != 0:
        said = [line for line in host_output.splitlines() if "FAULT" in line] or host_output.splitlines()[-1:]
        raise ExecutionFailed(
            f"executor 'serpentine-can': exit code {host.returncode}: {'; '.join(said)} "
            f"(all of it in {output})"
        )
    timelines, tpdos = _axis_timelines(plan, log_path, t0_ns)
    with sqlite3.connect(history) as db:
        rows = db.execute("SELECT step, time_unix_s FROM steps ORDER BY step").fetchall()
    done = {step: unix - t0_ns * 1e-9 for step, unix in rows}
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
    return Execution(
        executor="serpentine-can",
        label="CAN: the serpentine-can executable over a socketpair fd, simulated CiA 402 drives",
        description=(
            f"`{CAN_EXECUTABLE} run {plan_path.name} --bus fd:N --history {history.name} --rt --log "
            f"{log_path.name}` ran the plan in real time against `{CAN_HARNESS}` (19 simulated CiA 402 "
            "drives) on the two ends of a socketpair(AF_UNIX, SOCK_SEQPACKET) carrying 16-byte struct "
            "can_frame records, logging every frame it sent and received; the drives' positions are "
            f"their TPDO1 position actual values ({tpdos} TPDO1s)"
        ),
        over_can=True,
        step_start=np.concatenate([[0.0], end[:-1]]),
        step_end=end,
        files=files,
        notes=notes,
        timeline=timelines,
    )

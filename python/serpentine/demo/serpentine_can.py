"""The demo's ``serpentine-can`` executor: the executable runs the plan in real time against its
drive simulator harness ``serpentine-can-sim``, each on a ``socketpair(AF_UNIX, SOCK_SEQPACKET)``
whose other end this process relays to the other and logs, so that the report gets the CAN log
(the TPDO1 positions) that neither program writes on a live bus."""

from __future__ import annotations

import math
import os
import re
import shutil
import socket
import struct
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
    """serpentine-can run PLAN --bus fd:N --rt against serpentine-can-sim --fd M, in real time,
    with this process relaying (and logging: neither program logs a live bus) the 16-byte
    can_frame records between the two socketpairs."""
    import subprocess
    import threading

    from .. import can as scan

    exe, harness = find_executable(CAN_EXECUTABLE), find_executable(CAN_HARNESS)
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
    host = subprocess.Popen(
        [exe, "run", str(plan_path), "--bus", f"fd:{host_end.fileno()}", "--history", str(history), "--rt"]
        + ["--motion", "continuous" if plan.motion == "continuous" else "profile"],
        pass_fds=(host_end.fileno(),),
        stdout=host_log,
        stderr=subprocess.STDOUT,
    )
    host_end.close()
    sim_end.close()
    relay = threading.Thread(target=_relay, args=(host_relay, sim_relay, records), daemon=True)
    relay.start()
    expected = float(plan.motion_duration)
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


def _relay(host: socket.socket, sim: socket.socket, records: list) -> None:
    """Copy can_frame records both ways until the host side closes; log (time_ns, record, dir)."""
    import select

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

"""The Python runner and the serpentine-can executable send the same frames for the same plan
against the same simulated drives (`serpentine-can run PLAN --dry-run OUT.log`), and write the
same history. The executable is found as $SERPENTINE_CAN (the executable, or a build directory
holding it), in $SERPENTINE_CAN_BIN_DIR, or on PATH; without it these tests are skipped."""

import os
import shutil
import sqlite3
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402


def find_executable() -> str | None:
    for variable in ("SERPENTINE_CAN", "SERPENTINE_CAN_BIN_DIR"):
        given = os.environ.get(variable)
        if not given:
            continue
        p = Path(given)
        for candidate in (p, p / "serpentine-can", p / "cpp" / "src" / "can" / "serpentine-can"):
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return str(candidate)
    return shutil.which("serpentine-can")


EXECUTABLE = find_executable()
pytestmark = pytest.mark.skipif(
    EXECUTABLE is None,
    reason="serpentine-can is not built: set SERPENTINE_CAN to the executable (or its build directory) "
    "or put it on PATH (cmake -DSERPENTINE_BUILD_EXECUTABLES=ON, needs libsqlite3-dev)",
)


@pytest.fixture(scope="module")
def helix_plan(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix20.plan"
    splan.write_plan(path, s.manipulator, arrs[:20], motion="stop_and_go")  # CSP: test_runner_continuous
    return path


def dry_run(plan_path, out, *options):
    done = subprocess.run(
        [EXECUTABLE, "run", str(plan_path), "--dry-run", str(out), *options],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return done.returncode, scan.read_log(out, format="candump"), done.stderr


def python_run(plan_path, history=None, **config):
    plan = splan.read_plan(plan_path)
    with scan.SimulatedNetwork.for_plan(plan) as net:
        runner = scan.PlanRunner(
            plan_path,
            net.host_bus(),
            clock=net.clock(),
            config=scan.default_config(**config),
            record_frames=True,
            history=history,
        )
        result = runner.run()
    return result, runner.sent_frames()


@pytest.mark.parametrize(
    "options, config",
    [
        ((), {}),
        (("--steps", "7", "--sync-ms", "5"), {"steps": 7, "sync_ms": 5}),
        (("--approach", "--steps", "4"), {"approach": True, "steps": 4}),
    ],
    ids=["whole plan", "7 steps, SYNC 5 ms", "approach"],
)
def test_the_same_frames_as_the_executables_dry_run(helix_plan, tmp_path, options, config):
    code, log, stderr = dry_run(helix_plan, tmp_path / "exe.log", *options)
    assert code == 0, stderr
    result, sent = python_run(helix_plan, **config)
    assert result.completed, result.reason
    theirs = [r.frame for r in log]
    ours = [f for _, f in sent]
    assert len(ours) == len(theirs)
    first = next((i for i, (a, b) in enumerate(zip(ours, theirs, strict=True)) if a != b), None)
    assert first is None, f"frame {first}: Python {ours[first]!r}, serpentine-can {theirs[first]!r}"


def test_the_same_history_as_the_executable(helix_plan, tmp_path):
    exe_db, py_db = tmp_path / "exe.sqlite", tmp_path / "py.sqlite"
    code, log, stderr = dry_run(helix_plan, tmp_path / "exe.log", "--steps", "5", "--history", str(exe_db))
    assert code == 0, stderr
    result, sent = python_run(helix_plan, history=py_db, steps=5)
    assert result.completed
    assert [f for _, f in sent] == [r.frame for r in log]  # holding each step for its row changes nothing

    def dump(path):
        with sqlite3.connect(path) as db:
            schema = sorted(
                db.execute("SELECT type, name, sql FROM sqlite_master WHERE name NOT LIKE 'sqlite_%'")
            )
            meta = dict(db.execute("SELECT key, value FROM meta"))
            axes = list(db.execute("SELECT * FROM step_axes ORDER BY step, axis"))
            joints = list(db.execute("SELECT * FROM step_joints ORDER BY step, joint"))
            steps = list(db.execute("SELECT step, duration_s, base_mm FROM steps ORDER BY step"))
            kinds = [k for (k,) in db.execute("SELECT kind FROM events ORDER BY id")]
        return schema, meta, axes, joints, steps, kinds

    exe, py = dump(exe_db), dump(py_db)
    assert [row[:2] for row in exe[0]] == [row[:2] for row in py[0]]
    assert [" ".join(row[2].split()) for row in exe[0]] == [" ".join(row[2].split()) for row in py[0]]
    for key in (
        "schema",
        "schema_version",
        "plan_sha256",
        "plan_text",
        "plan_steps",
        "axes",
        "sections",
        "node_ids",
    ):
        assert exe[1][key] == py[1][key], key
    assert exe[1].keys() == py[1].keys()
    assert exe[2:5] == py[2:5]
    assert exe[5] == py[5]

"""The history is one piece of code for both faces: serpentine.can.History wraps the executable's
own History (cpp/src/can/history.cpp, bound as serpentine._core.history), so what the Python
runner writes, locks and checks is what serpentine-can writes, locks and checks."""

import hashlib
import sqlite3

import numpy as np
import pytest

from serpentine import _core, scenarios
from serpentine import can as scan
from serpentine import plan as splan


@pytest.fixture(scope="module")
def plan_and_text(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix4.plan"
    plan = splan.write_plan(path, s.manipulator, arrs[:4])
    return plan, path.read_text()


def test_the_python_history_is_the_executables_code(plan_and_text, tmp_path):
    plan, text = plan_and_text
    with scan.History(tmp_path / "h.sqlite") as h:
        assert isinstance(h._h, _core.history.History)
        assert scan.history.SCHEMA == _core.history.SCHEMA == "serpentine-history"
        assert h.pragma("journal_mode") == "wal" and h.pragma("synchronous") == "2"  # FULL
        h.begin_run(plan, "helix4.plan", text, dry_run=True)
        assert h.dry_run() and h.meta("dry_run") == "1"
        assert h.meta("plan_sha256") == hashlib.sha256(text.encode()).hexdigest()
        assert h.meta("axes") == "19" and h.meta("sections") == "6" and h.meta("plan_steps") == "4"


def test_a_step_written_again_replaces_its_row_as_in_the_executable(plan_and_text, tmp_path):
    plan, text = plan_and_text
    db = tmp_path / "h.sqlite"
    with scan.History(db) as h:
        h.begin_run(plan, "helix4.plan", text)
        h.insert_step(plan, 0, 1.0, 0.0)
        h.insert_step(plan, 1, 2.0, 0.1)
        h.insert_step(plan, 1, 3.0, 0.2)  # the Python face used to fail here (UNIQUE constraint)
        assert h.steps() == [0, 1]
        np.testing.assert_array_equal(h.rows()[1].targets, plan.target[1])
    with sqlite3.connect(db) as raw:
        assert raw.execute("SELECT time_unix_s FROM steps WHERE step = 1").fetchone() == (3.0,)
        assert raw.execute("SELECT count(*) FROM step_axes").fetchone() == (2 * 19,)
        joints = raw.execute("SELECT joint, alpha_rad, theta_rad FROM step_joints WHERE step = 1").fetchall()
        assert joints == [(j + 1, *map(float, plan.angles[1, j])) for j in range(6)]


def test_rows_that_do_not_fit_are_refused_before_anything_is_written(plan_and_text, tmp_path):
    plan, text = plan_and_text
    with scan.History(tmp_path / "h.sqlite") as h:
        h.begin_run(plan, "helix4.plan", text)
        row = (plan.node_ids, plan.target[0][:3], plan.velocity[0], plan.acceleration[0], plan.angles[0])
        with pytest.raises(ValueError, match="target: expected 19 values, got 3"):
            h._h.insert_step(0, 0.0, 0.0, 0.0, 0.0, *row)
        assert h.steps() == []


def test_events_and_their_missing_step_read_back(plan_and_text, tmp_path):
    plan, text = plan_and_text
    with scan.History(tmp_path / "h.sqlite") as h:
        h.begin_run(plan, "helix4.plan", text)
        h.log_event("run", None, "plan helix4.plan on a test")
        h.log_event("fault", 2, "EMCY: \x00 and all")
        assert [(kind, step, detail) for _, kind, step, detail in h.events()] == [
            ("run", None, "plan helix4.plan on a test"),
            ("fault", 2, "EMCY: \x00 and all"),
        ]

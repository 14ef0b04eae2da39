"""bench/before_after.py: both builds measured in their own interpreter, one table of ratios.
Here both sides are this interpreter; the numbers are not checked (tests never assert time)."""

import importlib.util
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "before_after.py"
_spec = importlib.util.spec_from_file_location("before_after", SCRIPT)
before_after = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(before_after)


def test_one_table_of_every_row_with_a_ratio(capsys):
    argv = ["--before", sys.executable, "--after", sys.executable, "--repeats", "1", "--rounds", "1"]
    assert before_after.main(argv) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and not line.startswith("| row")]
    names = [row.split(" | ")[0][2:] for row in rows]
    assert names[:3] == [
        "Manipulator() (the prototype)",
        "Manipulator.from_toml",
        "Planner.steer_relative (the prototype)",
    ]
    assert (
        "read_plan, helix (201 steps)" in names and "history: begin_run + 20 insert_step, per step" in names
    )
    for row in rows:
        ratio = float(row.rstrip(" |").rsplit("| ", 1)[1])
        assert ratio > 0, row

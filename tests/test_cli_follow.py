"""`serpentine follow` and `serpentine table` at their edges: bad values, output paths that cannot
be written, follows too long to take, the plan file for serpentine-can, progress."""

import io
import os
import re
import shutil
import subprocess
import sys

import pytest

from serpentine.cli import follow as cli_follow
from serpentine.cli import main
from serpentine.plan import read_plan


def _error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("limit", ["200", "90", "0", "-10", "nan"])
def test_table_refuses_a_bend_limit_outside_0_to_90_deg(capsys, limit):
    with pytest.raises(SystemExit) as exit_:
        main(["table", "--limits", "30", limit])
    assert exit_.value.code == 2
    captured = capsys.readouterr()
    assert "--limits" in captured.err and limit in captured.err
    assert "(0, 90) deg" in captured.err or "finite" in captured.err
    assert captured.out == ""  # no table, with or without negative deviations


def test_table_refuses_a_section_length_of_zero(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["table", "--lengths", "0"])
    assert exit_.value.code == 2
    assert "expected a section length > 0 mm" in capsys.readouterr().err


def test_deviation_table_checks_its_values_too():
    from serpentine.analysis import deviation_table

    with pytest.raises(ValueError, match=r"limits_deg\[1\] = 200: expected a bend limit in \(0, 90\) deg"):
        deviation_table([185.0], [30.0, 200])
    with pytest.raises(ValueError, match=r"lengths\[0\] = -1: expected a section length > 0 mm"):
        deviation_table([-1], [30.0])


def test_follow_plot_into_a_missing_folder_is_one_line_naming_the_path(tmp_path, capsys):
    out = tmp_path / "missing" / "run.png"
    assert main(["follow", "sbend-90", "--plot", str(out)]) == 2
    line = _error_line(capsys)
    assert str(out) in line and "does not exist" in line
    assert capsys.readouterr().out == ""  # checked before any planning


def test_follow_plot_under_a_file_or_onto_a_folder(tmp_path, capsys):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder")
    assert main(["follow", "sbend-90", "--plot", str(blocker / "run.png")]) == 2
    assert str(blocker / "run.png") in _error_line(capsys)
    assert main(["follow", "sbend-90", "--plan", str(tmp_path)]) == 2
    assert "is a folder" in _error_line(capsys)


def test_follow_too_many_steps_is_refused_up_front(capsys):
    assert main(["follow", "sine", "--step", "1e-6"]) == 2
    line = _error_line(capsys)
    assert re.search(r"the targets take 9\d{8} steps, more than the 1000000 one follow may take", line), line


def test_follow_names_a_target_beyond_reach(tmp_path, capsys):
    f = tmp_path / "far.csv"
    f.write_text("0,1200,0\n0,6810,0\n")
    assert main(["follow", str(f)]) == 2
    assert "target 1 is 4200.0 mm beyond the reach of the rail and the arm" in _error_line(capsys)


def _serpentine_can():
    directory = os.environ.get("SERPENTINE_CAN_BIN_DIR")
    if directory:
        path = os.path.join(directory, "serpentine-can")
        return path if os.access(path, os.X_OK) else None
    return shutil.which(
        "serpentine-can", path=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]
    )


@pytest.mark.parametrize("source", ["sbend-90", "chamber", "csv"])
def test_follow_writes_the_plan_that_serpentine_can_checks(tmp_path, capsys, source):
    if source == "csv":
        source = tmp_path / "pts.csv"
        source.write_text("x,y,z\n0,1150,0\n20,1300,10\n40,1450,0\n")
    out = tmp_path / "run.plan"
    assert main(["follow", str(source), "--plan", str(out)]) == 0
    text = capsys.readouterr().out
    plan = read_plan(out)
    assert f"plan: {out} ({plan.steps} steps, step 0 = the start" in text
    assert f"steps           {plan.steps - 1}\n" in text  # every step of the run, and the start
    exe = _serpentine_can()
    if exe is None:
        pytest.skip("serpentine-can not found (pip install ., or set SERPENTINE_CAN_BIN_DIR)")
    done = subprocess.run([exe, "check", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "valid" in done.stdout and f"steps         {plan.steps} " in done.stdout


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_long_follow_shows_progress_on_a_terminal(monkeypatch, capsys, tmp_path):
    f = tmp_path / "line.csv"
    f.write_text("0,1200,0\n0,1500,0\n")
    terminal = _Terminal()
    monkeypatch.setattr(cli_follow, "PROGRESS_MIN_STEPS", 100)
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(["follow", str(f), "--step", "0.05"]) == 0  # 7800 steps
    assert "follow" in terminal.getvalue() and "step" in terminal.getvalue()
    quiet = _Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    assert main(["follow", str(f), "--step", "0.05", "--no-progress"]) == 0
    assert quiet.getvalue() == ""

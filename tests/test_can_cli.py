"""`serpentine run`: a plan on simulated drives with a progress bar and a summary, the history and
the frame log it writes, and the exit codes (0 done, 10 + the fault class, 1 setup, 2 usage)."""

import io
import sqlite3

import pytest

pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402
from serpentine.cli import main  # noqa: E402
from serpentine.cli.run import ProgressBar  # noqa: E402


@pytest.fixture(scope="module")
def helix_plan(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix20.plan"
    splan.write_plan(path, s.manipulator, arrs[:20])
    return path


def test_run_simulated_prints_progress_and_a_summary(helix_plan, capsys):
    assert main(["run", str(helix_plan), "--simulate"]) == 0
    out, err = capsys.readouterr()
    assert "run: " in out and "19 simulated drives" in out and "simulated time" in out
    assert "steps 0..19 (step 0: the start), 19 axes" in out  # 20 plan rows, the first the start
    assert "steps              20 of 20 completed" in out
    assert "frames             " in out and " sent, " in out and " received" in out
    assert "max following error" in out and "faults             none" in out
    # progress on stderr, one line per tenth of the run when it is not a terminal
    lines = [line for line in err.splitlines() if line.startswith("run: ")]
    assert lines[-1].startswith("run: 20/20 steps 100%") and len(lines) <= 12


def test_run_writes_the_history_and_the_frame_log(helix_plan, tmp_path, capsys):
    db, log = tmp_path / "h.sqlite", tmp_path / "run.log"
    args = ["run", str(helix_plan), "--simulate", "--steps", "3", "--history", str(db), "--log", str(log)]
    assert main([*args, "--no-progress"]) == 0
    out, err = capsys.readouterr()
    assert "3 of 3 completed" in out and f"history            {db}" in out and "frame log" in out
    assert err == ""
    with sqlite3.connect(db) as raw:
        assert [s for (s,) in raw.execute("SELECT step FROM steps ORDER BY step")] == [0, 1, 2]
    timelines = scan.read_timelines(log)
    assert timelines.nodes[:19] == list(range(1, 20))
    # the history now holds steps beyond the start: a second run is refused
    assert main([*args, "--no-progress"]) == 1
    assert "retract it first" in capsys.readouterr().err


def test_run_writes_an_asc_log_when_asked(helix_plan, tmp_path, capsys):
    log = tmp_path / "run.asc"
    assert (
        main(["run", str(helix_plan), "--simulate", "--steps", "2", "--log", str(log), "--no-progress"]) == 0
    )
    capsys.readouterr()
    assert scan.read_log(log).format == "asc" and len(scan.read_log(log)) > 100


def test_a_fault_gives_a_non_zero_exit_and_the_reason(helix_plan, capsys):
    # a virtual bus with no drives on it: the first SDO of the bring-up is never answered
    code = main(["run", str(helix_plan), "--bus", "virtual:nobody-home", "--no-progress"])
    out, err = capsys.readouterr()
    assert code == 15  # SDO timeout, as serpentine-can exits
    assert "fault              SDO timeout" in out
    assert "FAULT: SDO timeout" in err and "did not answer on 0x1000:00" in err


@pytest.mark.parametrize(
    "args, code, words",
    [
        ([], 2, "expected --simulate (simulated drives) or --bus"),
        (["--simulate", "--bus", "socketcan:can0"], 2, "is a real adapter"),
        (["--bus", "socketcan:can0", "--realtime"], 2, "--realtime belongs to --simulate"),
        (["--simulate", "--sync-ms", "1", "--cycle-us", "2000"], 2, "at least one loop cycle"),
    ],
)
def test_usage_errors(helix_plan, capsys, args, code, words):
    assert main(["run", str(helix_plan), *args]) == code
    assert words in capsys.readouterr().err


def test_a_bad_plan_is_a_setup_error(tmp_path, capsys):
    bad = tmp_path / "bad.plan"
    bad.write_text("serpentine-plan 7\n")
    assert main(["run", str(bad), "--simulate"]) == 1
    err = capsys.readouterr().err
    assert "bad.plan:1" in err and "version" in err


def test_an_unknown_interface_is_reported(helix_plan, capsys):
    assert main(["run", str(helix_plan), "--bus", "no-such-interface:0"]) == 3
    assert "cannot open --bus no-such-interface:0" in capsys.readouterr().err


def test_the_progress_bar_redraws_in_place_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    bar = ProgressBar(out)
    for step in range(4):
        bar.update(scan.RunProgress("step", step, 3, "recording the step", step * 0.5, ""))
    bar.close()
    text = out.getvalue()
    assert "\r" in text and text.endswith("\n")
    final = text.rstrip("\n").split("\r")[-1]  # tqdm's last drawing, on close
    assert final.startswith("run: 100%|") and "| 4/4 [" in final and "step 3 done" in final


def test_the_progress_in_a_pipe_is_plain_lines_without_escape_codes():
    out = io.StringIO()
    bar = ProgressBar(out)
    for step in range(21):
        fault = "EMCY" if step == 13 else ""
        bar.update(scan.RunProgress("step", step, 20, "recording the step", step * 0.5, fault))
    bar.close()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and "\x1b" not in out.getvalue()
    printed = [1, 3, 5, 7, 9, 11, 13, 14, 15, 17, 19, 21]  # each tenth of 21 steps, and the fault at 14
    assert [line.split()[1] for line in lines] == [f"{d}/21" for d in printed]
    assert lines[7].endswith("step 13 done  FAULT") and lines[-1].startswith("run: 21/21 steps 100%")

"""The demo end to end on a reduced scenario, its executors and its command line."""

import io
import json

import numpy as np
import pytest

from serpentine import demo, plan, scenarios
from serpentine.cli import main
from serpentine.encoders import read_encoder_log
from serpentine.report_plots import REPORT_FIGURES

FIGURES = ["run.png", *REPORT_FIGURES.values()]


@pytest.fixture(scope="module")
def helix_plan():
    s = scenarios.get("helix")
    planner, _ = s.run()
    return plan.plan_motion(s.manipulator, planner.history[:31], motion="stop_and_go")


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    stream = io.StringIO()
    return demo.run_demo(out, quick=True, executor="ideal-drives", stream=stream), stream.getvalue()


def test_report_holds_every_figure_and_file(quick_report):
    result, _ = quick_report
    for name in FIGURES:
        path = result.out / name
        assert path.read_bytes()[:4] == b"\x89PNG", name
        assert path.stat().st_size > 20_000, name
    for name in ("helix.plan", "encoders.jsonl", "drives.csv", "summary.md", "summary.json"):
        assert (result.out / name).stat().st_size > 500, name
    assert set(result.summary["files"].values()) == {p.name for p in result.out.iterdir()}


def test_summary_has_the_numbers(quick_report):
    result, _ = quick_report
    summary = json.loads((result.out / "summary.json").read_text())
    assert summary["plan"]["steps"] == demo.QUICK_STEPS
    assert summary["executor"]["name"] == "ideal-drives" and summary["executor"]["over_can"] is False
    m = summary["measured"]
    assert len(m["sections"]) == 6 and m["accepted"] + sum(m["rejected"].values()) == m["samples"]
    assert m["rejected"] == {"miso_stuck_low": 3}  # the default dropout within the quick run
    maxima = [r["max_error_mm"] for r in m["sections"]]
    assert maxima == sorted(maxima) and maxima[-1] == pytest.approx(m["max_error_mm"])
    assert m["max_error_section"] == 6
    # the ideal-drives executor is not passed off as CAN
    text = (result.out / "summary.md").read_text()
    assert "NOT CAN" in text and "No CAN frames were exchanged" in text
    assert "| section |" in text and "![" in text
    # about 3 s of continuous motion (wall time is not asserted: it depends on the machine's load)
    assert summary["simulated_time_s"] > summary["plan"]["duration_s"] > 3.0


def test_report_files_read_back(quick_report):
    result, _ = quick_report
    p = plan.read_plan(result.out / "helix.plan")
    assert p.steps == demo.QUICK_STEPS + 1
    log = read_encoder_log(result.out / "encoders.jsonl")
    assert len(log) == result.summary["measured"]["samples"]
    assert np.all(np.diff(log.t) == pytest.approx(0.05))  # the encoder period, on the simulated clock


def test_progress_goes_to_the_stream(quick_report):
    _, text = quick_report
    assert "arm + encoders: 100%" in text and "figures: 100%" in text


def test_terminal_summary_lines(quick_report):
    result, _ = quick_report
    text = "\n".join(result.lines())
    for words in ("executor", "NOT CAN", "max error", "per section", "wall time", "report"):
        assert words in text


def test_ideal_drives_follow_the_plan_trapezoids(helix_plan):
    p = helix_plan
    ex = demo.ideal_drive_execution(p)
    np.testing.assert_allclose(ex.positions_at(ex.step_end), p.target, atol=1e-6)
    # every axis reaches its target when the plan says it does, and not before
    ends = p.end_times()
    for s in (1, 7, 30):
        start = ex.step_start[s]
        moving = p.target[s] != p.target[s - 1]
        at_end = ex.positions_at([start + ends[s].max()])[0]
        np.testing.assert_allclose(at_end, p.target[s], atol=1e-6)
        before = ex.positions_at([start + 0.9 * ends[s, moving].min()])[0]
        assert np.all(before[moving] != p.target[s, moving])
    # within a step every axis moves monotonically from one target to the next
    t = np.linspace(ex.step_start[5], ex.step_end[5], 50)
    d = np.diff(ex.positions_at(t), axis=0) * np.sign(p.target[5] - p.target[4])
    assert np.all(d >= -1e-9)
    # all axes at the same fraction of their move: the synchronised profiles
    mid = ex.positions_at([(ex.step_start[5] + ex.step_end[5]) / 2])[0]
    frac = (mid - p.target[4])[moving] / (p.target[5] - p.target[4])[moving]
    assert np.ptp(frac) < 0.02
    assert list(ex.step_at([0.0, ex.step_end[3] - 1e-6, ex.step_end[-1] + 5])) == [0, 3, p.steps - 1]


def test_executor_choice_states_a_fallback():
    name, notes = demo.choose_executor("auto")
    status = demo.executor_status()
    assert status["ideal-drives"] is None
    assert name == next(n for n in demo.EXECUTORS if status[n] is None)
    if name == "ideal-drives":
        assert any("fallback" in n for n in notes)
    with pytest.raises(Exception, match="expected one of"):
        demo.choose_executor("teleport")


def test_an_unavailable_executor_is_refused_in_words(tmp_path, capsys):
    missing = [n for n, why in demo.executor_status().items() if why is not None]
    if not missing:
        pytest.skip("every executor is available here")
    assert main(["demo", "--out", str(tmp_path), "--executor", missing[0], "--no-progress"]) == 2
    assert "not available" in capsys.readouterr().err


def test_cli_demo_quick_exits_0(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    captured = capsys.readouterr()
    assert "max error" in captured.out and str(out) in captured.out
    assert "arm + encoders" in captured.err  # the progress bar
    for name in FIGURES + ["summary.md", "summary.json"]:
        assert (out / name).is_file(), name


@pytest.mark.parametrize("executor", ["python", "serpentine-can"])
def test_can_executors_move_the_drives_to_the_plan(tmp_path, executor):
    why = demo.executor_status()[executor]
    if why is not None:
        pytest.skip(why)
    perfect = demo.Imperfections(
        cable_ea=float("inf"),
        backlash=0.0,
        assembly_offset_deg=0.0,
        angle_noise_deg=0.0,
        encoder_noise_counts=0.0,
        encoder_faults=(),
    )
    # serpentine-can runs in real time: on a machine too busy to keep its deadlines (a loaded VM
    # stalls even SCHED_FIFO for 100 ms) it stops on a timing fault, which is its job; try again,
    # and if the machine stays busy, say so rather than fail the demo's wiring
    timing = ("TPDO timeout", "heartbeat missing", "SDO timeout", "step overrun", "EMCY")
    for attempt in range(3):
        try:
            result = demo.run_demo(
                tmp_path, executor=executor, steps=8, imperfections=perfect, progress=False, figures=False
            )
            break
        except demo.ExecutionFailed as exc:
            if executor != "serpentine-can" or not any(t in str(exc) for t in timing):
                raise
            if attempt == 2:
                pytest.skip(f"the machine is too busy for a real-time run: {exc}")
    ex = result.execution
    assert ex.executor == executor and ex.over_can and result.summary["executor"]["over_can"]
    assert (tmp_path / "can.log").stat().st_size > 10_000 and (tmp_path / "history.sqlite").is_file()
    p = plan.read_plan(result.files["plan"])
    # the drives pass through the plan's targets, in order, before each step is reported done: at
    # rest (stop and go), or all at once on the way (continuous: the TPDO1 positions, linear between
    # two, within a few counts of every target at one instant). In real time the report and the
    # TPDO1 stamps are taken apart (a busy disk delays the one, the drives lag their set-points by
    # up to a SYNC): look from just before the previous report to just after this one
    assert p.motion == "continuous"
    if executor == "python":
        assert "continuous (CSP)" in ex.label
    for s in range(1, p.steps):
        window = np.linspace(max(ex.step_end[s - 1] - 0.1, 0.0), ex.step_end[s] + 0.1, 2001)
        miss = np.abs(ex.positions_at(window) - p.target[s]).max(axis=1)
        assert miss.min() <= 10, (s, miss.min())
    assert "NOT CAN" not in (tmp_path / "summary.md").read_text()
    # a perfect arm driven over CAN is measured where the plan puts it
    assert result.run.errors().max[-1] < 0.5


def test_a_rerun_leaves_no_file_of_the_earlier_run(tmp_path):
    (tmp_path / "can.log").write_text("(0.000000) vcan0 080#\n")  # as a CAN executor leaves it
    (tmp_path / "notes.txt").write_text("mine")
    result = demo.run_demo(tmp_path, executor="ideal-drives", steps=3, progress=False, figures=False)
    assert not (tmp_path / "can.log").exists() and (tmp_path / "notes.txt").read_text() == "mine"
    assert "can.log" not in result.summary["files"].values()


def test_bad_encoder_fault_is_refused():
    with pytest.raises(ValueError, match="bit_flip"):
        demo.EncoderFault(sample=3, kind="cosmic_ray")


def test_auto_falls_back_in_words_when_a_can_executor_fails(tmp_path, monkeypatch):
    def fails(plan, plan_path, out, progress):
        raise demo.ExecutionFailed("exit code 23: TPDO timeout")

    monkeypatch.setattr(demo, "executor_status", lambda: dict.fromkeys(demo.EXECUTORS))
    monkeypatch.setattr(demo, "_python_can_execution", fails)
    monkeypatch.setattr(demo, "_serpentine_can_execution", fails)
    result = demo.run_demo(tmp_path, steps=3, progress=False, figures=False)
    notes = result.summary["executor"]["notes"]
    assert result.execution.executor == "ideal-drives"
    assert any("python failed" in n for n in notes) and any("serpentine-can failed" in n for n in notes)
    with pytest.raises(demo.ExecutionFailed, match="TPDO timeout"):
        demo.run_demo(tmp_path, executor="python", steps=3, progress=False, figures=False)


def test_the_step_count_says_what_step_0_is(quick_report):
    """The plan has rows 0..30; row 0 is the start, so 30 steps move the arm: said so."""
    result, _ = quick_report
    p = plan.read_plan(result.files["plan"])
    assert result.summary["plan"]["steps"] == p.steps - 1 == demo.QUICK_STEPS
    plan_line = next(line for line in result.lines() if line.startswith("plan "))
    assert plan_line.startswith(f"plan             {demo.QUICK_STEPS} steps after step 0 (the start), ")

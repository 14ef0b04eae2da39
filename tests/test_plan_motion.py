"""How a plan moves (format version 2): continuous by default, stop and go on request; the times
the motion passes every step, which both readers check; `serpentine follow --motion`."""

import numpy as np
import pytest

import serpentine as sp
from serpentine import _core, trajectory
from serpentine import plan as P
from serpentine.cli import main


@pytest.fixture(scope="module")
def helix_history():
    scenario = sp.scenarios.get("helix")
    planner, _ = scenario.run()
    return scenario.manipulator, planner.history


def test_a_plan_moves_continuously_unless_told_otherwise(helix_history):
    m, history = helix_history
    plan = P.plan_motion(m, history)
    assert plan.motion == "continuous" and plan.stream == P.StreamParameters()
    stop = P.plan_motion(m, history, motion="stop_and_go")
    assert (stop.motion, stop.stream) == ("stop_and_go", None)
    # The same steps either way: the profiles are the fallback of a continuous plan.
    np.testing.assert_array_equal(plan.target, stop.target)
    np.testing.assert_array_equal(plan.velocity, stop.velocity)
    np.testing.assert_allclose(stop.time, np.cumsum(stop.duration))
    assert stop.motion_duration == pytest.approx(stop.stop_and_go_duration)
    # Through the helix without stopping: about a third of stop and go (the issue: 3.2x).
    assert plan.motion_duration < stop.motion_duration / 2.8
    assert np.all(np.diff(plan.time) >= 0) and plan.time[0] == 0.0
    assert plan.time[-1] <= plan.motion_duration + plan.stream.period


def test_the_times_are_the_stream_through_the_steps(helix_history):
    m, history = helix_history
    plan = P.plan_motion(m, history, stream=P.StreamParameters(period=0.002, capacity=300))
    # With the whole plan in the window, the stream is time_parametrise's whole-plan trajectory.
    whole = trajectory.plan_trajectory(plan, period=0.002)
    assert plan.motion_duration == pytest.approx(whole.duration, abs=1e-9)
    # At step k's time the set-points have just passed step k's targets: the axis that moves most
    # in the next step is between step k and step k+1.
    for k in range(1, plan.steps - 1, 17):
        n = round(plan.time[k] / 0.002)
        a = int(np.argmax(np.abs(plan.target[k + 1] - plan.target[k])))
        lo, hi = sorted((plan.target[k, a], plan.target[k + 1, a]))
        assert lo - 1e-6 <= whole.positions[n, a] <= hi + 1e-6, k
        lo, hi = sorted((plan.target[k - 1, a], plan.target[k, a]))
        assert lo - 1e-6 <= whole.positions[n - 1, a] <= hi + 1e-6, k


def test_a_continuous_plan_file_round_trips_and_its_times_are_checked(helix_history, tmp_path):
    m, history = helix_history
    path = tmp_path / "helix.plan"
    plan = P.write_plan(path, m, history, stream=P.StreamParameters(period=0.008, margin=0.9))
    text = path.read_text()
    assert "\nmotion = continuous\nsync_period_s = 0.008000\nstream_grid = 16\nstream_margin = 0.9\n" in text
    back = P.read_plan(path, expected=m)
    assert back.stream == P.StreamParameters(period=0.008, margin=0.9)
    np.testing.assert_allclose(back.time, plan.time, atol=1e-6)
    assert _core.rewrite_plan_text(text) == text
    assert _core.rewrite_plan_text(text, True) == text
    # A step whose time is off by more than a period is refused, naming its line and column.
    lines = text.split("\n")
    first = next(i for i, line in enumerate(lines) if line.startswith("columns = ")) + 1
    words = lines[first + 100].split()
    words[2] = f"{float(words[2]) + 0.0085:.6f}"
    lines[first + 100] = " ".join(words)
    with pytest.raises(P.PlanFileError) as info:
        P.parse_plan("\n".join(lines), source="h.plan")
    assert (info.value.line, info.value.field) == (first + 101, "time_s")
    assert "passes step 100 at" in info.value.reason


def test_bad_motion_arguments_are_refused(helix_history):
    m, history = helix_history
    with pytest.raises(ValueError, match="motion = 'smooth'"):
        P.plan_motion(m, history, motion="smooth")
    with pytest.raises(ValueError, match="sync_period_s"):
        P.plan_motion(m, history, stream=P.StreamParameters(period=0.0100005))
    with pytest.raises(ValueError, match="stream_capacity: expected 3 .. 4096"):
        P.plan_motion(m, history, stream=P.StreamParameters(capacity=2))
    with pytest.raises(TypeError, match="StreamParameters"):
        P.plan_motion(m, history, stream={"period": 0.01})


@pytest.mark.parametrize("motion", ["continuous", "stop-and-go"])
def test_follow_writes_the_motion_it_is_asked_for(tmp_path, capsys, motion):
    out = tmp_path / "run.plan"
    assert main(["follow", "sbend-90", "--plan", str(out), "--motion", motion]) == 0
    text = capsys.readouterr().out
    plan = P.read_plan(out)
    assert plan.motion == motion.replace("-", "_")
    if motion == "continuous":
        expected = f"{plan.motion_duration:.2f} s of continuous motion, {plan.stop_and_go_duration:.2f} s"
        assert expected + " stop-and-go" in text
    else:
        assert f"{plan.motion_duration:.2f} s of stop-and-go motion" in text


def test_follow_refuses_an_unknown_motion(capsys):
    with pytest.raises(SystemExit) as info:
        main(["follow", "sbend-90", "--motion", "smooth"])
    assert info.value.code == 2
    assert "--motion: invalid choice: 'smooth'" in capsys.readouterr().err
